// The kernel interpolation over light directions (leave-one-out choice, exactness at the
// samples, bounded extrapolation), its INTP chunk, and the held-out evaluation.
#include "relume/bundle.h"
#include "relume/bundle_format.h"
#include "relume/direction_interpolator.h"
#include "relume/heldout.h"
#include "relume/light_basis.h"
#include "relume/relight.h"

#include "test_util.h"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

using namespace relume;

namespace {

constexpr double kPi = std::numbers::pi;

// Smooth functions of the direction: Gaussian bumps of scale `scale` plus a linear trend.
Eigen::MatrixXd smoothValues(const std::vector<Eigen::Vector3d>& dirs, double scale) {
    const std::vector<Eigen::Vector3d> centres{{0.3, 0.2, 0.93}, {-0.5, 0.1, 0.86}, {0, -0.6, 0.8}};
    Eigen::MatrixXd Y(Eigen::Index(dirs.size()), Eigen::Index(centres.size()));
    for (size_t i = 0; i < dirs.size(); ++i)
        for (size_t c = 0; c < centres.size(); ++c)
            Y(Eigen::Index(i), Eigen::Index(c)) =
                std::exp(-(dirs[i] - centres[c].normalized()).squaredNorm() / (2 * scale * scale)) +
                0.3 * dirs[i].z();
    return Y;
}

// Leave-one-out by brute force: kernel ridge regression on an unpenalised HSH trend, refitted
// without each sample ([K + lambda I, H; H^T, 0] [alpha; beta] = [y; 0]).
double bruteForceLoo(const std::vector<Eigen::Vector3d>& dirs, const Eigen::MatrixXd& Y,
                     const InterpolationParams& p) {
    const int n = int(dirs.size());
    const int order = int(std::lround(std::sqrt(double(p.trendTerms))));
    const int T = order * order;
    auto trend = [&](const Eigen::Vector3d& d) {
        Eigen::VectorXd h(T);
        evaluateBasis(BasisKind::HemisphericalHarmonics, order, d, h.data());
        return h;
    };
    auto kern = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
        return std::exp(-(a - b).squaredNorm() / (2 * p.width * p.width));
    };
    double sum = 0;
    for (int i = 0; i < n; ++i) {
        std::vector<int> idx;
        for (int j = 0; j < n; ++j)
            if (j != i)
                idx.push_back(j);
        const int k = int(idx.size());
        Eigen::MatrixXd A = Eigen::MatrixXd::Zero(k + T, k + T);
        for (int a = 0; a < k; ++a) {
            for (int b = 0; b < k; ++b)
                A(a, b) = kern(dirs[size_t(idx[size_t(a)])], dirs[size_t(idx[size_t(b)])]);
            A(a, a) += p.lambda;
            const Eigen::VectorXd h = trend(dirs[size_t(idx[size_t(a)])]);
            A.block(a, k, 1, T) = h.transpose();
            A.block(k, a, T, 1) = h;
        }
        Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(k + T, Y.cols());
        for (int a = 0; a < k; ++a)
            rhs.row(a) = Y.row(idx[size_t(a)]);
        const Eigen::MatrixXd sol = A.fullPivLu().solve(rhs);
        Eigen::RowVectorXd pred = trend(dirs[size_t(i)]).transpose() * sol.bottomRows(T);
        for (int a = 0; a < k; ++a)
            pred += kern(dirs[size_t(i)], dirs[size_t(idx[size_t(a)])]) * sol.row(a);
        sum += (pred - Y.row(i)).squaredNorm();
    }
    return sum / n;
}

double weightSum(const std::vector<SampleWeight>& w) {
    double s = 0;
    for (const auto& e : w)
        s += e.weight;
    return s;
}

} // namespace

TEST(KernelInterpolation, ClosedFormLeaveOneOutMatchesRefitting) {
    const auto dirs = test::randomDome(40, 1.2, 7);
    const Eigen::MatrixXd Y = smoothValues(dirs, 0.4);
    const Eigen::MatrixXd gram = Y * Y.transpose();
    InterpolationParams p;
    p.kind = InterpolationParams::Kind::Kernel;
    p.trendTerms = 4;
    p.width = 0.35;
    p.lambda = 1e-3;
    const double closed = leaveOneOutError(dirs, LightGrid{}, gram, p);
    const double brute = bruteForceLoo(dirs, Y, p);
    EXPECT_NEAR(closed, brute, 1e-6 * brute + 1e-12);
}

