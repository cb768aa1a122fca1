// The benchmark's pieces: the matching of peers at equal PSNR, the per-pixel basis peers, and the
// stage sweeps (which must equal what the encoder writes). Its figures are drawn by the studio's
// plot renderer, tested in tests/ui/test_plot_render.cpp.
#include "relume/bench_codec.h"
#include "relume/bench_peers.h"
#include "relume/bench_sweeps.h"
#include "relume/bench_table.h"
#include "relume/encoder.h"
#include "relume/image_io.h"
#include "relume/light_file.h"
#include "relume/metrics.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <numbers>
#include <unistd.h>

namespace relume {
namespace {

// --- matching at equal PSNR -----------------------------------------------------------------

PeerPoint pt(double psnr, double ratio, const std::string& s = "") {
    PeerPoint p;
    p.peer = "x";
    p.setting = s;
    p.psnr = psnr;
    p.ratio = ratio;
    p.bytes = 1;
    return p;
}

TEST(BenchMatch, ParetoFrontDropsDominatedPoints) {
    const auto f = paretoFront(
        {pt(30, 10, "a"), pt(32, 12, "b"), pt(35, 5, "c"), pt(31, 4, "d"), pt(NAN, 100, "nan")});
    ASSERT_EQ(f.size(), 2u);
    EXPECT_EQ(f[0].setting, "b");
    EXPECT_EQ(f[1].setting, "c");
}

TEST(BenchMatch, InterpolatesLogRatioBetweenTheBracketingPoints) {
    const std::vector<PeerPoint> pts = {pt(30, 100, "lo"), pt(40, 10, "hi"), pt(20, 1000, "x")};
    const MatchedRatio m = ratioAtPsnr(pts, 35);
    ASSERT_TRUE(m.found);
    EXPECT_NEAR(m.ratio, std::sqrt(1000.0), 1e-9); // geometric midpoint of 100 and 10
    EXPECT_EQ(m.below.setting, "lo");
    EXPECT_EQ(m.above.setting, "hi");
    EXPECT_LE(m.below.psnr, 35);
    EXPECT_GE(m.above.psnr, 35);
    const MatchedRatio exact = ratioAtPsnr(pts, 40);
    ASSERT_TRUE(exact.found);
    EXPECT_DOUBLE_EQ(exact.ratio, 10);
}

TEST(BenchMatch, NeverExtrapolates) {
    const std::vector<PeerPoint> pts = {pt(30, 100), pt(40, 10)};
    const MatchedRatio high = ratioAtPsnr(pts, 41);
    EXPECT_FALSE(high.found);
    EXPECT_NE(high.note.find("not reached"), std::string::npos);
    const MatchedRatio low = ratioAtPsnr(pts, 29);
    EXPECT_FALSE(low.found);
    EXPECT_NE(low.note.find("above"), std::string::npos);
    EXPECT_FALSE(ratioAtPsnr({}, 30).found);
}

// --- basis peers ------------------------------------------------------------------------------

TEST(BenchBasis, HarmonicsAreOrthonormalOnTheirDomain) {
    // Midpoint quadrature in (cos theta, phi).
    for (BasisKind kind : {BasisKind::SphericalHarmonics, BasisKind::HemisphericalHarmonics}) {
        const int order = 3, T = basisTerms(kind, order);
        ASSERT_EQ(T, 9);
        const bool hemi = kind == BasisKind::HemisphericalHarmonics;
        const int nz = 200, np = 200;
        const double z0 = hemi ? 0 : -1, dz = (1 - z0) / nz, dp = 2 * std::numbers::pi / np;
        std::vector<double> gram(static_cast<size_t>(T) * T, 0.0), v(static_cast<size_t>(T));
        for (int i = 0; i < nz; ++i)
            for (int j = 0; j < np; ++j) {
                const double z = z0 + (i + 0.5) * dz, p = (j + 0.5) * dp;
                const double s = std::sqrt(1 - z * z);
                evaluateBasis(kind, order, {s * std::cos(p), s * std::sin(p), z}, v.data());
                for (int a = 0; a < T; ++a)
                    for (int b = 0; b < T; ++b)
                        gram[size_t(a) * T + b] += v[size_t(a)] * v[size_t(b)] * dz * dp;
            }
        for (int a = 0; a < T; ++a)
            for (int b = 0; b < T; ++b)
                EXPECT_NEAR(gram[size_t(a) * T + b], a == b ? 1.0 : 0.0, 2e-3)
                    << basisName(kind) << " " << a << "," << b;
    }
}

TEST(BenchBasis, PtmIsBiquadraticInTheProjectedDirection) {
    double v[6];
    evaluateBasis(BasisKind::Ptm, 2, Eigen::Vector3d(0.6, 0, 0.8), v);
    EXPECT_NEAR(v[0], 0.36, 1e-12);
    EXPECT_NEAR(v[1], 0, 1e-12);
    EXPECT_NEAR(v[3], 0.6, 1e-12);
    EXPECT_NEAR(v[5], 1, 1e-12);
    EXPECT_EQ(basisTerms(BasisKind::Ptm, 7), 6);
}

TEST(BenchBasis, FitRecoversAStackThatIsExactlyBiquadratic) {
    // Linear-transfer 8-bit stack whose pixels are biquadratic in (lx, ly): PTM fits it.
    DataSet d = test::syntheticU8(
        16, 16, 24,
        [](int i, int x, int y, int c) {
            const double t = 0.2 + 1.2 * (i + 0.5) / 24, p = 2.4 * i;
            const double lx = std::sin(t) * std::cos(p), ly = std::sin(t) * std::sin(p);
            return int(
                std::lround(100 + 40 * lx + 30 * ly * (x / 16.0) + 20 * lx * lx + 10 * c + y));
        },
        Transfer::Linear);
    auto fit = fitBasis(d, BasisKind::Ptm, 2);
    ASSERT_TRUE(fit) << fit.status().message();
    auto exact = codeBasisFit(d, *fit, -1);
    ASSERT_TRUE(exact);
    EXPECT_GT(exact->psnr, 45); // only the 8-bit rounding of the input remains
    auto coarse = codeBasisFit(d, *fit, 2);
    auto fine = codeBasisFit(d, *fit, 8);
    ASSERT_TRUE(coarse && fine);
    EXPECT_LT(coarse->bytes, fine->bytes);
    EXPECT_LT(coarse->psnr, fine->psnr);
    EXPECT_NEAR(fine->ratio, 16.0 * 16 * 3 * 24 / double(fine->bytes), 1e-9);
}

// --- sweeps -----------------------------------------------------------------------------------

TEST(BenchSweeps, StagesCodedAloneEqualTheEncoders) {
    const DataSet d = test::smallSample(32, 4, 5);
    EncodeSettings s;
    s.profile = Profile::Paper; // the stages of the method as published
    s.k = 4;
    s.rank = RankMode::Fixed;
    s.evaluate = true;
    auto enc = encodeDataSet(d, s);
    ASSERT_TRUE(enc) << enc.status().message();
    auto exact = unquantizedModel(d, s);
    ASSERT_TRUE(exact) << exact.status().message();
    auto mean = codeMeanStage(*exact, s.rates.mean);
    auto eigen = codeEigenStage(*exact, s.rates.eigen);
    auto coeff = codeCoefficientStage(*exact, s.rates.coeff);
    ASSERT_TRUE(mean && eigen && coeff);
    EXPECT_NEAR(eigen->mse, enc->stats.eigenPlaneMse, 1e-12);
    EXPECT_NEAR(mean->mse, enc->stats.meanPlaneMse, 1e-12);
    EXPECT_NEAR(coeff->mse, enc->stats.coeffMse, 1e-12);
    const Model coded = withStages(*exact, &*mean, &*eigen, &*coeff);
    auto err = stackError(d, coded);
    ASSERT_TRUE(err);
    EXPECT_NEAR(err->psnr, enc->stats.metrics.psnr, 1e-6);
    // stackError is evaluateModel's figure.
    auto ref = evaluateModel(d, enc->model);
    auto mine = stackError(d, enc->model);
    ASSERT_TRUE(ref && mine);
    EXPECT_NEAR(mine->psnr, ref->psnr, 1e-9);
    EXPECT_NEAR(mine->mse8, ref->mse, 1e-9);
}

TEST(BenchSweeps, RateDistortionRowsAreTheEncodersBundles) {
    const DataSet d = test::smallSample(32, 4, 5);
    for (RankMode mode : {RankMode::Fixed, RankMode::Adaptive}) {
        EncodeSettings base;
        base.profile = Profile::Paper; // R_B and R_A are the paper profile's rates
        base.rank = mode;
        auto rows = sweepRateDistortion(d, {3}, {1, 3}, {2, 5}, base);
        ASSERT_TRUE(rows) << rows.status().message();
        ASSERT_EQ(rows->size(), 4u);
        const RdRow& r = (*rows)[3]; // k 3, R_B 3, R_A 5
        EXPECT_EQ(r.rates.eigen, 3);
        EXPECT_EQ(r.rates.coeff, 5);
        EncodeSettings s = base;
        s.k = 3;
        s.rates.eigen = 3;
        s.rates.coeff = 5;
        auto enc = encodeDataSet(d, s);
        ASSERT_TRUE(enc);
        EXPECT_EQ(r.bytes, enc->stats.bundleBytes) << rankModeName(mode);
        EXPECT_NEAR(r.psnr, enc->stats.metrics.psnr, 1e-9);
        EXPECT_NEAR(r.ratio, enc->stats.ratio, 1e-12);
        // More bits, more bytes.
        EXPECT_LT((*rows)[0].bytes, (*rows)[3].bytes);
    }
}

TEST(BenchSweeps, PsnrRisesWithKAndIsExactAtFullRank) {
    const DataSet d = test::smallSample(32, 3, 4); // 12 images
    for (ColorMode mode : {ColorMode::Mixed, ColorMode::Separated}) {
        auto rows = sweepComponents(d, mode, 12, PcaOptions{});
        ASSERT_TRUE(rows) << rows.status().message();
        ASSERT_EQ(rows->size(), 12u);
        for (size_t i = 1; i < rows->size(); ++i) {
            EXPECT_GE((*rows)[i].psnr, (*rows)[i - 1].psnr - 1e-9) << i;
            EXPECT_LE((*rows)[i].mseLinear, (*rows)[i - 1].mseLinear * (1 + 1e-9) + 1e-15);
        }
        // m components reconstruct every image (up to float rounding of the 8-bit view).
        EXPECT_GT(rows->back().psnr, 55);
        EXPECT_LT(rows->back().mseLinear, 1e-9);
    }
    // Truncating a k = 6 model to 3 gives the k = 3 sweep point.
    EncodeSettings s;
    s.profile = Profile::Paper;
    s.k = 6;
    auto m6 = unquantizedModel(d, s);
    ASSERT_TRUE(m6);
    auto rows = sweepComponents(d, ColorMode::Mixed, 6, PcaOptions{});
    auto e3 = stackError(d, truncateComponents(*m6, 3));
    ASSERT_TRUE(rows && e3);
    EXPECT_NEAR(e3->psnr, (*rows)[2].psnr, 1e-6);
}

TEST(BenchSweeps, StageErrorFallsWithRate) {
    const DataSet d = test::smallSample(32, 4, 5);
    EncodeSettings s;
    s.profile = Profile::Paper;
    s.k = 4;
    auto exact = unquantizedModel(d, s);
    ASSERT_TRUE(exact);
    auto eig = sweepEigenRate(d, *exact, {0.5, 2, 5});
    auto coe = sweepCoeffRate(d, *exact, {0.5, 2, 5});
    ASSERT_TRUE(eig && coe);
    for (const auto* rows : {&*eig, &*coe})
        for (size_t i = 1; i < rows->size(); ++i) {
            EXPECT_LT((*rows)[i].stageMse, (*rows)[i - 1].stageMse);
            EXPECT_GT((*rows)[i].bytes, (*rows)[i - 1].bytes);
            EXPECT_GE((*rows)[i].psnr, (*rows)[i - 1].psnr - 0.05);
        }
}

TEST(BenchSweeps, LightsAndTruthFromSamples) {
    const DataSet d = test::smallSample(16, 3, 4);
    EncodeSettings s;
    s.profile = Profile::Paper;
    s.k = 2;
    auto m = unquantizedModel(d, s);
    ASSERT_TRUE(m);
    for (bool onGrid : {true, false}) {
        const auto lights = benchLights(*m, 4, onGrid, 1);
        ASSERT_EQ(lights.size(), 4u);
        double sum = 0;
        for (const Light& l : lights) {
            sum += l.intensity;
            EXPECT_NEAR(l.dir.norm(), 1, 1e-9);
        }
        EXPECT_NEAR(sum, 1, 1e-12);
        const ImageF truth = truthFromSamples(d, lights);
        EXPECT_EQ(truth.empty(), !onGrid); // off-grid lights have no truth in the input
    }
    Light one;
    one.dir = d.directions[5];
    const ImageF t = truthFromSamples(d, {one});
    const ImageF img = d.stack.linearImage(5);
    ASSERT_EQ(t.data.size(), img.data.size());
    for (size_t v = 0; v < t.data.size(); v += 97)
        EXPECT_FLOAT_EQ(t.data[v], img.data[v]);
}

TEST(BenchSweeps, VideoFramesAreThetaMajor) {
    const DataSet d = test::smallSample(16, 3, 4);
    const auto order = videoFrameOrder(d);
    ASSERT_EQ(order.size(), 12u);
    double prevTheta = -1, prevPhi = -1;
    for (int f = 0; f < 12; ++f) {
        double t, p;
        directionToAngles(d.directions[size_t(order[size_t(f)])], t, p);
        if (f % 4 == 0) {
            EXPECT_GT(t, prevTheta);
        } else {
            EXPECT_NEAR(t, prevTheta, 1e-9);
            EXPECT_GT(p, prevPhi);
        }
        prevTheta = t;
        prevPhi = p;
    }
}

TEST(BenchPeers, JpegQualityTradesBytesForError) {
    const DataSet d = test::smallSample(32, 2, 3);
    const std::string dir =
        (std::filesystem::temp_directory_path() / ("relume_bench_jpeg_" + std::to_string(getpid())))
            .string();
    auto lo = jpegPeer(d, 10, dir);
    auto hi = jpegPeer(d, 95, dir);
    std::filesystem::remove_all(dir);
    ASSERT_TRUE(lo) << lo.status().message();
    ASSERT_TRUE(hi) << hi.status().message();
    EXPECT_LT(lo->bytes, hi->bytes);
    EXPECT_LT(lo->psnr, hi->psnr);
    EXPECT_GT(hi->psnr, 30);
}

TEST(BenchPeers, VideoWithoutFfmpegSaysSo) {
    const DataSet d = test::smallSample(16, 2, 3);
    FfmpegInfo none;
    auto r = videoPeer(d, none, "libx264", 23, "/tmp");
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), ErrorCode::Unsupported);
    EXPECT_NE(r.status().message().find("ffmpeg is not installed"), std::string::npos);
    FfmpegInfo some;
    some.found = true;
    auto bad = videoPeer(d, some, "libvpx", 23, "/tmp");
    EXPECT_FALSE(bad);
}

