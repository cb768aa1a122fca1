// High-resolution bit allocation with iterative removal of sources that get no positive rate.
#include "codec/bit_allocation.h"

#include <algorithm>
#include <cmath>

namespace relume {

std::vector<double> allocateBits(std::span<const double> variances, std::span<const double> alphas,
                                 double meanRate) {
    const size_t count = variances.size();
    std::vector<double> rates(count, 0.0);
    if (count == 0 || !(meanRate > 0) || !std::isfinite(meanRate))
        return rates;
    // alphas: one per source, or a single value for all (a shorter list repeats its last).
    auto alpha = [&](size_t i) {
        return alphas.empty() ? 1.0 : alphas[std::min(i, alphas.size() - 1)];
    };

    std::vector<double> logTerm(count, 0.0);
    std::vector<bool> active(count, false);
    size_t activeCount = 0;
    for (size_t i = 0; i < count; ++i) {
        const double p = alpha(i) * variances[i];
        if (p > 0 && std::isfinite(p)) {
            logTerm[i] = std::log2(p);
            active[i] = true;
            ++activeCount;
        }
    }
    const double budget = meanRate * double(count);
    while (activeCount > 0) {
        double logSum = 0;
        for (size_t i = 0; i < count; ++i)
            if (active[i])
                logSum += logTerm[i];
        const double base = budget / double(activeCount) - 0.5 * logSum / double(activeCount);
        size_t removed = 0;
        for (size_t i = 0; i < count; ++i) {
            if (!active[i])
                continue;
            rates[i] = base + 0.5 * logTerm[i];
            if (!(rates[i] > 0)) {
                rates[i] = 0;
                active[i] = false;
                ++removed;
            }
        }
        if (removed == 0)
            break;
        activeCount -= removed;
    }
    return rates;
}

} // namespace relume
