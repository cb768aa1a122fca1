// The rd plane coder's block arithmetic (codec/rd_block.h): the two-at-a-time forms give the
// plain forms' bits for every value, including the dead zone's edges, the clamp, -0.0, NaN and
// infinities.
#include "codec/rd_block.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

using namespace relume::detail;

namespace {

// floor as the coder wrote it before (std::floor of min(a, 2^28) + 0.5 - offset, 0 below 1).
uint32_t floorMagnitude(double a, double offset) {
    const double m = std::floor(std::min(a, kRdMaxIndex) + 0.5 - offset);
    return m > 0 ? uint32_t(m) : 0u;
}

} // namespace

TEST(RdBlock, TruncatedMagnitudeIsTheFloor) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0.0, 40.0);
    const double offsets[] = {0.0, 0.1, 0.25};
    for (double offset : offsets) {
        // Around every cell edge: the values that land exactly on, just below and above it.
        for (int k = 0; k < 40; ++k) {
            const double edge = double(k) + 0.5 + offset;
            for (double a : {edge, std::nextafter(edge, 0.0), std::nextafter(edge, 100.0)})
                ASSERT_EQ(rdQuantiseMagnitude(a, offset), floorMagnitude(a, offset)) << a;
        }
        for (int i = 0; i < 20000; ++i) {
            const double a = u(rng);
            ASSERT_EQ(rdQuantiseMagnitude(a, offset), floorMagnitude(a, offset)) << a;
        }
        for (double a : {0.0, 1e-300, kRdMaxIndex - 0.5, kRdMaxIndex, 1e12,
                         std::numeric_limits<double>::max()})
            ASSERT_EQ(rdQuantiseMagnitude(a, offset), floorMagnitude(a, offset)) << a;
        EXPECT_EQ(rdQuantiseMagnitude(std::nan(""), offset), 0u);
    }
}

TEST(RdBlock, TwoAtATimeFormsMatchThePlainForms) {
    std::mt19937 rng(12);
    std::normal_distribution<double> g(0.0, 1.0);
    std::uniform_int_distribution<int> pick(0, 63);
    for (int trial = 0; trial < 3000; ++trial) {
        double v[64];
        const double scale = trial % 5 == 0 ? 1e-3 : trial % 5 == 1 ? 30.0 : 3.0;
        for (double& x : v)
            x = g(rng) * scale;
        const double step = trial % 7 == 0 ? 0.37 : 1.0 + trial % 3;
        // Values on cell edges, signed zeros, a value past the clamp.
        v[pick(rng)] = (double(trial % 9) + 0.6) * step;
        v[pick(rng)] = -(double(trial % 4) + 0.5) * step;
        v[pick(rng)] = -0.0;
        v[pick(rng)] = 0.0;
        if (trial % 11 == 0)
            v[pick(rng)] = -3e9 * step;
        double a1[64], a2[64];
        bool n1[64], n2[64];
        const bool f1 = rdScaleBlockPlain(v, step, a1, n1);
        const bool f2 = rdScaleBlock(v, step, a2, n2);
        ASSERT_TRUE(f1);
        ASSERT_EQ(f1, f2);
        ASSERT_EQ(std::memcmp(a1, a2, sizeof a1), 0) << "trial " << trial;
        ASSERT_EQ(std::memcmp(n1, n2, sizeof n1), 0) << "trial " << trial;
        const double dc = trial % 2 ? 0.1 : 0.0, ac = trial % 3 ? 0.1 : 0.0;
        int i1[64], i2[64];
        rdDeadZoneIndicesPlain(v, a1, dc, ac, i1);
        rdDeadZoneIndices(v, a2, dc, ac, i2);
        ASSERT_EQ(std::memcmp(i1, i2, sizeof i1), 0) << "trial " << trial;
    }
}

TEST(RdBlock, NonFiniteValuesAreReported) {
    for (double bad : {std::nan(""), std::numeric_limits<double>::infinity(),
                       -std::numeric_limits<double>::infinity()})
        for (int at : {0, 1, 62, 63}) {
            double v[64] = {};
            v[at] = bad;
            double a[64];
            bool neg[64];
            EXPECT_FALSE(rdScaleBlock(v, 0.5, a, neg)) << bad << " at " << at;
            EXPECT_FALSE(rdScaleBlockPlain(v, 0.5, a, neg)) << bad << " at " << at;
        }
    double v[64] = {};
    v[5] = std::numeric_limits<double>::max(); // finite, but / 0.5 overflows to infinity
    double a[64];
    bool neg[64];
    EXPECT_FALSE(rdScaleBlock(v, 0.5, a, neg));
    v[5] = 1e300;
    EXPECT_TRUE(rdScaleBlock(v, 0.5, a, neg));
}