TEST(BenchPeers, VideoRoundTripThroughFfmpeg) {
    const FfmpegInfo ff = probeFfmpeg();
    if (!ff.found || !ff.x264)
        GTEST_SKIP() << "ffmpeg with libx264 is not installed";
    const DataSet d = test::smallSample(16, 2, 3); // tiny: the cost is ffmpeg start-up
    const std::string dir = (std::filesystem::temp_directory_path() /
                             ("relume_bench_video_" + std::to_string(getpid())))
                                .string();
    auto fine = videoPeer(d, ff, "libx264", 10, dir, 1);
    std::filesystem::remove_all(dir);
    ASSERT_TRUE(fine) << fine.status().message();
    EXPECT_GT(fine->psnr, 30); // 4:4:4 at CRF 10: only the colour conversion's rounding is left
    EXPECT_GT(fine->bytes, 0u);
    EXPECT_NEAR(fine->ratio, 16.0 * 16 * 3 * 6 / double(fine->bytes), 1e-9);
    EXPECT_EQ(fine->peer, "H.264");
}

TEST(BenchTable, CsvQuotesAndMarkdownEscapes) {
    BenchTable t{"x", {"a", "b"}, {}};
    t.add({"1,5", "say \"hi\""});
    t.add({"p|q", fixed(NAN, 2)});
    EXPECT_EQ(t.csv(), "a,b\n\"1,5\",\"say \"\"hi\"\"\"\np|q,\n");
    const std::string md = t.markdown();
    EXPECT_NE(md.find("| a | b |\n|---|---|\n"), std::string::npos);
    EXPECT_NE(md.find("p\\|q"), std::string::npos);
    EXPECT_EQ(fixed(1.26, 1), "1.3");
    EXPECT_EQ(secondsText(12.34), "12.3");
}

