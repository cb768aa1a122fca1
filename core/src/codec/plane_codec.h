// Coding of one image plane (a tiled eigenimage channel or a mean channel): 8x8 DCT, 64 sources
// (one per frequency), bit allocation, a Lloyd-Max quantiser per source, adaptive arithmetic
// coding of the indices. Plane sides must be multiples of 8.
#pragma once

#include "relume/status.h"
#include "util/byte_io.h"

#include <cstddef>
#include <span>
#include <vector>

namespace relume {

struct PlaneStats {
    double rate = 0;     // requested bits per pixel
    int sourcesSent = 0; // of 64 sources, those quantised and coded (not constants)
    size_t bytes = 0;    // payload bytes of this plane
    double mse = 0;      // of the reconstruction against the input plane
    double variance = 0; // of the input plane (energy per pixel about 0)
};

// Appends the coded plane to out. If reconstructed is given it receives the decoded plane
// (exactly what decodePlane will produce). If bitsPer8x8 is given, the estimated bits spent on
// each 8x8 DCT block are added to it ((w/8)*(h/8) entries, row-major).
Status encodePlane(const float* plane, int w, int h, double rate, ByteWriter& out,
                   std::vector<float>* reconstructed, PlaneStats* stats,
                   std::vector<double>* bitsPer8x8 = nullptr);
Status decodePlane(ByteReader& in, int w, int h, float* out);
// The same decode, with 8x8 block i of the coded plane (raster order) written at
// out + offsets[i] instead, its rows `stride` floats apart; blocks with a negative offset (or
// none) are decoded and dropped. Lets a caller place the blocks of a packed plane straight
// into the full plane.
Status decodePlaneBlocks(ByteReader& in, int w, int h, std::span<const ptrdiff_t> offsets,
                         size_t stride, float* out);

} // namespace relume
