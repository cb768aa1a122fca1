// What the rank map leaves to code. Component c = (group g, order j) is coded only in the blocks
// whose rank in g exceeds j: its eigenimage planes as the 8x8 DCT blocks of those tiles, packed
// into a compact plane, and its coefficients as the values of those blocks. Encoder and decoder
// derive the same lists from the RANK chunk, so nothing else is stored.
#pragma once

#include "relume/model.h"

#include <vector>

namespace relume::detail {

// Blocks (tiles) that keep component c.
std::vector<int> activeTiles(const Model& h, const std::vector<uint8_t>& ranks, int comp);

// A compact plane holding the 8x8 DCT blocks of the given tiles, row-major, zero padded.
struct PackedPlane {
    int width = 0, height = 0;  // multiples of 8; 0 x 0 when nothing is active
    std::vector<int> dctBlocks; // source DCT block index (in the full plane) of packed block i
    bool identity = false;      // every tile active: the full plane itself, no packing
};

PackedPlane packLayout(const BlockLayout& L, const std::vector<int>& tiles);
std::vector<float> gather(const PackedPlane& p, const BlockLayout& L, const float* plane);
void scatter(const PackedPlane& p, const BlockLayout& L, const float* packed, float* plane);

} // namespace relume::detail