TEST(BenchSweeps, SyntheticModelAndStream) {
    const Model m = syntheticModel(40, 24, 3, 2, 3, 7);
    EXPECT_EQ(m.count, 6);
    EXPECT_EQ(m.layout.paddedWidth, 48);
    EXPECT_EQ(frameBytes(m), (size_t(3) * 48 * 32 * 3 + 48 * 32 * 3) * sizeof(float));
    RelightEngine engine(std::make_shared<const Model>(m));
    const auto rows = timeRelighting(engine, {1, 4}, true, {}, 1);
    ASSERT_EQ(rows.size(), 2u);
    EXPECT_GT(rows[0].seconds, 0);
    EXPECT_EQ(rows[0].psnr, 0); // no truth
    EXPECT_GT(streamSeconds(1 << 20, 2), 0);
}

// --- codec comparison: curve math -------------------------------------------------------------

// A curve of log(bytes) = f(psnr) sampled at the given PSNRs.
std::vector<RdSample> curve(const std::vector<double>& psnr,
                            const std::function<double(double)>& logBytes) {
    std::vector<RdSample> out;
    for (double d : psnr)
        out.push_back({d, std::exp(logBytes(d))});
    return out;
}

const RdInterp kAllInterps[] = {RdInterp::Pchip, RdInterp::Cubic, RdInterp::Linear};

