// Float images and the sample formats the data set keeps.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace relume {

enum class SampleFormat : uint8_t { UInt8 = 0, UInt16 = 1, Float = 2 };

// How stored values relate to radiance. The codec always works in linear radiance.
enum class Transfer : uint8_t { Linear = 0, SRGB = 1 };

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
