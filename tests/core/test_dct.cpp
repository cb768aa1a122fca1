#include "relume/dct.h"

#include <gtest/gtest.h>

#include <cmath>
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
