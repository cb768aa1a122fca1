// The rate split between the mean, the eigenimages and the coefficients
// (core/src/encode/rate_split.h).
#include "encode/rate_split.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace relume::detail;

namespace {

// A stream whose error is exactly K 2^(-2R) and whose bits are exactly N R.
StreamProbe exactStream(double K, double N, double r0, double r1) {
    return {r0, N * r0, K * std::exp2(-2 * r0), r1, N * r1, K * std::exp2(-2 * r1)};
}

double slopeOf(double K, double N, double rate) { // -dD/dbit
    return 2 * std::log(2.0) * K * std::exp2(-2 * rate) / N;
}

} // namespace

TEST(RateSplit, EqualSlopesWithinTheBudget) {
    // Stream 0 carries much more error per bit at equal rates: it must get more bits.
    const double K0 = 1e4, N0 = 1000, K1 = 1000, N1 = 4000;
    const std::vector<StreamProbe> s = {exactStream(K0, N0, 3, 3.5), exactStream(K1, N1, 3, 3.5)};
    const double budget = N0 * 3 + N1 * 3;
    const BalancedRates r = splitRates(s, budget, 0.0, 16.0);
    ASSERT_EQ(r.rates.size(), 2u);
    EXPECT_GT(r.rates[0], 3.0);
    EXPECT_LT(r.rates[1], 3.0);
    EXPECT_NEAR(N0 * r.rates[0] + N1 * r.rates[1], budget, 1e-6 * budget);
    EXPECT_NEAR(r.bits, budget, 1e-6 * budget);
    const double s0 = slopeOf(K0, N0, r.rates[0]), s1 = slopeOf(K1, N1, r.rates[1]);
    EXPECT_NEAR(s0 / s1, 1.0, 1e-6);
    EXPECT_NEAR(r.slope / s0, 1.0, 1e-6);
    // The analytic optimum: R_i = B/sum(N) + (1/2) log2(K_i/N_i) - weighted mean of the logs.
    const double Nt = N0 + N1;
    const double mean = (N0 * std::log2(K0 / N0) + N1 * std::log2(K1 / N1)) / Nt;
    EXPECT_NEAR(r.rates[0], budget / Nt + 0.5 * (std::log2(K0 / N0) - mean), 1e-6);
    EXPECT_NEAR(r.rates[1], budget / Nt + 0.5 * (std::log2(K1 / N1) - mean), 1e-6);
    // The total error is lower than at the rates given.
    const double before = K0 * std::exp2(-6.0) + K1 * std::exp2(-6.0);
    const double after = K0 * std::exp2(-2 * r.rates[0]) + K1 * std::exp2(-2 * r.rates[1]);
    EXPECT_LT(after, 0.5 * before);
}

TEST(RateSplit, BalancedStreamsKeepTheirRates) {
    const std::vector<StreamProbe> s = {exactStream(100, 100, 2, 2.5),
                                        exactStream(400, 400, 2, 2.5)};
    const BalancedRates r = splitRates(s, 1000, 0.0, 16.0);
    EXPECT_NEAR(r.rates[0], 2.0, 1e-9);
    EXPECT_NEAR(r.rates[1], 2.0, 1e-9);
}

TEST(RateSplit, StreamWithoutGainKeepsItsRateAndItsBits) {
    // Stream 1 shows no gain (lossless already, or empty): it keeps rate0 and its bits0 are
    // taken from the budget; stream 0 gets what is left.
    StreamProbe flat{4, 800, 5, 4.5, 900, 5};
    StreamProbe none{3, 0, 0, 3.5, 0, 0};
    const std::vector<StreamProbe> s = {exactStream(1e3, 1000, 3, 3.5), flat, none};
    const BalancedRates r = splitRates(s, 1000 * 2.5 + 800, 0.0, 16.0);
    EXPECT_NEAR(r.rates[0], 2.5, 1e-6);
    EXPECT_EQ(r.rates[1], 4.0);
    EXPECT_EQ(r.rates[2], 3.0);
}

TEST(RateSplit, ErrorWithAFloorIsNotExtrapolatedToNothing) {
    // Stream 1's error barely moves between its probes (a floor of 0.26 its rate cannot remove,
    // plus a little noise): read as exponential, its slope would be near 0 at every rate and it
    // would be cut to the minimum. With floor + 6 dB/bit noise its slope rises 4x per bit cut,
    // and it keeps most of its rate.
    const double floorError = 0.26, noise = 1e-5;
    StreamProbe flat{11, 5000, floorError + noise, 11.5, 5200, floorError + noise / 2};
    const std::vector<StreamProbe> s = {exactStream(5e4, 1e5, 10, 10.5), flat};
    const BalancedRates r = splitRates(s, 1e5 * 10 + 5000, 0.25, 12.0);
    EXPECT_GE(r.rates[1], 11.0 - 3.0);
    EXPECT_GT(r.rates[0], 10.0);
    const double d1 = floorError + noise * std::exp2(-2 * (r.rates[1] - 11));
    EXPECT_LT(d1, floorError + 100 * noise);
}

TEST(RateSplit, RatesStayWithinTheBounds) {
    const std::vector<StreamProbe> s = {exactStream(1e12, 10, 3, 3.5),
                                        exactStream(1e-6, 1e6, 3, 3.5)};
    const BalancedRates r = splitRates(s, 10 * 3 + 1e6 * 3, 0.25, 12.0);
    EXPECT_EQ(r.rates[0], 3.5 + 3.0); // wants far more: at most 3 bits beyond its probes
    EXPECT_GE(r.rates[1], 0.25);
    EXPECT_LE(r.rates[1], 3.0);
    const BalancedRates c =
        splitRates({exactStream(1e12, 10, 10, 10.5), exactStream(1, 1e6, 3, 3.5)},
                   10 * 10 + 1e6 * 3, 0.25, 12.0);
    EXPECT_EQ(c.rates[0], 12.0); // the global bound
    for (double v : r.rates)
        EXPECT_TRUE(std::isfinite(v));
    // Nothing usable at all: the rates given, slope 0.
    const BalancedRates z = splitRates({{3, 0, 0, 3.5, 0, 0}}, 100, 0.25, 12.0);
    EXPECT_EQ(z.rates[0], 3.0);
    EXPECT_EQ(z.slope, 0.0);
}

TEST(RateSplit, BitsThatBuyNothingAreNotSpent) {
    // Stream 0 carries all the error and reaches its bound (3 bits above its probe); stream 1
    // carries nothing (1e-12). The budget the first cannot use is not poured into the second:
    // it drops to its lowest rate and the split spends less than the budget.
    const std::vector<StreamProbe> s = {exactStream(1e-2, 5e4, 3, 3.5),
                                        exactStream(1e-12, 4e5, 3, 3.5)};
    const double budget = 5e4 * 3 + 4e5 * 3;
    const BalancedRates r = splitRates(s, budget, 0.25, 12.0);
    EXPECT_EQ(r.rates[0], 6.5);
    EXPECT_EQ(r.rates[1], 0.25);
    EXPECT_LT(r.bits, 0.5 * budget);
    EXPECT_GT(r.slope, 1e-3 * 1e-2 * std::exp2(-6) / budget);
}
