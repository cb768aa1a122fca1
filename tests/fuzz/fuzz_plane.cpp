// libFuzzer target: decodePlane, the coded-plane reader behind the MEAN and EIGN chunks.
// Input: u16 width, u16 height (little-endian), then the coded plane (CODED_STREAMS.md 2).
#include "fuzz_util.h"

#include "codec/plane_codec.h"

using namespace relume;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 4)
        return 0;
    const int w = data[0] | data[1] << 8, h = data[2] | data[3] << 8;
    ByteReader in(data + 4, size - 4);
    const bool sane = w > 0 && h > 0 && w % 8 == 0 && h % 8 == 0;
    if (!sane) {
        float dummy = 0;
        if (decodePlane(in, w, h, &dummy).isOk())
            __builtin_trap(); // a size that is not a positive multiple of 8 must be refused
        return 0;
    }
    if (size_t(w) * size_t(h) > (size_t(1) << 20))
        return 0; // valid but slow to fuzz
    std::vector<float> out(size_t(w) * size_t(h), 0.0f);
    if (decodePlane(in, w, h, out.data()).isOk() && !fuzz::allFinite(out))
        __builtin_trap(); // a plane that decodes must be finite
    return 0;
}