TEST(BenchCodec, RdFrontDropsDominatedPoints) {
    const auto f = rdFront({{30, 1000}, {32, 900}, {34, 2000}, {33, 2500}, {NAN, 5}, {36, 0}});
    ASSERT_EQ(f.size(), 2u);
    EXPECT_EQ(f[0].psnr, 32);
    EXPECT_EQ(f[0].bytes, 900);
    EXPECT_EQ(f[1].psnr, 34);
    EXPECT_EQ(f[1].bytes, 2000);
    PeerPoint p;
    p.psnr = 31;
    p.bytes = 77;
    const auto s = rdSamples({p});
    ASSERT_EQ(s.size(), 1u);
    EXPECT_EQ(s[0].psnr, 31);
    EXPECT_EQ(s[0].bytes, 77);
}

TEST(BenchCodec, HalfTheBytesEverywhereIsMinusFiftyPercent) {
    const auto ref = curve({30, 34, 38, 42}, [](double d) { return std::log(1000.0) + 0.17 * d; });
    auto test = ref;
    for (auto& p : test)
        p.bytes /= 2;
    for (RdInterp m : kAllInterps) {
        const BdRate r = bdRate(ref, test, m);
        ASSERT_TRUE(r.ok) << rdInterpName(m);
        EXPECT_NEAR(r.rate, -0.5, 1e-12) << rdInterpName(m);
        EXPECT_DOUBLE_EQ(r.psnrLo, 30);
        EXPECT_DOUBLE_EQ(r.psnrHi, 42);
        EXPECT_NEAR(bdRate(test, ref, m).rate, 1.0, 1e-12); // the reverse: twice the bytes
    }
}

