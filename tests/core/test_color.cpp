#include "relume/color.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace relume;

TEST(Color, SrgbCurveKnownValues) {
    EXPECT_FLOAT_EQ(srgbToLinear(0.0f), 0.0f);
    EXPECT_FLOAT_EQ(srgbToLinear(1.0f), 1.0f);
    EXPECT_NEAR(srgbToLinear(0.5f), 0.214041f, 1e-6);
    EXPECT_NEAR(srgbToLinear(0.04045f), 0.04045f / 12.92f, 1e-7); // end of the linear segment
    EXPECT_NEAR(linearToSrgb(0.0031308f), 0.04045f, 1e-6);
    EXPECT_NEAR(linearToSrgb(0.214041f), 0.5f, 1e-6);
    EXPECT_FLOAT_EQ(linearToSrgb(1.0f), 1.0f);
}

TEST(Color, SrgbCurveRoundTripsAndIsContinuous) {
    for (int i = 0; i <= 10000; ++i) {
        const float v = float(i) / 10000.0f;
        EXPECT_NEAR(linearToSrgb(srgbToLinear(v)), v, 2e-6) << v;
    }
    // Continuous at the segment joints (no jump larger than the slope allows).
    EXPECT_NEAR(srgbToLinear(0.040449f), srgbToLinear(0.040451f), 1e-6);
    EXPECT_NEAR(linearToSrgb(0.0031307f), linearToSrgb(0.0031309f), 1e-5);
}

TEST(Color, ClampsAndRejectsNaN) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    EXPECT_EQ(linearToSrgb(-1.0f), 0.0f);
    EXPECT_EQ(linearToSrgb(5.0f), 1.0f);
    EXPECT_EQ(linearToSrgb(nan), 0.0f);
    EXPECT_EQ(srgbToLinear(-0.5f), 0.0f);
    EXPECT_EQ(srgbToLinear(2.0f), 1.0f);
    EXPECT_EQ(srgbToLinear(nan), 0.0f);
    EXPECT_EQ(linearToSrgb8(-1.0f), 0);
    EXPECT_EQ(linearToSrgb8(7.0f), 255);
    EXPECT_EQ(linearToSrgb8(nan), 0);
    EXPECT_EQ(linearToSrgb8(std::numeric_limits<float>::infinity()), 255);
    EXPECT_EQ(linearTo8(nan), 0);
    EXPECT_EQ(linearTo8(-0.1f), 0);
    EXPECT_EQ(linearTo8(1.5f), 255);
}

TEST(Color, Srgb8DecodesEveryCodeBackToItself) {
    for (int k = 0; k < 256; ++k)
        EXPECT_EQ(linearToSrgb8(srgbToLinear(float(k) / 255.0f)), k) << k;
}

TEST(Color, Srgb8MatchesTheRoundedCurve) {
    // The table answer equals round(255 * curve) except within float noise of a decision point.
    int prev = 0;
    for (int i = 0; i <= 2000000; ++i) {
        const float v = float(i) / 2000000.0f;
        const int fast = linearToSrgb8(v);
        const double exact = 255.0 * linearToSrgb(v);
        const int rounded = int(std::floor(exact + 0.5));
        if (fast != rounded) {
            EXPECT_LT(std::abs(exact - std::floor(exact) - 0.5), 1e-3) << v;
            EXPECT_LE(std::abs(fast - rounded), 1);
        }
        EXPECT_GE(fast, prev) << "not monotonic at " << v;
        prev = fast;
    }
}

TEST(Color, Srgb8IsDeterministic) {
    for (int i = 0; i < 1000; ++i) {
        const float v = float(i) * 0.0013f;
        EXPECT_EQ(linearToSrgb8(v), linearToSrgb8(v));
    }
}

TEST(Color, LinearTo8RoundsWithoutCurve) {
    EXPECT_EQ(linearTo8(0.0f), 0);
    EXPECT_EQ(linearTo8(1.0f), 255);
    EXPECT_EQ(linearTo8(0.5f), 128);
    EXPECT_EQ(linearTo8(100.0f / 255.0f), 100);
    EXPECT_EQ(linearTo8(100.4f / 255.0f), 100);
    EXPECT_EQ(linearTo8(100.6f / 255.0f), 101);
}

TEST(Color, YccRoundTrip) {
    float y, cr, cb, r, g, b;
    rgbToYcc(0.2f, 0.5f, 0.9f, y, cr, cb);
    yccToRgb(y, cr, cb, r, g, b);
    EXPECT_NEAR(r, 0.2f, 1e-6);
    EXPECT_NEAR(g, 0.5f, 1e-6);
    EXPECT_NEAR(b, 0.9f, 1e-6);
    rgbToYcc(0.7f, 0.7f, 0.7f, y, cr, cb); // grey: no chroma
    EXPECT_NEAR(y, 0.7f, 1e-6);
    EXPECT_NEAR(cr, 0.0f, 1e-6);
    EXPECT_NEAR(cb, 0.0f, 1e-6);
}
