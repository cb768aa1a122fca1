// Helpers shared by the fuzz targets and the hardening test: re-checksumming a mutated bundle so
// the decoders behind the CRCs see the mutation, and small checks on what a decode produced.
#pragma once

#include "util/byte_io.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

namespace relume::fuzz {

// Recomputes the header checksum and the checksum of every chunk whose declared size fits in the
// bytes that remain (walking the chunks as a reader would). Leaves everything else as it is, so a
// bad magic, version, count or size still reaches the reader.
inline void fixChecksums(std::vector<uint8_t>& b) {
    if (b.size() < 20)
        return;
    uint32_t crc = crc32(b.data(), 16);
    std::memcpy(b.data() + 16, &crc, 4);
    size_t pos = 20;
    while (b.size() - pos >= 12) {
        uint64_t n = 0;
        std::memcpy(&n, b.data() + pos + 4, 8);
        const size_t body = pos + 12;
        if (n > b.size() - body || b.size() - body - n < 4)
            return;
        crc = crc32(b.data() + body, size_t(n));
        std::memcpy(b.data() + body + n, &crc, 4);
        pos = body + size_t(n) + 4;
    }
}

inline bool allFinite(const std::vector<float>& v) {
    for (float x : v)
        if (!std::isfinite(x))
            return false;
    return true;
}

} // namespace relume::fuzz