TEST(BenchCodec, BdRateIntegratesOverTheOverlapOnly) {
    // Bytes double every 4 dB; the test reaches each size 1 dB higher (31..43 against 30..42):
    // at equal PSNR it needs 2^(-1/4) of the bytes. Exact for every interpolation (log-linear).
    auto lb = [](double d) { return std::log(1000.0) + (d - 30) / 4 * std::log(2.0); };
    const auto ref = curve({30, 34, 38, 42}, lb);
    const auto test = curve({31, 35, 39, 43}, [&](double d) { return lb(d - 1); });
    for (RdInterp m : kAllInterps) {
        const BdRate r = bdRate(ref, test, m);
        ASSERT_TRUE(r.ok);
        EXPECT_DOUBLE_EQ(r.psnrLo, 31);
        EXPECT_DOUBLE_EQ(r.psnrHi, 42);
        EXPECT_NEAR(r.rate, std::pow(2.0, -0.25) - 1, 1e-12) << rdInterpName(m);
    }
    const BdRate none = bdRate(ref, curve({43, 47}, lb));
    EXPECT_FALSE(none.ok);
    EXPECT_NE(none.note.find("do not overlap"), std::string::npos);
    EXPECT_FALSE(bdRate(ref, curve({35}, lb)).ok); // one point is no curve
}

