// Adaptive per-block rank and rate control: bits only where the scene needs them.
#include "relume/bundle.h"
#include "relume/encoder.h"
#include "relume/rate_control.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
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
        if (b % L.blocksX >= 2) {
            EXPECT_EQ(a.model.rankOf(0, b), 0) << "block " << b;
        }
    EXPECT_GT(a.model.rankOf(0, 0), 0);
    EXPECT_LT(a.stats.bundleBytes, f.stats.bundleBytes);
    EXPECT_GT(a.stats.metrics.psnr, f.stats.metrics.psnr - 0.5);
    // The decoder honours the map: coefficients beyond a block's rank are zero.
    const int nc = a.model.components();
    for (int i = 0; i < a.model.count; ++i)
        for (int c = 0; c < nc; ++c)
            for (int b = 0; b < L.count(); ++b)
                if (c >= a.model.rankOf(0, b)) {
                    ASSERT_EQ(a.model.coefficient(i, c, b), 0.0f);
                }
}

TEST(AdaptiveRank, RepeatedImagesCollapseToTheMean) {
    DataSet d = test::syntheticU8(
        32, 32, 16, [](int, int x, int y, int c) { return (x * 9 + y * 5 + c * 50) % 256; });
    EncodeSettings s;
    s.rates.mean = 6;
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

namespace {

DataSet darkSample(int size, int theta, int phi) {
    SampleSceneOptions o;
    o.width = o.height = size;
    o.thetaCount = theta;
    o.phiCount = phi;
    o.backdrop = Backdrop::Dark;
    return makeSampleDataSet(o);
}

} // namespace

TEST(RateSplit, BalancedByDefaultWithAdaptiveRankManualWithFixed) {
    DataSet d = darkSample(64, 6, 8);
    EncoderSession session(d);
    EncodeSettings s = test::paperDefaults(); // adaptive rank: balanced split
    auto a = session.encode(s);
    ASSERT_TRUE(a.isOk()) << a.status().message();
    EXPECT_EQ(a->stats.split, RateSplit::Balanced);
    EXPECT_EQ(a->stats.codingPasses, 4); // two probes, the rank pass, the final pass
    // Bits moved between the streams; the bundle records the rates it was coded with.
    EXPECT_GT(std::abs(a->stats.rates.coeff - s.rates.coeff) +
                  std::abs(a->stats.rates.eigen - s.rates.eigen),
              0.2);
    auto info = readBundleInfo(a->bundle);
    ASSERT_TRUE(info.isOk());
    EXPECT_DOUBLE_EQ(info->settings.rates.eigen, a->stats.rates.eigen);
    EXPECT_DOUBLE_EQ(info->settings.rates.coeff, a->stats.rates.coeff);
    EXPECT_DOUBLE_EQ(info->settings.rates.mean, a->stats.rates.mean);

    EncodeSettings f = test::paperDefaults();
    f.rank = RankMode::Fixed; // the method as published: exactly the rates given
    auto r = session.encode(f);
    ASSERT_TRUE(r.isOk());
    EXPECT_EQ(r->stats.split, RateSplit::Manual);
    EXPECT_EQ(r->stats.codingPasses, 1);
    EXPECT_EQ(r->stats.rates.eigen, f.rates.eigen);
    EXPECT_EQ(r->stats.rates.coeff, f.rates.coeff);
    EXPECT_EQ(r->stats.rates.mean, f.rates.mean);

    // Either split with either rank when asked; the same settings give the same bytes.
    f.split = RateSplit::Balanced;
    s.split = RateSplit::Manual;
    auto fb = session.encode(f), am = session.encode(s), am2 = session.encode(s);
    ASSERT_TRUE(fb.isOk() && am.isOk() && am2.isOk());
    EXPECT_EQ(fb->stats.split, RateSplit::Balanced);
    EXPECT_EQ(am->stats.split, RateSplit::Manual);
    EXPECT_EQ(am->stats.rates.eigen, s.rates.eigen);
    EXPECT_EQ(am->bundle, am2->bundle);
}

// The smallest bundle the settings give at a PSNR in [psnr, psnr + 0.05]: a secant search on
// one knob x (set by apply(s, x)) from xa and xb, within [lo, hi] (closer than rate control's
// 0.3 dB window).
template <class Apply>
EncodeStats atPsnrBy(EncoderSession& session, EncodeSettings s, double psnr, double xa, double xb,
                     double lo, double hi, Apply apply) {
    auto run = [&](double x) {
        apply(s, x);
        auto r = session.encode(s);
        EXPECT_TRUE(r.isOk());
        return r.isOk() ? r->stats : EncodeStats{};
    };
    EncodeStats a = run(xa), b = run(xb);
    for (int i = 0; i < 14; ++i) {
        const double aim = psnr + 0.025;
        const double x = std::clamp(
            xa + (aim - a.metrics.psnr) * (xb - xa) / (b.metrics.psnr - a.metrics.psnr), lo, hi);
        EncodeStats c = run(x);
        if (c.metrics.psnr >= psnr && c.metrics.psnr <= psnr + 0.05)
            return c;
        if (std::abs(a.metrics.psnr - aim) > std::abs(b.metrics.psnr - aim)) {
            xa = x;
            a = c;
        } else {
            xb = x;
            b = c;
        }
    }
    ADD_FAILURE() << "no encode within 0.05 dB above " << psnr;
    return {};
}

// The paper profile: one shift q of the three rates.
EncodeStats atPsnr(EncoderSession& session, const EncodeSettings& s, double psnr) {
    const double r0[3] = {s.rates.eigen, s.rates.coeff, s.rates.mean};
    return atPsnrBy(session, s, psnr, -0.5, 0.5, -12.0, 12.0, [&](EncodeSettings& t, double q) {
        t.rates.eigen = r0[0] + q;
        t.rates.coeff = r0[1] + q;
        t.rates.mean = r0[2] + q;
    });
}

// The goal on a small version of the sample scene with a flat background: at equal or
// better PSNR than fixed k with the published rates, the default encoder's bundle is much
// smaller (the 256x256 and 512x512 scenes: over 30%; this 96x96 one with 120 lights measured
// 19.6%, asserted at 15%). Adaptive rank alone and the balanced split alone both help, less.
TEST(RateSplit, AdaptiveBalancedIsSmallerThanFixedAtEqualPsnr) {
    DataSet d = darkSample(96, 10, 12);
    EncoderSession session(d);
    EncodeSettings fixed = test::paperDefaults();
    fixed.rank = RankMode::Fixed;
    auto f = session.encode(fixed);
    ASSERT_TRUE(f.isOk());
    const double psnr = f->stats.metrics.psnr, bytes = double(f->stats.bundleBytes);
    const EncodeStats best = atPsnr(session, test::paperDefaults(), psnr);
    EXPECT_EQ(best.split, RateSplit::Balanced);
    EXPECT_LT(double(best.bundleBytes), 0.85 * bytes);
    EncodeSettings rankOnly = test::paperDefaults(), splitOnly = fixed;
    rankOnly.split = RateSplit::Manual;
    splitOnly.split = RateSplit::Balanced;
    const EncodeStats r = atPsnr(session, rankOnly, psnr), b = atPsnr(session, splitOnly, psnr);
    EXPECT_LT(double(r.bundleBytes), bytes);
    EXPECT_LT(double(b.bundleBytes), bytes);
    EXPECT_LT(best.bundleBytes, r.bundleBytes);
    EXPECT_LT(best.bundleBytes, b.bundleBytes);
}

// The rd profile: its one knob, the quality.
EncodeStats atQuality(EncoderSession& session, const EncodeSettings& s, double psnr) {
    return atPsnrBy(session, s, psnr, 20.0, 40.0, 5.0, 70.0,
                    [](EncodeSettings& t, double q) { t.quality = q; });
}

// The rd default on a flat, unlit background, at the PSNR of the published method with k fixed:
// far smaller than it (the issue asks >= 30% fewer bytes; measured 88% fewer on this 96x96,
// 120-light scene, asserted at 50%), and no larger than rd with k fixed (whose steps already
// make a flat block's components quantise to nothing, so per-block ranks add little there).
TEST(RateSplit, RdDefaultLeavesAFlatBackgroundOut) {
    DataSet d = darkSample(96, 10, 12);
    EncoderSession session(d);
    EncodeSettings paper = test::paperDefaults();
    paper.rank = RankMode::Fixed;
    auto p = session.encode(paper);
    ASSERT_TRUE(p.isOk());
    const double psnr = p->stats.metrics.psnr;
    const EncodeStats rd = atQuality(session, EncodeSettings{}, psnr);
    EncodeSettings fixed;
    fixed.rank = RankMode::Fixed;
    fixed.k = 9;
    const EncodeStats rdFixed = atQuality(session, fixed, psnr);
    std::printf("[rd] %.2f dB: paper fixed %llu, rd fixed k 9 %llu, rd default %llu bytes\n", psnr,
                (unsigned long long)p->stats.bundleBytes, (unsigned long long)rdFixed.bundleBytes,
                (unsigned long long)rd.bundleBytes);
    EXPECT_LT(double(rd.bundleBytes), 0.5 * double(p->stats.bundleBytes));
    EXPECT_LE(double(rd.bundleBytes), 1.01 * double(rdFixed.bundleBytes));
}

// Rates that span more than the slider range (0 and 12 bits) once gave an empty search range
// (std::clamp with lo > hi: undefined, an abort under _GLIBCXX_ASSERTIONS) and the wrong advice
// "raise --k". Each rate now clamps on its own, so the search can still move the rates (the
// RD model fits such clamped shifts poorly: the figure is asserted to move toward the target).
TEST(RateControl, RatesSpanningMoreThanTheRangeStillSearch) {
    DataSet d = test::smallSample(48, 5, 6);
    EncoderSession session(d);
    EncodeSettings s = test::paperDefaults();
    s.rank = RankMode::Fixed;
    s.rates.eigen = 0;
    s.rates.coeff = 12;
    auto first = session.encode(s);
    ASSERT_TRUE(first.isOk());
    const double target = first->stats.metrics.psnr + 2.0;
    auto r = encodeToTarget(session, s, {RateTarget::Kind::Psnr, target});
    ASSERT_TRUE(r.isOk()) << r.status().message();
    EXPECT_EQ(r->note.find("raise --k"), std::string::npos) << r->note;
    EXPECT_GT(r->result.stats.metrics.psnr, first->stats.metrics.psnr + 1.0);
    EXPECT_GE(r->trials.size(), 2u);
}
