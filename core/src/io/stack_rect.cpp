#include "io/stack_rect.h"

#include <cstring>

namespace relume::detail {

namespace {

const uint8_t* storedBytes(const ImageStack& s) {
    return s.format == SampleFormat::UInt8    ? s.u8.data()
           : s.format == SampleFormat::UInt16 ? reinterpret_cast<const uint8_t*>(s.u16.data())
                                              : reinterpret_cast<const uint8_t*>(s.f32.data());
}

uint8_t* storedBytes(ImageStack& s) {
    return s.format == SampleFormat::UInt8    ? s.u8.data()
           : s.format == SampleFormat::UInt16 ? reinterpret_cast<uint8_t*>(s.u16.data())
                                              : reinterpret_cast<uint8_t*>(s.f32.data());
}

} // namespace

int bytesPerValue(SampleFormat f) {
    return f == SampleFormat::UInt8 ? 1 : f == SampleFormat::UInt16 ? 2 : 4;
}

void copyStackRect(const ImageStack& src, int sx, int sy, int w, int h, ImageStack& dst, int dx,
                   int dy) {
    const size_t px = size_t(3 * bytesPerValue(src.format)), row = size_t(w) * px;
    const uint8_t* from = storedBytes(src);
    uint8_t* to = storedBytes(dst);
    for (int i = 0; i < src.count; ++i)
        for (int y = 0; y < h; ++y)
            std::memcpy(
                to + ((size_t(i) * dst.height + size_t(dy + y)) * dst.width + size_t(dx)) * px,
                from + ((size_t(i) * src.height + size_t(sy + y)) * src.width + size_t(sx)) * px,
                row);
}

} // namespace relume::detail