TEST(BenchCodec, BdRateOfAQuadraticExcessHasItsKnownValue) {
    // log10 bytes: reference 0.1 D, test 0.1 D + 0.001 (D - 30)^2 on D = 30, 33, ..., 45.
    // Exact mean excess over [30, 45]: 0.001 * 15^2 / 3 = 0.075 (the cubic fit is exact);
    // piecewise linear (trapezoids): 3 * (0.009 + 0.036 + 0.081 + 0.144 + 0.225 / 2) / 15 =
    // 0.0765; PCHIP lies between them.
    const double ln10 = std::log(10.0);
    const std::vector<double> d = {30, 33, 36, 39, 42, 45};
    const auto ref = curve(d, [&](double x) { return 0.1 * x * ln10; });
    const auto test =
        curve(d, [&](double x) { return (0.1 * x + 0.001 * (x - 30) * (x - 30)) * ln10; });
    const BdRate cubic = bdRate(ref, test, RdInterp::Cubic);
    const BdRate linear = bdRate(ref, test, RdInterp::Linear);
    const BdRate pchip = bdRate(ref, test, RdInterp::Pchip);
    ASSERT_TRUE(cubic.ok && linear.ok && pchip.ok);
    EXPECT_NEAR(cubic.rate, std::pow(10.0, 0.075) - 1, 1e-9);
    EXPECT_NEAR(linear.rate, std::pow(10.0, 0.0765) - 1, 1e-9);
    EXPECT_GT(pchip.rate, std::pow(10.0, 0.0745) - 1);
    EXPECT_LT(pchip.rate, std::pow(10.0, 0.0765) - 1);
}

TEST(BenchCodec, InterpolationPassesThroughThePointsAndNeverExtrapolates) {
    const std::vector<RdSample> two = {{30, 1000}, {40, 10000}};
    for (RdInterp m : kAllInterps) {
        double v = 0;
        ASSERT_TRUE(logBytesAt(two, 35, m, v));
        EXPECT_NEAR(std::exp(v), std::sqrt(1e7), 1e-6) << rdInterpName(m); // geometric midpoint
        ASSERT_TRUE(logBytesAt(two, 40, m, v));
        EXPECT_NEAR(std::exp(v), 10000, 1e-6);
        EXPECT_FALSE(logBytesAt(two, 40.01, m, v));
        EXPECT_FALSE(logBytesAt(two, 29.99, m, v));
        EXPECT_FALSE(logBytesAt({}, 35, m, v));
    }
    // PCHIP is monotone and stays between neighbouring points, even across a sharp knee.
    const std::vector<RdSample> knee = {{30, 1000}, {31, 1100}, {40, 50000}, {41, 51000}};
    double prev = -1e300;
    for (double x = 30; x <= 41; x += 0.05) {
        double v = 0;
        ASSERT_TRUE(logBytesAt(knee, x, RdInterp::Pchip, v));
        EXPECT_GE(v, prev - 1e-12);
        EXPECT_GE(v, std::log(1000.0) - 1e-12);
        EXPECT_LE(v, std::log(51000.0) + 1e-12);
        prev = v;
    }
    for (const RdSample& p : knee) {
        double v = 0;
        ASSERT_TRUE(logBytesAt(knee, p.psnr, RdInterp::Pchip, v));
        EXPECT_NEAR(v, std::log(p.bytes), 1e-12);
    }
}

TEST(BenchCodec, GainAtMatchedPsnr) {
    const std::vector<RdSample> ref = {{30, 1000}, {40, 10000}};
    const MatchedGain g = gainAtPsnr(ref, {35, 1000});
    ASSERT_TRUE(g.found);
    EXPECT_NEAR(g.referenceBytes, std::sqrt(1e7), 1e-6);
    EXPECT_NEAR(g.gain, std::sqrt(10.0), 1e-9); // the reference needs 3.16x the bytes
    const MatchedGain out = gainAtPsnr(ref, {45, 1000});
    EXPECT_FALSE(out.found);
    EXPECT_NE(out.note.find("not 45.00 dB"), std::string::npos);
}

// --- codec comparison: frame orders -----------------------------------------------------------

