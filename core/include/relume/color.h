// Colour: linear RGB <-> YCrCb (BT.601 weights, no offset: Cr and Cb are centred on 0, which
// keeps the transform linear so light sums stay sums) and the sRGB transfer curve.
#pragma once

#include "relume/image.h"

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

// The coded domain's values to linear radiance and back (CodedDomain). Values below 0 (a
// reconstruction lobe) are taken as 0: no light takes light away. `transfer` is the source's
// (it says what Stored values mean).
float domainToLinear(CodedDomain domain, Transfer transfer, float v);
float linearToDomain(CodedDomain domain, Transfer transfer, float v);
// The domain the codec uses by default for a source: Stored for 8- and 16-bit files, Log for
// float ones.
CodedDomain defaultDomain(SampleFormat format);
const char* codedDomainName(CodedDomain d);
bool parseCodedDomain(const char* name, CodedDomain& out);

} // namespace relume
