// Deblocking at tile edges. Every tile of the block-wise PCA has its own basis, so its errors do
// not continue into the next tile: a small step (a seam) shows along every tile edge. The filter
// is the weak filter of H.264 / HEVC, in floating point and gentler: across each edge, for the
// values p1 p0 | q0 q1 (per channel),
//   - the edge is left alone unless the step is small, |q0 - p0| < threshold (a larger one is an
//     edge of the image), and both sides are flat, |p1 - p0| < flat and |q1 - q0| < flat;
//   - delta = strength (9 (q0 - p0) - 3 (q1 - p1)) / 16, clipped to +-clip; p0 += delta,
//     q0 -= delta (a ramp is left as it is; strength 1 takes 3/4 of a step on flat sides off).
// Vertical edges (x a multiple of the block, x > 0) first, then horizontal ones over that result,
// as the video codecs do. Only the two values next to an edge change; the filter reads two each
// side (a q1 beyond the image reads as q0).
//
// Where it runs: in the coded domain (Model::domain, the values before domainToLinear), where the
// quantisers' base step D = sqrt(12) 10^(-quality / 20) of profile rd gives the seams' scale: the
// settings are multiples of D. Tuned on the four RealRTI captures and the 256^2 sample scene
// (display PSNR over the stack, as `relume-cli encode` / `eval` print it) at qualities 30, 38 and
// 46. A filter as strong as the video codecs' (strength 1, threshold 1 D, or their p1 / q1 update
// as well) loses up to 0.4 dB on the captures: their JPEG sources have 8x8 block steps of their
// own on the same grid, which the codec reproduces, and their texture passes a flatness test at a
// multiple of D. This gentle one gains everywhere measured: +0.002 to +0.041 dB on the captures
// and +0.011 to +0.078 dB on the sample, most at low quality (the table in the commit that added
// it). Profile paper (Linear domain, Lloyd-Max streams) has no step D and keeps it off: with a
// fixed threshold in linear radiance it gained 0.03 to 0.12 dB at the published rates but lost
// 0.02 dB on a capture at high rates.
#pragma once

#include "relume/image.h"
#include "relume/model.h"

#include <cstddef>

namespace relume {

struct DeblockParams {
    int block = 16;
    float threshold = 0; // a step |q0 - p0| at or above this is an edge of the image; 0: off
    float flat = 0;      // |p1 - p0| or |q1 - q0| at or above this: a textured side, left alone
    float clip = 0;      // the most p0 / q0 move
    float strength = 1;  // of the video codecs' delta
    bool active() const { return threshold > 0 && flat > 0 && block > 0; }
};

// The filter's settings as multiples of the base step D (tuned on the captures, see above).
inline constexpr float kDeblockThreshold = 2.0f; // x D
inline constexpr float kDeblockFlat = 1.0f;      // x D
inline constexpr float kDeblockClip = 0.0625f;   // x D
inline constexpr float kDeblockStrength = 0.125f;

// The filter a decoded model asks for: off (threshold 0) when m.deblock is false, the bundle
// gives no base step (profile paper: m.codedStep 0) or the model codes linear radiance; else
// the multiples above of m.codedStep.
DeblockParams deblockParams(const Model& m);

// Filters an interleaved image (any channel count) in place: deblockRow over every row, then
// deblockEdge at every horizontal edge.
void deblockImage(ImageF& img, const DeblockParams& p);
// The pieces (the relighting engine filters each light's rows with them). One edge, n values
// contiguous along it: value i's q0 is q[i], p0 q[i - across], p1 q[i - 2 across] and q1
// q[i + across] when qSide is 2 (qSide 1: q0 is the last inside the image; q1 reads as q0).
void deblockEdge(float* q, ptrdiff_t across, int n, int qSide, const DeblockParams& p);
// The vertical edges of one interleaved row of `width` pixels.
void deblockRow(float* row, int width, int channels, const DeblockParams& p);
// One vertical edge, at pixel x (a multiple of the block), in `count` such rows `stride` floats
// apart.
void deblockColumn(float* rows, size_t stride, int count, int x, int width, int channels,
                   const DeblockParams& p);

} // namespace relume
