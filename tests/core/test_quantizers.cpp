#include "codec/quantizers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace relume;

namespace {

std::vector<float> gaussian(size_t n, float mean = 0, float sd = 1, unsigned seed = 1) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> g(mean, sd);
    std::vector<float> v(n);
    for (float& x : v)
        x = g(rng);
    return v;
}

std::vector<float> laplacian(size_t n, unsigned seed = 2) {
    // Unit variance: scale b = 1/sqrt(2).
    std::mt19937 rng(seed);
    std::exponential_distribution<float> e(float(std::sqrt(2.0)));
    std::bernoulli_distribution sign(0.5);
    std::vector<float> v(n);
    for (float& x : v)
        x = sign(rng) ? e(rng) : -e(rng);
    return v;
}

double mse(const LloydMaxQuantizer& q, const std::vector<float>& v) {
    double s = 0;
    for (float x : v) {
        const double d = x - q.reconstruct(q.quantize(x));
        s += d * d;
    }
    return s / double(v.size());
}

void expectAscending(const LloydMaxQuantizer& q) {
    for (int i = 1; i < q.size(); ++i)
        EXPECT_LT(q.levels[size_t(i - 1)], q.levels[size_t(i)]);
    for (float l : q.levels)
        EXPECT_TRUE(std::isfinite(l));
}

} // namespace

TEST(LloydMax, GaussianReachesTheKnownDistortions) {
    const std::vector<float> v = gaussian(200000);
    // Max (1960): 0.3634, 0.1175, 0.03454 for 1, 2 and 3 bits on a unit-variance Gaussian.
    const double known[3] = {0.3634, 0.1175, 0.03454};
    for (int bits = 1; bits <= 3; ++bits) {
        const LloydMaxQuantizer q = designLloydMax(v, 1 << bits);
        ASSERT_EQ(q.size(), 1 << bits);
        expectAscending(q);
        EXPECT_NEAR(mse(q, v), known[bits - 1], 0.03 * known[bits - 1]) << bits << " bits";
    }
    const LloydMaxQuantizer one = designLloydMax(v, 2);
    EXPECT_NEAR(one.levels[1], 0.7979, 0.02); // sqrt(2 / pi)
    EXPECT_NEAR(one.levels[0], -0.7979, 0.02);
}

TEST(LloydMax, LaplacianReachesTheKnownDistortions) {
    const std::vector<float> v = laplacian(200000);
    // Unit-variance Laplacian: 0.5, 0.1765, 0.0548 for 1, 2 and 3 bits.
    const double known[3] = {0.5, 0.1765, 0.0548};
    for (int bits = 1; bits <= 3; ++bits) {
        const LloydMaxQuantizer q = designLloydMax(v, 1 << bits);
        expectAscending(q);
        EXPECT_NEAR(mse(q, v), known[bits - 1], 0.03 * known[bits - 1]) << bits << " bits";
    }
}

TEST(LloydMax, OffsetSourceKeepsItsPrecision) {
    // A DC-like source: large mean, small spread.
    std::vector<float> v = gaussian(50000, 1000.0f, 0.01f, 3);
    const LloydMaxQuantizer q = designLloydMax(v, 4);
    expectAscending(q);
    EXPECT_NEAR(mse(q, v), 0.1175 * 1e-4, 0.05 * 0.1175 * 1e-4);
}

TEST(LloydMax, QuantizePicksTheNearestLevel) {
    LloydMaxQuantizer q;
    q.levels = {-2.0f, 0.0f, 1.0f, 5.0f};
    EXPECT_EQ(q.quantize(-100), 0);
    EXPECT_EQ(q.quantize(-1.01f), 0);
    EXPECT_EQ(q.quantize(-0.99f), 1);
    EXPECT_EQ(q.quantize(0.49f), 1);
    EXPECT_EQ(q.quantize(0.51f), 2);
    EXPECT_EQ(q.quantize(2.99f), 2);
    EXPECT_EQ(q.quantize(3.01f), 3);
    EXPECT_EQ(q.quantize(1e30f), 3);
    LloydMaxQuantizer single;
    single.levels = {0.5f};
    EXPECT_EQ(single.quantize(-7), 0);
    EXPECT_EQ(single.quantize(std::nanf("")), 0);
}