TEST(KernelInterpolation, LeaveOneOutPicksASensibleWidthOnASmoothFunction) {
    const auto dirs = test::randomDome(90, 1.2, 3);
    const Eigen::MatrixXd Y = smoothValues(dirs, 0.4);
    const Eigen::MatrixXd gram = Y * Y.transpose();
    const InterpolationParams p = chooseInterpolation(dirs, LightGrid{}, gram);
    ASSERT_EQ(p.kind, InterpolationParams::Kind::Kernel);
    // A smooth function: far better than the triangles' piecewise-linear interpolation.
    EXPECT_LT(p.looKernel, 0.2 * p.looPiecewise);
    // The width is of the function's scale (not the samples' spacing, ~0.15, nor the whole
    // dome), and the chosen setting is a minimum of the LOO error along the width.
    EXPECT_GT(p.width, 0.15);
    EXPECT_LT(p.width, 1.6);
    const double at = leaveOneOutError(dirs, LightGrid{}, gram, p);
    // The choice runs the Cholesky path, leaveOneOutError the eigendecomposition: the same to
    // rounding, which at the chosen ridge (1e-7: K + lambda I conditioned ~1e9) is ~1e-8.
    EXPECT_NEAR(at, p.looKernel, 1e-6 * at);
    for (double f : {0.4, 2.5}) {
        InterpolationParams q = p;
        q.width = p.width * f;
        q.blend.clear();
        EXPECT_GT(leaveOneOutError(dirs, LightGrid{}, gram, q), at) << "width x " << f;
    }
    // Where the data are noise, nothing beats the neighbours' own values by much: no overfit
    // of the figures (the chosen LOO error is what the setting measures).
    EXPECT_GT(p.looKernel, 0.0);
}

TEST(KernelInterpolation, ExactAtSamplesSumsToOneAndBoundedOutside) {
    const auto dirs = test::randomDome(60, 1.0, 11); // theta up to 57 degrees
    InterpolationParams p;
    p.kind = InterpolationParams::Kind::Kernel;
    p.trendTerms = 9;
    p.width = 0.3;
    p.lambda = 1e-2;
    const DirectionInterpolator di(dirs, LightGrid{}, p);
    ASSERT_TRUE(di.isKernel());
    for (int i = 0; i < 60; i += 7) {
        const auto w = di.weights(dirs[size_t(i)]);
        ASSERT_EQ(w.size(), 1u);
        EXPECT_EQ(w[0].sample, i);
        EXPECT_NEAR(w[0].weight, 1.0, 1e-12);
    }
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0, 1);
    for (int t = 0; t < 50; ++t) {
        const double theta = 1.0 * u(rng), phi = 2 * kPi * u(rng);
        const auto w = di.weights(anglesToDirection(theta, phi));
        EXPECT_NEAR(weightSum(w), 1.0, 1e-6);
    }
    // Beyond the captured cone, to grazing and below the horizon: finite weights of bounded
    // gain, summing to 1.
    for (double deg : {65.0, 75.0, 85.0, 89.9, 120.0}) {
        for (double phi : {0.3, 2.0, 4.4}) {
            const auto w = di.weights(anglesToDirection(deg * kPi / 180, phi));
            double absSum = 0;
            for (const auto& e : w) {
                ASSERT_TRUE(std::isfinite(e.weight));
                absSum += std::abs(e.weight);
            }
            EXPECT_NEAR(weightSum(w), 1.0, 1e-6) << deg;
            EXPECT_LT(absSum, 3.0 + 1e-9) << deg;
        }
    }
}

TEST(KernelInterpolation, TooFewSamplesStayPiecewise) {
    const auto dirs = test::randomDome(5, 1.0, 2);
    InterpolationParams p;
    p.kind = InterpolationParams::Kind::Kernel;
    p.width = 0.5;
    p.lambda = 1e-3;
    const DirectionInterpolator di(dirs, LightGrid{}, p);
    EXPECT_FALSE(di.isKernel());
    EXPECT_LE(di.weights({0.1, 0.2, 0.97}).size(), 3u);
}

TEST(Holdout, SampleSceneBeatsBarycentricAndKeepsTheCapturedLights) {
    const DataSet data = test::smallSample(64, 8, 12); // 96 lights on a grid
    HoldoutSettings hs;
    hs.every = 6;
    hs.encode.threads = 2;
    auto r = evaluateHoldout(data, hs);
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_EQ(r->heldOut, 16);
    EXPECT_EQ(r->kept, 80);
    ASSERT_EQ(r->images.size(), 16u);
    EXPECT_EQ(r->interpolation.kind, InterpolationParams::Kind::Kernel);
    EXPECT_GT(r->psnr.relume, r->psnr.piecewise + 0.3)
        << "relume " << r->psnr.relume << " barycentric " << r->psnr.piecewise;
    // The captured lights are reproduced as the piecewise interpolation reproduces them.
    EXPECT_NEAR(r->capturedRelume, r->capturedPiecewise, 0.01);
    EXPECT_GT(r->psnr.ptm, 10.0);
    EXPECT_GT(r->psnr.hsh9, 10.0);
    EXPECT_GT(r->psnr.hsh16, 10.0);
}

TEST(Holdout, RejectsAStrideThatLeavesTooFew) {
    const DataSet data = test::smallSample(16, 2, 2);
    HoldoutSettings hs;
    hs.every = 2;
    auto r = evaluateHoldout(data, hs);
    ASSERT_FALSE(r);
    EXPECT_NE(r.status().message().find("too few"), std::string::npos);
    hs.every = 1;
    EXPECT_FALSE(evaluateHoldout(data, hs));
}

