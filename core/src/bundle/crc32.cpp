// The bundle's chunk checksum: zlib's CRC-32 (the IEEE 802.3 polynomial, reflected, as PNG and
// gzip use), behind relume's own signature.
#include "util/byte_io.h"

#include <zlib.h>

namespace relume {

uint32_t crc32(const uint8_t* data, size_t size) {
    return uint32_t(::crc32_z(::crc32_z(0L, Z_NULL, 0), data, z_size_t(size)));
}

} // namespace relume
