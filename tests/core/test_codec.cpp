// The whole codec: data set -> bundle -> model, with PSNR bounds and structural checks.
#include "relume/bundle.h"
#include "relume/encoder.h"
#include "relume/metrics.h"

#include "test_util.h"

#include <gtest/gtest.h>

using namespace relume;

namespace {

EncodeResult encodeOk(const DataSet& d, const EncodeSettings& s) {
    auto r = encodeDataSet(d, s);
    EXPECT_TRUE(r.isOk()) << r.status().message();
    return r.isOk() ? std::move(*r) : EncodeResult{};
}

void expectFinite(const Model& m) {
    for (float v : m.eigenRgb)
        ASSERT_TRUE(std::isfinite(v));
    for (float v : m.meanRgb)
        ASSERT_TRUE(std::isfinite(v));
    for (float v : m.coeff)
        ASSERT_TRUE(std::isfinite(v));
}

} // namespace

TEST(Codec, SampleSceneRoundTripAtDefaults) {
    DataSet d = test::smallSample(64, 6, 8);
    EncodeResult r = encodeOk(d, EncodeSettings{});
    ASSERT_TRUE(r.stats.evaluated);
    // 64x64 has only 16 blocks, each crossing shadow edges: k = 9 of 48 images is the limit
    // here (measured 25.1 dB; all components at high rates reach > 50 dB, see below).
    EXPECT_GT(r.stats.metrics.psnr, 24.0);
    EXPECT_GT(r.stats.ratio, 5.0);
    EXPECT_EQ(r.stats.bundleBytes, r.bundle.size());
    EXPECT_EQ(r.stats.metaBytes + r.stats.meanBytes + r.stats.eigenBytes + r.stats.coeffBytes,
              r.bundle.size());
    expectFinite(r.model);
    // A reader of the bytes gets exactly the encoder's model.
    auto again = decodeBundle(r.bundle);
    ASSERT_TRUE(again.isOk());
    EXPECT_EQ(again->coeff, r.model.coeff);
    EXPECT_EQ(again->eigenRgb, r.model.eigenRgb);
    // eval on the decoded model gives the encoder's figures.
    auto metrics = evaluateModel(d, *again);
    ASSERT_TRUE(metrics.isOk());
    EXPECT_DOUBLE_EQ(metrics->psnr, r.stats.metrics.psnr);
}

TEST(Codec, MoreBitsAndComponentsGiveMorePsnr) {
    DataSet d = test::smallSample(48, 5, 6);
    EncodeSettings lo = test::paperDefaults();
    lo.k = 2;
    lo.rates.eigen = 1.0;
    lo.rates.coeff = 2.0;
    EncodeSettings hi = test::paperDefaults();
    hi.k = 30;
    hi.rates.eigen = 5.0;
    hi.rates.coeff = 7.0;
    hi.rates.mean = 6.0;
    const double a = encodeOk(d, lo).stats.metrics.psnr;
    const double b = encodeOk(d, test::paperDefaults()).stats.metrics.psnr;
    const double c = encodeOk(d, hi).stats.metrics.psnr;
    EXPECT_LT(a, b);
    EXPECT_LT(b, c);
    EXPECT_GT(c, 40.0);
    // Every component kept at high rates: near-lossless.
    EncodeSettings all = hi;
    all.rates.eigen = 10;
    all.rates.coeff = 12;
    all.rates.mean = 10;
    EXPECT_GT(encodeOk(d, all).stats.metrics.psnr, 48.0);
}

TEST(Codec, DeterministicAcrossRunsAndThreadCounts) {
    DataSet d = test::smallSample(48, 4, 5);
    EncodeSettings s1;
    s1.threads = 1;
    s1.evaluate = false;
    EncodeSettings s2 = s1;
    s2.threads = 2;
    const auto a = encodeOk(d, s1).bundle;
    const auto b = encodeOk(d, s2).bundle;
    const auto c = encodeOk(d, s2).bundle;
    EXPECT_EQ(a, b);
    EXPECT_EQ(b, c);
}

TEST(Codec, OddSizesAndBlockSizes) {
    for (int block : {8, 16, 32}) {
        DataSet d = test::syntheticU8(37, 23, 9, [](int i, int x, int y, int c) {
            return (x * 5 + y * 3 + i * 20 + c * 40) % 256;
        });
        EncodeSettings s;
        s.block = block;
        s.k = 9;
        s.rates.eigen = 6;
        s.rates.coeff = 8;
        s.rates.mean = 6;
        EncodeResult r = encodeOk(d, s);
        EXPECT_EQ(r.model.layout.width, 37);
        EXPECT_EQ(r.model.layout.paddedWidth % block, 0);
        ImageF img = r.model.reconstruct(3);
        EXPECT_EQ(img.width, 37);
        EXPECT_EQ(img.height, 23);
        EXPECT_GT(r.stats.metrics.psnr, 28.0) << "block " << block;
        expectFinite(r.model);
    }
}

TEST(Codec, ConstantSingleAndRankDeficientStacks) {
    // All images identical: the mean carries everything; no NaN, near-lossless at high rate.
    DataSet same = test::syntheticU8(
        32, 32, 6, [](int, int x, int y, int c) { return (x * 7 + y * 2 + c * 30) % 256; });
    EncodeSettings s;
    s.rates.mean = 8;
    EncodeResult r = encodeOk(same, s);
    expectFinite(r.model);
    EXPECT_GT(r.stats.metrics.psnr, 40.0);
    // One image; k larger than the number of images.
    DataSet one = test::syntheticU8(20, 20, 1, [](int, int x, int, int) { return x * 10; });
    s.k = 9;
    r = encodeOk(one, s);
    expectFinite(r.model);
    EXPECT_GT(r.stats.metrics.psnr, 35.0);
    // All black.
    DataSet black = test::syntheticU8(16, 16, 4, [](int, int, int, int) { return 0; });
    r = encodeOk(black, s);
    expectFinite(r.model);
    EXPECT_EQ(r.stats.metrics.psnr, 99.0);
}

TEST(Codec, SeparatedChannelMode) {
    DataSet d = test::smallSample(32, 4, 5);
    EncodeSettings s = test::paperDefaults(); // rd codes mixed channels only
    s.color = ColorMode::Separated;
    s.k = 4;
    EncodeResult r = encodeOk(d, s);
    EXPECT_EQ(r.model.components(), 12);
    EXPECT_GT(r.stats.metrics.psnr, 21.0);
    expectFinite(r.model);
}

TEST(Codec, RejectsBadSettingsAndCancels) {
    DataSet d = test::smallSample(16, 2, 3);
    EncodeSettings s;
    s.block = 12;
    auto r = encodeDataSet(d, s);
    ASSERT_FALSE(r.isOk());
    EXPECT_EQ(r.status().code(), ErrorCode::InvalidArgument);
    s = EncodeSettings{};
    s.rates.eigen = -1;
    EXPECT_FALSE(encodeDataSet(d, s).isOk());
    r = encodeDataSet(d, EncodeSettings{}, [](std::string_view, double f) { return f < 0.2; });
    ASSERT_FALSE(r.isOk());
    EXPECT_EQ(r.status().code(), ErrorCode::Cancelled);
}

TEST(Codec, EvaluationRejectsMismatchedDataSet) {
    DataSet a = test::smallSample(32, 3, 4);
    DataSet b = test::smallSample(16, 3, 4);
    EncodeResult r = encodeOk(a, EncodeSettings{});
    auto m = evaluateModel(b, r.model);
    ASSERT_FALSE(m.isOk());
    EXPECT_NE(m.status().message().find("does not match"), std::string::npos);
}
