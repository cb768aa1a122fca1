// The .relume bundle layout, written down once (see core/BUNDLE_FORMAT.md for the prose).
#pragma once

#include <cstdint>

namespace relume::bundle {

// File: header, then chunks in order, nothing after the last chunk.
//   header: magic[8] | u32 version | u32 chunkCount | u32 crc32(magic..chunkCount)
//   chunk:  u32 tag | u64 payloadSize | payload | u32 crc32(payload)
constexpr uint8_t kMagic[8] = {'R', 'E', 'L', 'U', 'M', 'E', 0x1a, '\n'};
constexpr uint32_t kVersion = 1;
constexpr uint32_t kHeaderSize = 8 + 4 + 4 + 4;
constexpr uint32_t kChunkOverhead = 4 + 8 + 4;
constexpr uint32_t kMaxChunks = 64;

constexpr uint32_t tag(char a, char b, char c, char d) {
    return uint32_t(uint8_t(a)) | uint32_t(uint8_t(b)) << 8 | uint32_t(uint8_t(c)) << 16 |
           uint32_t(uint8_t(d)) << 24;
}
constexpr uint32_t kTagMeta = tag('M', 'E', 'T', 'A');       // layout, settings, lights, names
constexpr uint32_t kTagMean = tag('M', 'E', 'A', 'N');       // 3 coded mean planes (Y, Cr, Cb)
constexpr uint32_t kTagEigen = tag('E', 'I', 'G', 'N');      // 3 * components coded planes
constexpr uint32_t kTagCoeff = tag('C', 'O', 'E', 'F');      // coded relighting coefficients
constexpr uint32_t kTagRank = tag('R', 'A', 'N', 'K');       // components kept per group and block
constexpr uint32_t kTagInterp = tag('I', 'N', 'T', 'P');     // optional: how to interpolate lights
constexpr uint32_t kTagMode = tag('M', 'O', 'D', 'E');       // optional (rd): each block's mode
constexpr uint32_t kTagLightBasis = tag('L', 'B', 'A', 'S'); // method 3: the light basis

// Limits a reader enforces before allocating anything.
constexpr int kMaxSide = 65536;
constexpr uint64_t kMaxPixels = uint64_t(1) << 28;
constexpr int kMaxSamples = 1 << 20;
constexpr int kMaxK = 255; // ranks are stored as one byte
constexpr uint64_t kMaxCoefficients = uint64_t(1) << 31;

} // namespace relume::bundle