TEST(BenchCodec, NearestNeighbourOrderStartsAtTheZenithAndWalksToTheNearest) {
    // Worked by hand (cosines between the normalised directions): zenith 1; nearest to it 4
    // (0.862); from 4: 2 (0.858) before 0 (0.666) and 3 (-0.238); from 2: 0 (0.948); then 3.
    const std::vector<Eigen::Vector3d> dirs = {
        {1, 0, 0.2}, {0, 0, 1}, {0.9, 0.1, 0.5}, {-1, 0, 0.3}, {0.5, 0, 0.85}};
    EXPECT_EQ(nearestNeighbourOrder(dirs), (std::vector<int>{1, 4, 2, 0, 3}));
    // No light at the zenith: the highest one starts. Ties go to the lower index.
    const std::vector<Eigen::Vector3d> tie = {{1, 0, 1}, {-1, 0, 1}, {0, 0.2, 1}};
    EXPECT_EQ(nearestNeighbourOrder(tie), (std::vector<int>{2, 0, 1}));
    EXPECT_TRUE(nearestNeighbourOrder({}).empty());
    // Lengths do not matter, only directions.
    const std::vector<Eigen::Vector3d> scaled = {
        {10, 0, 2}, {0, 0, 0.1}, {9, 1, 5}, {-3, 0, 0.9}, {1, 0, 1.7}};
    EXPECT_EQ(nearestNeighbourOrder(scaled), (std::vector<int>{1, 4, 2, 0, 3}));
    EXPECT_NEAR(pathAngle({{0, 0, 1}, {1, 0, 0}, {0, 1, 0}}, {0, 1, 2}), std::numbers::pi, 1e-12);
}

TEST(BenchCodec, NearestNeighbourOrderIsAPermutationAndASmoothPath) {
    const DataSet d = test::smallSample(16, 5, 8);
    const auto nn = nearestNeighbourOrder(d.directions);
    ASSERT_EQ(nn.size(), size_t(d.count()));
    std::vector<int> sorted = nn;
    std::sort(sorted.begin(), sorted.end());
    for (int i = 0; i < d.count(); ++i)
        EXPECT_EQ(sorted[size_t(i)], i);
    double z = -2;
    for (const auto& v : d.directions)
        z = std::max(z, v.normalized().z());
    EXPECT_DOUBLE_EQ(d.directions[size_t(nn[0])].normalized().z(), z);
    // Greedy steps: never a longer path than theta-major rings on a grid.
    EXPECT_LE(pathAngle(d.directions, nn), pathAngle(d.directions, videoFrameOrder(d)) + 1e-9);
}

// --- codec comparison: the sweeps -------------------------------------------------------------

TEST(BenchCodec, RelumeSweepsReuseThePcaAndTradeBytesForPsnr) {
    const DataSet d = test::smallSample(32, 3, 4);
    EncodeSettings base;
    base.k = 4;
    const auto settings = paperProfileSettings(base, {0.5, 1, 2});
    ASSERT_EQ(settings.size(), 3u);
    EXPECT_EQ(settings[1].profile, Profile::Paper);
    EXPECT_EQ(settings[1].rank, RankMode::Fixed);
    EXPECT_EQ(settings[1].k, 9); // the method's k, whatever the base's
    EXPECT_EQ(paperProfileSettings(base, {1}, 4)[0].k, 4);
    EXPECT_DOUBLE_EQ(settings[1].rates.eigen, 3);
    EXPECT_DOUBLE_EQ(settings[1].rates.coeff, 4);
    EXPECT_DOUBLE_EQ(settings[2].rates.mean, 6);
    auto rows = sweepRelume(d, settings, "paper");
    ASSERT_TRUE(rows) << rows.status().message();
    ASSERT_EQ(rows->size(), 3u);
    for (size_t i = 0; i < rows->size(); ++i) {
        const RelumePoint& p = (*rows)[i];
        EXPECT_EQ(p.point.peer, "paper");
        EXPECT_EQ(p.pcaReused, i > 0);
        if (i > 0) {
            EXPECT_GT(p.point.bytes, (*rows)[i - 1].point.bytes);
            EXPECT_GT(p.point.psnr, (*rows)[i - 1].point.psnr);
        }
    }
    // A point is the encoder's own bundle for its setting.
    EncodeSettings one = settings[1];
    auto e = encodeDataSet(d, one);
    ASSERT_TRUE(e);
    EXPECT_EQ((*rows)[1].point.bytes, e->stats.bundleBytes);
    EXPECT_NEAR((*rows)[1].point.psnr, e->stats.metrics.psnr, 1e-6);
    const auto rd = rdProfileSettings(base, {30, 40});
    ASSERT_EQ(rd.size(), 2u);
    EXPECT_EQ(rd[0].profile, Profile::Rd);
    EXPECT_DOUBLE_EQ(rd[1].quality, 40);
    const auto sc = scaledRateSettings(base, {2});
    EXPECT_DOUBLE_EQ(sc[0].rates.coeff, 2 * base.rates.coeff);
    EXPECT_EQ(sc[0].rank, base.rank);
}

