// Colour: linear RGB <-> YCrCb (BT.601 weights, no offset: Cr and Cb are centred on 0, which
// keeps the transform linear so light sums stay sums) and the sRGB transfer curve.
#pragma once

#include <cstdint>

namespace relume {

// Written about g so that grey (r == g == b) gives Cr = Cb = 0 exactly, and back.
inline void rgbToYcc(float r, float g, float b, float& y, float& cr, float& cb) {
    y = g + 0.299f * (r - g) + 0.114f * (b - g);
    cr = 0.713f * (r - y);
    cb = 0.564f * (b - y);
}

inline void yccToRgb(float y, float cr, float cb, float& r, float& g, float& b) {
    r = y + cr / 0.713f;
    b = y + cb / 0.564f;
    g = y - (0.299f * (r - y) + 0.114f * (b - y)) / 0.587f;
}

float srgbToLinear(float v);    // v in [0, 1]
float linearToSrgb(float v);    // clamps to [0, 1]
uint8_t linearToSrgb8(float v); // rounded
uint8_t linearTo8(float v);     // clamped, rounded, no curve

} // namespace relume
