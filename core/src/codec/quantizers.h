// Scalar quantisers: Lloyd-Max (eigenimages, mean) and uniform (relighting coefficients).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace relume {

// A codebook of reconstruction levels, ascending; quantize() picks the nearest level.
struct LloydMaxQuantizer {
    std::vector<float> levels;
    int quantize(float x) const; // index of the nearest level
    float reconstruct(int index) const { return levels[size_t(index)]; }
    int size() const { return int(levels.size()); }
};

// Generalised Lloyd design on the training samples for `levels` reconstruction levels:
// initialised at the samples' quantiles, iterated until the distortion stops falling (relative
// change < 1e-6) or maxIterations. Empty cells are re-seeded by splitting the cell with the
// largest distortion; fewer distinct sample values than levels give one level per value; no
// samples give the single level 0. Never NaN.
LloydMaxQuantizer designLloydMax(std::span<const float> samples, int levels,
                                 int maxIterations = 40);

// Mid-tread uniform quantiser on [-maxAbs, maxAbs] with step^2 = maxAbs^2 / 2^(2R), i.e.
// step = maxAbs / 2^R. Indices run over [-maxIndex, maxIndex].
struct UniformQuantizer {
    static constexpr int kMaxIndex = 16383; // forRate's cap (the coefficient streams check it)
    double step = 1.0;
    int maxIndex = 0;
    static UniformQuantizer forRate(double maxAbs, double rate);
    int quantize(double x) const; // clamped to [-maxIndex, maxIndex]
    double reconstruct(int index) const { return index * step; }
    int alphabet() const { return 2 * maxIndex + 1; }
};

} // namespace relume