TEST(BenchCodec, X265InRgbTradesBytesForPsnr) {
    const FfmpegInfo ff = probeFfmpeg();
    if (!ff.found || !ff.x265)
        GTEST_SKIP() << "ffmpeg with libx265 is not installed";
    const DataSet d = test::smallSample(32, 2, 3);
    const std::string dir =
        (std::filesystem::temp_directory_path() / ("relume_bench_x265_" + std::to_string(getpid())))
            .string();
    X265Variant v;
    v.preset = "medium";
    auto pts = sweepX265(d, ff, v, {4, 36}, dir, 1);
    std::filesystem::remove_all(dir);
    ASSERT_TRUE(pts) << pts.status().message();
    ASSERT_EQ(pts->size(), 2u);
    EXPECT_EQ((*pts)[0].peer, "x265 medium NN-order");
    EXPECT_GT((*pts)[0].bytes, (*pts)[1].bytes);
    EXPECT_GT((*pts)[0].psnr, (*pts)[1].psnr);
    EXPECT_GT((*pts)[0].psnr, 40); // RGB 4:4:4 at CRF 4: no colour conversion loss
    EXPECT_NEAR((*pts)[0].ratio, 32.0 * 32 * 3 * 6 / double((*pts)[0].bytes), 1e-9);
    // A cache gives the same points back without running ffmpeg (none is given the second time).
    const std::string cache = dir + "_cache";
    auto first = sweepX265(d, ff, v, {36}, dir, 1, {}, cache);
    ASSERT_TRUE(first) << first.status().message();
    FfmpegInfo none;
    none.version = ff.version; // the cache is per ffmpeg version
    auto again = sweepX265(d, none, v, {36}, dir, 1, {}, cache);
    ASSERT_TRUE(again) << again.status().message();
    EXPECT_EQ((*again)[0].bytes, (*first)[0].bytes);
    EXPECT_DOUBLE_EQ((*again)[0].psnr, (*first)[0].psnr);
    EXPECT_DOUBLE_EQ((*again)[0].ratio, (*first)[0].ratio);
    EXPECT_FALSE(sweepX265(d, none, v, {30}, dir, 1, {}, cache)); // not cached: ffmpeg needed
    X265Variant other = v;
    other.nearestNeighbour = false; // another variant: another cache entry
    EXPECT_FALSE(sweepX265(d, none, other, {36}, dir, 1, {}, cache));
    EXPECT_NE(stackHash(d), stackHash(test::smallSample(32, 2, 4)));
    EXPECT_EQ(stackHash(d), stackHash(test::smallSample(32, 2, 3)));
    std::filesystem::remove_all(cache);
    std::filesystem::remove_all(dir);
    // gbrp is libx265's only; a frame order must be a permutation.
    VideoOptions bad;
    bad.encoder = "libx264";
    bad.pixFmt = "gbrp";
    EXPECT_FALSE(videoPeer(d, ff, bad, 20, dir));
    VideoOptions dup;
    dup.order = {0, 0, 1, 2, 3, 4};
    EXPECT_FALSE(videoPeer(d, ff, dup, 20, dir));
    std::filesystem::remove_all(dir);
}

TEST(BenchCodec, SourceFileBytesSumsTheFilesOfTheLightFile) {
    const std::string dir =
        (std::filesystem::temp_directory_path() / ("relume_bench_src_" + std::to_string(getpid())))
            .string();
    std::filesystem::create_directories(dir);
    const DataSet s = test::smallSample(16, 2, 2);
    std::vector<std::string> files;
    uint64_t total = 0;
    for (int i = 0; i < s.count(); ++i) {
        RawImage raw;
        raw.info = {16, 16, 3, SampleFormat::UInt8};
        raw.u8 = s.stack.display8(i);
        files.push_back("i" + std::to_string(i) + ".png");
        const std::string path = dir + "/" + files.back();
        ASSERT_TRUE(writeImage(path, raw));
        total += std::filesystem::file_size(path);
    }
    ASSERT_TRUE(writeLightFile(dir + "/lights.lp", files, s.directions));
    auto d = loadDataSet(dir);
    ASSERT_TRUE(d) << d.status().message();
    EXPECT_EQ(sourceFileBytes(*d), total);
    EXPECT_EQ(sourceFileBytes(s), 0u); // the sample has no files
    std::filesystem::remove_all(dir);
}

} // namespace
} // namespace relume
