#include "codec/dct.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

using namespace relume;

TEST(Dct, RoundTripIsExactToFloatPrecision) {
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(-1, 1);
    for (int trial = 0; trial < 100; ++trial) {
        float in[64], freq[64], back[64];
        for (float& v : in)
            v = u(rng);
        forwardDct8x8(in, freq);
        inverseDct8x8(freq, back);
        for (int i = 0; i < 64; ++i)
            ASSERT_NEAR(back[i], in[i], 1e-5f) << i;
    }
}

TEST(Dct, PreservesEnergy) {
    std::mt19937 rng(2);
    std::normal_distribution<float> g(0, 3);
    float in[64], freq[64];
    for (float& v : in)
        v = g(rng);
    forwardDct8x8(in, freq);
    double a = 0, b = 0;
    for (int i = 0; i < 64; ++i) {
        a += double(in[i]) * in[i];
        b += double(freq[i]) * freq[i];
    }
    EXPECT_NEAR(a, b, 1e-5 * a);
}

TEST(Dct, ConstantBlockHasOnlyDc) {
    float in[64], freq[64];
    for (float& v : in)
        v = 0.75f;
    forwardDct8x8(in, freq);
    EXPECT_NEAR(freq[0], 8 * 0.75f, 1e-5f);
    for (int i = 1; i < 64; ++i)
        EXPECT_NEAR(freq[i], 0.0f, 1e-6f) << i;
}

TEST(Dct, BasisLayoutIsRowMajorVerticalThenHorizontal) {
    // A horizontal cosine of frequency 1 (varying along x) lands in out[0 * 8 + 1] only, with
    // 8 rows * sqrt(1/8) * (1/2 * 4) = 2 sqrt(8).
    float in[64], freq[64];
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x)
            in[y * 8 + x] = float(std::cos((2 * x + 1) * std::numbers::pi / 16));
    forwardDct8x8(in, freq);
    for (int i = 0; i < 64; ++i)
        EXPECT_NEAR(freq[i], i == 1 ? float(2 * std::sqrt(8.0)) : 0.0f, 1e-5f) << i;
}

namespace {
// C[k][n] = c_k cos((2n+1) k pi / 16), c_0 = sqrt(1/8), c_k = sqrt(2/8): the dense forms' matrix.
void cosineMatrix(double c[64]) {
    for (int k = 0; k < 8; ++k)
        for (int n = 0; n < 8; ++n)
            c[k * 8 + n] = (k == 0 ? std::sqrt(1.0 / 8.0) : std::sqrt(2.0 / 8.0)) *
                           std::cos((2 * n + 1) * k * std::numbers::pi / 16.0);
}

// The plain matrix form the sparse inverse must match bit for bit (same products, same order).
void denseInverse(const float in[64], float out[64]) {
    double c[64];
    cosineMatrix(c);
    double tmp[64];
    for (int y = 0; y < 8; ++y)
        for (int k = 0; k < 8; ++k) {
            double s = 0;
            for (int v = 0; v < 8; ++v)
                s += c[v * 8 + y] * in[v * 8 + k];
            tmp[y * 8 + k] = s;
        }
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
            double s = 0;
            for (int k = 0; k < 8; ++k)
                s += c[k * 8 + x] * tmp[y * 8 + k];
            out[y * 8 + x] = float(s);
        }
}
} // namespace

TEST(Dct, SparseInverseIsBitIdenticalToTheDenseForm) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-4, 4);
    std::uniform_int_distribution<int> pick(0, 63);
    for (int trial = 0; trial < 2000; ++trial) {
        float in[64] = {};
        const int kind = trial % 4;
        if (kind == 0) { // dense
            for (float& v : in)
                v = u(rng);
        } else { // a few nonzero coefficients, some -0.0
            const int n = kind == 1 ? 1 : kind == 2 ? 5 : 20;
            for (int i = 0; i < n; ++i)
                in[pick(rng)] = u(rng);
            in[pick(rng)] = -0.0f;
        }
        float a[64], b[64], c[64];
        inverseDct8x8(in, a);
        denseInverse(in, b);
        detail::inverseDct8x8Portable(in, c);
        ASSERT_EQ(std::memcmp(a, b, sizeof a), 0) << "trial " << trial;
        ASSERT_EQ(std::memcmp(c, b, sizeof c), 0) << "trial " << trial << " (portable form)";
    }
    float zero[64] = {}, out[64];
    inverseDct8x8(zero, out);
    for (float v : out)
        ASSERT_EQ(std::signbit(v), false);
}

namespace {
// The plain matrix form of the forward DCT (one output at a time, n then y ascending), which
// the vectorised form must match bit for bit: the rd encoder's bundles depend on every bit.
void denseForward(const float in[64], float out[64]) {
    double c[64];
    cosineMatrix(c);
    double tmp[64];
    for (int y = 0; y < 8; ++y)
        for (int k = 0; k < 8; ++k) {
            double s = 0;
            for (int n = 0; n < 8; ++n)
                s += c[k * 8 + n] * in[y * 8 + n];
            tmp[y * 8 + k] = s;
        }
    for (int v = 0; v < 8; ++v)
        for (int k = 0; k < 8; ++k) {
            double s = 0;
            for (int y = 0; y < 8; ++y)
                s += c[v * 8 + y] * tmp[y * 8 + k];
            out[v * 8 + k] = float(s);
        }
}
} // namespace

TEST(Dct, ForwardIsBitIdenticalToTheDenseForm) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-300, 300);
    std::uniform_int_distribution<int> pick(0, 63);
    for (int trial = 0; trial < 2000; ++trial) {
        float in[64] = {};
        if (trial % 3 == 0) { // sparse, with -0.0
            for (int i = 0; i < 6; ++i)
                in[pick(rng)] = u(rng);
            in[pick(rng)] = -0.0f;
        } else {
            for (float& v : in)
                v = trial % 3 == 1 ? u(rng) : std::round(u(rng)); // also integer-valued pixels
        }
        float a[64], b[64], c[64];
        forwardDct8x8(in, a);
        denseForward(in, b);
        detail::forwardDct8x8Portable(in, c);
        ASSERT_EQ(std::memcmp(a, b, sizeof a), 0) << "trial " << trial;
        ASSERT_EQ(std::memcmp(c, b, sizeof c), 0) << "trial " << trial << " (portable form)";
    }
}
