#include "pca/rank_allocation.h"

#include <cmath>

namespace relume::detail {

std::vector<uint8_t> chooseRanks(const RankProblem& p, double lambda) {
    std::vector<uint8_t> ranks(size_t(p.units), 0);
    for (int u = 0; u < p.units; ++u) {
        double run = 0, best = 0;
        int bestRank = 0;
        for (int j = 0; j < p.k; ++j) {
            const size_t at = size_t(u) * p.k + j;
            run += p.gain[at] - lambda * p.bits[at];
            // Strictly better only: a component that buys nothing is not sent.
            if (run > best) {
                best = run;
                bestRank = j + 1;
            }
        }
        ranks[size_t(u)] = uint8_t(bestRank);
    }
    return ranks;
}

double quantiserSlope(double quantisationError, double codedValues) {
    if (!(codedValues > 0) || !(quantisationError > 0))
        return 0.0;
    return 2.0 * std::log(2.0) * quantisationError / codedValues;
}

} // namespace relume::detail
