#include "codec/bit_allocation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

using namespace relume;

namespace {
double mean(const std::vector<double>& v) {
    return std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
}
} // namespace

TEST(BitAllocation, EqualVariancesGetEqualRates) {
    const std::vector<double> var(9, 2.5), alpha{kAlphaLaplacian};
    const std::vector<double> r = allocateBits(var, alpha, 3.0);
    ASSERT_EQ(r.size(), 9u);
    for (double x : r)
        EXPECT_NEAR(x, 3.0, 1e-12);
}

TEST(BitAllocation, FollowsTheFormulaAndKeepsTheMean) {
    const std::vector<double> var{16, 4, 1, 0.25}, alpha{2.7, 4.5, 4.5, 4.5};
    const std::vector<double> r = allocateBits(var, alpha, 4.0);
    EXPECT_NEAR(mean(r), 4.0, 1e-12);
    double logMean = 0;
    for (size_t i = 0; i < 4; ++i)
        logMean += std::log2(alpha[i] * var[i]) / 8;
    for (size_t i = 0; i < 4; ++i)
        EXPECT_NEAR(r[i], 4.0 + 0.5 * std::log2(alpha[i] * var[i]) - logMean, 1e-12);
    // A variance 4x larger is worth one more bit.
    EXPECT_NEAR(r[1] - r[2], 1.0, 1e-12);
}

TEST(BitAllocation, ZeroVarianceSourcesGetNothing) {
    const std::vector<double> var{1, 0, 1, 0}, alpha{kAlphaLaplacian};
    const std::vector<double> r = allocateBits(var, alpha, 2.0);
    EXPECT_EQ(r[1], 0.0);
    EXPECT_EQ(r[3], 0.0);
    EXPECT_NEAR(r[0], 4.0, 1e-12); // the budget 4 * 2 goes to the two live sources
    EXPECT_NEAR(r[2], 4.0, 1e-12);
}

TEST(BitAllocation, TinySourceIsDroppedAndTheRestRenormalised) {
    const std::vector<double> var{1, 1, 1, 1e-12}, alpha{kAlphaLaplacian};
    const std::vector<double> r = allocateBits(var, alpha, 1.0);
    EXPECT_EQ(r[3], 0.0);
    for (int i = 0; i < 3; ++i)
        EXPECT_NEAR(r[size_t(i)], 4.0 / 3.0, 1e-12);
    EXPECT_NEAR(mean(r), 1.0, 1e-12);
}

TEST(BitAllocation, CascadingRemovalLeavesOnlyPositiveRates) {
    // Several rounds of removal: each drop raises the others' rates.
    const std::vector<double> var{1000, 10, 1, 0.1, 0.01, 0.001}, alpha{kAlphaLaplacian};
    const std::vector<double> r = allocateBits(var, alpha, 0.5);
    EXPECT_NEAR(mean(r), 0.5, 1e-12);
    for (double x : r)
        EXPECT_TRUE(x == 0 || x > 0);
    EXPECT_GT(r[0], 0);
    EXPECT_EQ(r[5], 0.0);
}

TEST(BitAllocation, ZeroRateOrNoSignalGivesZeros) {
    const std::vector<double> var{1, 2, 3}, zeros(3, 0.0), alpha{kAlphaLaplacian};
    for (double x : allocateBits(var, alpha, 0.0))
        EXPECT_EQ(x, 0.0);
    for (double x : allocateBits(var, alpha, -1.0))
        EXPECT_EQ(x, 0.0);
    for (double x : allocateBits(zeros, alpha, 3.0))
        EXPECT_EQ(x, 0.0);
    EXPECT_TRUE(allocateBits({}, alpha, 3.0).empty());
}
