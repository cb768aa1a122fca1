// Float images and the sample formats the data set keeps.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace relume {

enum class SampleFormat : uint8_t { UInt8 = 0, UInt16 = 1, Float = 2 };

// How stored values relate to radiance.
enum class Transfer : uint8_t { Linear = 0, SRGB = 1 };

// The domain the codec works in (what the model's planes and coefficients hold):
// - Linear: linear radiance (the method as published codes this; an option now);
// - Stored: the values as the files store them, i.e. sRGB-encoded for 8- and 16-bit captures,
//   where PSNR is measured and where quantisation noise is spread as a viewer sees it;
// - Log: log2(x + 2^-12) mapped so that 0 -> 0 and 1 -> 0.75 (16 stops in [0, 1]), for float
//   (HDR) input, whose values span many stops: equal steps are equal relative errors, like PQ
//   but without PQ's fixed 10000-nit range.
// Light adds in linear radiance: with several lights each light's image is rebuilt in the coded
// domain, clamped at 0, taken to linear (domainToLinear) and then weighted and summed.
enum class CodedDomain : uint8_t { Linear = 0, Stored = 1, Log = 2 };

// Interleaved float image: data[(y * width + x) * channels + c].
struct ImageF {
    int width = 0;
    int height = 0;
    int channels = 0;
    std::vector<float> data;

    ImageF() = default;
    ImageF(int w, int h, int c, float fill = 0.0f)
        : width(w), height(h), channels(c), data(size_t(w) * h * c, fill) {}
    float& at(int x, int y, int c) { return data[(size_t(y) * width + x) * channels + c]; }
    float at(int x, int y, int c) const { return data[(size_t(y) * width + x) * channels + c]; }
    bool empty() const { return data.empty(); }
};

} // namespace relume