TEST(LloydMax, EdgeCases) {
    // No samples: the single level 0.
    EXPECT_EQ(designLloydMax({}, 8).levels, std::vector<float>{0.0f});
    // Constant samples: one level, the value.
    const std::vector<float> constant(100, 3.25f);
    EXPECT_EQ(designLloydMax(constant, 8).levels, std::vector<float>{3.25f});
    // Fewer distinct values than levels: one level per value, exactly.
    const std::vector<float> three{1, 2, 3, 3, 2, 1, 1};
    EXPECT_EQ(designLloydMax(three, 16).levels, (std::vector<float>{1, 2, 3}));
    // As many distinct values as levels.
    EXPECT_EQ(designLloydMax(three, 3).levels, (std::vector<float>{1, 2, 3}));
    // Non-finite samples are ignored.
    const std::vector<float> withNan{std::nanf(""), 1.0f, INFINITY, 2.0f};
    EXPECT_EQ(designLloydMax(withNan, 4).levels, (std::vector<float>{1, 2}));
    // levels < 1 is taken as 1: the mean.
    const LloydMaxQuantizer mean = designLloydMax(three, 0);
    ASSERT_EQ(mean.size(), 1);
    EXPECT_NEAR(mean.levels[0], 13.0 / 7.0, 1e-6);
}

TEST(LloydMax, HeavilyRepeatedValuesFillEveryLevel) {
    // Quantile seeding lands several levels on the same value: the empty cells must be
    // re-seeded, and the result has distinct ascending levels.
    std::vector<float> v(10000, 0.0f);
    for (int i = 0; i < 50; ++i)
        v[size_t(i)] = float(i + 1);
    const LloydMaxQuantizer q = designLloydMax(v, 16);
    ASSERT_EQ(q.size(), 16);
    expectAscending(q);
    EXPECT_EQ(q.quantize(0.0f), 0);
    EXPECT_NEAR(q.reconstruct(0), 0.0f, 1e-3f); // the zeros cell may also hold the odd 1
    EXPECT_LT(mse(q, v), 0.5);
}

TEST(LloydMax, TwoClustersMoreLevelsThanSamplesPerCluster) {
    std::vector<float> v;
    for (int i = 0; i < 1000; ++i)
        v.push_back(i % 2 ? 100.0f + float(i % 7) * 1e-3f : -100.0f - float(i % 5) * 1e-3f);
    const LloydMaxQuantizer q = designLloydMax(v, 64);
    expectAscending(q);
    EXPECT_LE(q.size(), 64);
    EXPECT_LT(mse(q, v), 1e-6);
}

TEST(Uniform, ForRateCoversTheRange) {
    const UniformQuantizer u = UniformQuantizer::forRate(2.0, 3.0);
    EXPECT_EQ(u.maxIndex, 8);
    EXPECT_DOUBLE_EQ(u.step, 0.25);
    EXPECT_EQ(u.alphabet(), 17);
    const UniformQuantizer frac = UniformQuantizer::forRate(1.0, 2.5);
    EXPECT_EQ(frac.maxIndex, 6); // ceil(2^2.5 = 5.66)
    EXPECT_GE(frac.maxIndex * frac.step, 1.0);
}

TEST(Uniform, RoundTripWithinHalfAStep) {
    std::mt19937 rng(4);
    for (double rate : {0.5, 1.0, 3.0, 4.7, 9.0}) {
        const double maxAbs = 3.7;
        const UniformQuantizer u = UniformQuantizer::forRate(maxAbs, rate);
        std::uniform_real_distribution<double> d(-maxAbs, maxAbs);
        for (int i = 0; i < 10000; ++i) {
            const double x = i == 0 ? maxAbs : i == 1 ? -maxAbs : d(rng);
            const int q = u.quantize(x);
            ASSERT_LE(std::abs(q), u.maxIndex);
            ASSERT_LE(std::abs(u.reconstruct(q) - x), u.step / 2 + 1e-12) << rate << " " << x;
        }
    }
}

TEST(Uniform, DegenerateAndAbsurdRates) {
    for (const UniformQuantizer& u :
         {UniformQuantizer::forRate(0.0, 4.0), UniformQuantizer::forRate(5.0, 0.0),
          UniformQuantizer::forRate(5.0, -3.0), UniformQuantizer::forRate(5.0, std::nan("")),
          UniformQuantizer::forRate(std::nan(""), 2.0), UniformQuantizer::forRate(INFINITY, 2.0)}) {
        EXPECT_EQ(u.maxIndex, 0);
        EXPECT_EQ(u.step, 1.0);
        EXPECT_EQ(u.quantize(3.0), 0);
    }
    const UniformQuantizer huge = UniformQuantizer::forRate(1.0, 1000.0);
    EXPECT_EQ(huge.maxIndex, 16383);
    EXPECT_GE(huge.maxIndex * huge.step, 1.0 - 1e-12);
    EXPECT_EQ(huge.quantize(1.0), 16383);
    EXPECT_EQ(huge.quantize(-50.0), -16383); // clamped
    const UniformQuantizer inf = UniformQuantizer::forRate(1.0, INFINITY);
    EXPECT_EQ(inf.maxIndex, 16383);
    EXPECT_EQ(huge.quantize(std::nan("")), 0);
}
