// Adaptive per-block rank and rate control: bits only where the scene needs them.
#include "relume/bundle.h"
#include "relume/encoder.h"
#include "relume/rate_control.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace relume;

namespace {

EncodeResult encodeOk(const DataSet& d, const EncodeSettings& s) {
    auto r = encodeDataSet(d, s);
    EXPECT_TRUE(r.isOk()) << r.status().message();
    return r.isOk() ? std::move(*r) : EncodeResult{};
}

// Left half: a lit, textured surface whose shading depends on the light; right half: a flat
// backdrop that no light changes.
DataSet halfFlat() {
    return test::syntheticU8(64, 32, 24, [](int i, int x, int y, int c) {
        if (x >= 32)
            return 40;
        const double lx = std::cos(i * 0.7), ly = std::sin(i * 1.3);
        const double v = 120 + 60 * lx * std::sin(x * 0.4) + 50 * ly * std::cos(y * 0.3) +
                         10 * ((x * 7 + y * 3 + c) % 5);
        return int(std::clamp(v, 0.0, 255.0));
    });
}

} // namespace

TEST(AdaptiveRank, FlatBlocksKeepNoComponentAndTheBundleShrinks) {
    DataSet d = halfFlat();
    EncodeSettings fixed;
    fixed.rank = RankMode::Fixed;
    EncodeSettings adaptive;
    adaptive.rank = RankMode::Adaptive;
    EncodeResult f = encodeOk(d, fixed), a = encodeOk(d, adaptive);
    // Flat blocks (right half) are their mean: rank 0.
    const BlockLayout& L = a.model.layout;
    ASSERT_EQ(a.model.rank.size(), size_t(L.count()));
    for (int b = 0; b < L.count(); ++b)
        if (b % L.blocksX >= 2)
            EXPECT_EQ(a.model.rankOf(0, b), 0) << "block " << b;
    EXPECT_GT(a.model.rankOf(0, 0), 0);
    EXPECT_LT(a.stats.bundleBytes, f.stats.bundleBytes);
    EXPECT_GT(a.stats.metrics.psnr, f.stats.metrics.psnr - 0.5);
    // The decoder honours the map: coefficients beyond a block's rank are zero.
    const int nc = a.model.components();
    for (int i = 0; i < a.model.count; ++i)
        for (int c = 0; c < nc; ++c)
            for (int b = 0; b < L.count(); ++b)
                if (c >= a.model.rankOf(0, b))
                    ASSERT_EQ(a.model.coefficient(i, c, b), 0.0f);
}

TEST(AdaptiveRank, RepeatedImagesCollapseToTheMean) {
    DataSet d = test::syntheticU8(
        32, 32, 16, [](int, int x, int y, int c) { return (x * 9 + y * 5 + c * 50) % 256; });
    EncodeSettings s;
    s.rateMean = 6;
    EncodeResult r = encodeOk(d, s);
    for (uint8_t k : r.model.rank)
        EXPECT_EQ(k, 0);
    EXPECT_EQ(r.stats.meanRank, 0.0);
    EXPECT_GT(r.stats.metrics.psnr, 40.0);
    EXPECT_LT(r.stats.coeffBytes + r.stats.eigenBytes, r.stats.meanBytes);
}

TEST(AdaptiveRank, GreySceneHasNoChroma) {
    DataSet d = test::syntheticU8(
        32, 32, 12, [](int i, int x, int y, int) { return (x * 3 + y * 4 + i * 15) % 256; });
    EncodeResult r = encodeOk(d, EncodeSettings{});
    const size_t ps = r.model.planeSize();
    for (int c = 0; c < r.model.components(); ++c)
        for (int ch = 1; ch < 3; ++ch)
            for (size_t p = 0; p < ps; ++p)
                ASSERT_EQ(r.model.eigenYcc[(size_t(c) * 3 + ch) * ps + p], 0.0f);
}

TEST(AdaptiveRank, FixedModeKeepsKEverywhereWithEnoughImages) {
    DataSet d = test::smallSample(32, 4, 5);
    EncodeSettings s;
    s.rank = RankMode::Fixed;
    s.k = 5;
    EncodeResult r = encodeOk(d, s);
    for (int b = 0; b < r.model.layout.count(); ++b)
        EXPECT_LE(r.model.rankOf(0, b), 5);
    EXPECT_NEAR(r.stats.meanRank, 5.0, 0.5);
    auto info = readBundleInfo(r.bundle);
    ASSERT_TRUE(info.isOk());
    EXPECT_EQ(info->settings.rankMode, uint8_t(RankMode::Fixed));
}

TEST(RateControl, TargetPsnrLandsWithinTolerance) {
    DataSet d = test::smallSample(48, 5, 6);
    EncoderSession session(d);
    EncodeSettings base;
    base.k = 16;
    auto first = session.encode(base);
    ASSERT_TRUE(first.isOk());
    const double target = first->stats.metrics.psnr - 1.5;
    auto r = encodeToTarget(session, base, {RateTarget::Kind::Psnr, target});
    ASSERT_TRUE(r.isOk()) << r.status().message();
    EXPECT_TRUE(r->reached) << r->note;
    EXPECT_NEAR(r->result.stats.metrics.psnr, target, kPsnrTolerance);
    EXPECT_LE(r->trials.size(), 10u);
    EXPECT_LT(r->result.stats.bundleBytes, first->stats.bundleBytes);
    EXPECT_TRUE(r->result.stats.pcaReused);
}

TEST(RateControl, TargetSizeLandsJustUnder) {
    DataSet d = test::smallSample(48, 5, 6);
    EncoderSession session(d);
    EncodeSettings base;
    auto first = session.encode(base);
    ASSERT_TRUE(first.isOk());
    const double target = 0.7 * double(first->stats.bundleBytes);
    auto r = encodeToTarget(session, base, {RateTarget::Kind::Size, target});
    ASSERT_TRUE(r.isOk()) << r.status().message();
    EXPECT_TRUE(r->reached) << r->note;
    EXPECT_LE(double(r->result.stats.bundleBytes), target);
    EXPECT_GE(double(r->result.stats.bundleBytes), target * (1 - kSizeTolerance));
    EXPECT_TRUE(r->result.stats.evaluated);
}

TEST(RateControl, UnreachableTargetSaysWhy) {
    DataSet d = test::smallSample(32, 4, 5);
    EncoderSession session(d);
    EncodeSettings base;
    base.k = 2;
    auto r = encodeToTarget(session, base, {RateTarget::Kind::Psnr, 80.0});
    ASSERT_TRUE(r.isOk()) << r.status().message();
    EXPECT_FALSE(r->reached);
    EXPECT_NE(r->note.find("raise --k"), std::string::npos) << r->note;
    EXPECT_FALSE(encodeToTarget(session, base, {RateTarget::Kind::Size, -5}).isOk());
}
