// Bit allocation among sources of one signal, high-resolution model:
//   R_mu = R + 1/2 log2(alpha_mu sigma_mu^2) - (1/2H) sum_nu log2(alpha_nu sigma_nu^2)
// Sources whose rate comes out <= 0 (or whose variance is 0) are not sent; the rest are
// re-allocated with the same total budget H * R until every rate sent is positive.
#pragma once

#include <span>
#include <vector>

namespace relume {

constexpr double kAlphaGaussian = 2.7;  // DC sources
constexpr double kAlphaLaplacian = 4.5; // AC sources and relighting coefficients

// Returns one rate per source in bits per sample (0 = not sent). The mean of the returned
// rates equals meanRate whenever at least one source is sent.
std::vector<double> allocateBits(std::span<const double> variances, std::span<const double> alphas,
                                 double meanRate);

} // namespace relume