TEST(Holdout, ExtrapolatedLightIsFiniteAndLit) {
    // The sample scene's lights up to theta 50 degrees only; then lit from 70 and 88 degrees.
    const DataSet full = test::smallSample(48, 9, 12);
    std::vector<int> keep;
    for (int i = 0; i < full.count(); ++i)
        if (full.directions[size_t(i)].normalized().z() > std::cos(50 * kPi / 180))
            keep.push_back(i);
    const DataSet data = subsetDataSet(full, keep);
    ASSERT_GE(data.count(), 40);
    EncodeSettings s;
    s.threads = 2;
    s.evaluate = false;
    auto enc = encodeDataSet(data, s);
    ASSERT_TRUE(enc) << enc.status().message();
    ASSERT_EQ(enc->model.interpolation.kind, InterpolationParams::Kind::Kernel);
    const RelightEngine engine(std::make_shared<const Model>(enc->model));
    auto meanOf = [](const ImageF& im) {
        double sum = 0;
        for (float v : im.data) {
            EXPECT_TRUE(std::isfinite(v));
            sum += v;
        }
        return sum / double(im.data.size());
    };
    Light edge;
    edge.dir = anglesToDirection(45 * kPi / 180, 0.7);
    const double edgeMean = meanOf(engine.relight({&edge, 1}));
    ASSERT_GT(edgeMean, 0.01);
    for (double deg : {70.0, 88.0}) {
        Light l;
        l.dir = anglesToDirection(deg * kPi / 180, 0.7);
        const double m = meanOf(engine.relight({&l, 1}));
        EXPECT_GT(m, 0.25 * edgeMean) << deg << " degrees: a dark frame";
        EXPECT_LT(m, 4.0 * edgeMean) << deg << " degrees: blown up";
    }
}

TEST(Holdout, InterpChunkRoundTripsAndOldBundlesReadPiecewise) {
    const DataSet full = test::smallSample(32, 6, 8);
    std::vector<int> keep;
    for (int i = 0; i < full.count(); ++i)
        if (i % 5 != 0)
            keep.push_back(i); // scattered, not a grid
    const DataSet data = subsetDataSet(full, keep);
    EncodeSettings s;
    s.threads = 2;
    s.evaluate = false;
    auto enc = encodeDataSet(data, s);
    ASSERT_TRUE(enc) << enc.status().message();
    const InterpolationParams& chosen = enc->model.interpolation;
    ASSERT_EQ(chosen.kind, InterpolationParams::Kind::Kernel);
    auto chunks = readChunks(enc->bundle.data(), enc->bundle.size());
    ASSERT_TRUE(chunks);
    auto isInterp = [](const Chunk& c) { return c.tag == bundle::kTagInterp; };
    ASSERT_EQ(std::count_if(chunks->begin(), chunks->end(), isInterp), 1);

    auto back = decodeBundle(enc->bundle);
    ASSERT_TRUE(back) << back.status().message();
    EXPECT_EQ(back->interpolation.kind, chosen.kind);
    EXPECT_EQ(back->interpolation.trendTerms, chosen.trendTerms);
    EXPECT_EQ(back->interpolation.width, chosen.width);
    EXPECT_EQ(back->interpolation.lambda, chosen.lambda);
    EXPECT_EQ(back->interpolation.blend, chosen.blend);

    // A bundle written before the chunk existed: same streams, no INTP.
    std::vector<Chunk> old = *chunks;
    std::erase_if(old, isInterp);
    auto plain = decodeBundle(writeChunks(old));
    ASSERT_TRUE(plain) << plain.status().message();
    EXPECT_EQ(plain->interpolation.kind, InterpolationParams::Kind::Piecewise);
    const RelightEngine engine(std::make_shared<const Model>(*plain));
    EXPECT_FALSE(engine.interpolator().isKernel());
    EXPECT_LE(engine.interpolator().weights({0.2, 0.1, 0.97}).size(), 3u);

    // A later revision of the chunk is skipped (the default interpolation).
    std::vector<Chunk> later = *chunks;
    for (Chunk& c : later)
        if (isInterp(c))
            c.payload = {2, 7, 7, 7};
    auto skipped = decodeBundle(writeChunks(later));
    ASSERT_TRUE(skipped) << skipped.status().message();
    EXPECT_EQ(skipped->interpolation.kind, InterpolationParams::Kind::Piecewise);

    // A known revision with a bad value is rejected, naming the chunk.
    std::vector<Chunk> bad = *chunks;
    for (Chunk& c : bad)
        if (isInterp(c))
            c.payload[2] = 7; // 7 trend terms
    auto rejected = decodeBundle(writeChunks(bad));
    ASSERT_FALSE(rejected);
    EXPECT_NE(rejected.status().message().find("INTP chunk"), std::string::npos);
    for (Chunk& c : bad)
        if (isInterp(c))
            c.payload.resize(10);
    rejected = decodeBundle(writeChunks(bad));
    ASSERT_FALSE(rejected);
    EXPECT_NE(rejected.status().message().find("INTP chunk"), std::string::npos);
}
