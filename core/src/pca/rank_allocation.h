// Adaptive rank: how many components each block keeps, chosen by rate-distortion optimisation
// over the whole image. Component j of block b costs bits[b][j] and, kept, removes
// gain[b][j] = s_bj^2 - (the quantisation noise it brings) from the squared error. For one
// global slope lambda each block keeps the prefix 0..r-1 maximising
//   sum_{j<r} (gain[b][j] - lambda * bits[b][j]),
// the Lagrangian optimum: a bit is spent where it removes the most error, wherever the block.
#pragma once

#include <cstdint>
#include <vector>

namespace relume::detail {

struct RankProblem {
    int units = 0;            // PCA units: groups * blocks
    int k = 0;                // components per unit (the cap)
    std::vector<double> gain; // [unit * k + j]
    std::vector<double> bits; // [unit * k + j]
};

std::vector<uint8_t> chooseRanks(const RankProblem& p, double lambda);

// The slope of the quantisers' rate-distortion curve at the operating point: with
// D(R) ~ 2^(-2R) per value, dD/dbit = 2 ln 2 * D / N for N coded values carrying D in all.
double quantiserSlope(double quantisationError, double codedValues);

} // namespace relume::detail
