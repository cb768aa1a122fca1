// The fast leave-one-out of chooseInterpolation (Cholesky per width and ridge, rank-T trend
// updates, local re-triangulation for the piecewise prediction) against the direct path it
// replaced (relight/kernel_loo.h): the same setting and figures, to rounding.
#include "relume/direction_interpolator.h"
#include "relume/light_grid.h"

#include "relight/kernel_loo.h"
#include "test_util.h"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

using namespace relume;

namespace {

constexpr double kPi = std::numbers::pi;

// A light dome of rings (each ring's lights cocircular in the projection), rotated half a step
// from ring to ring, with one light at the zenith.
std::vector<Eigen::Vector3d> ringDome() {
    std::vector<Eigen::Vector3d> dirs{{0, 0, 1}};
    const int counts[] = {6, 12, 18, 24};
    for (int r = 0; r < 4; ++r) {
        const double theta = (r + 1) * 0.3;
        for (int j = 0; j < counts[r]; ++j) {
            const double phi = (j + 0.5 * (r % 2)) * 2 * kPi / counts[r];
            dirs.push_back(anglesToDirection(theta, phi));
        }
    }
    return dirs;
}

// P smooth functions of the direction (bumps of several scales, a diffuse lobe) plus noise.
Eigen::MatrixXd smoothGram(const std::vector<Eigen::Vector3d>& dirs, int P, double noise,
                           unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> g(0, 1);
    std::uniform_real_distribution<double> u(0, 1);
    Eigen::MatrixXd Y(Eigen::Index(dirs.size()), P);
    for (int c = 0; c < P; ++c) {
        const Eigen::Vector3d centre = Eigen::Vector3d(g(rng), g(rng), 2.0).normalized();
        const double scale = 0.15 + 0.5 * u(rng), amp = g(rng), diffuse = u(rng);
        for (size_t i = 0; i < dirs.size(); ++i)
            Y(Eigen::Index(i), c) =
                diffuse * std::max(0.0, dirs[i].z()) +
                amp * std::exp(-(dirs[i] - centre).squaredNorm() / (2 * scale * scale)) +
                noise * g(rng);
    }
    return Y * Y.transpose();
}

void expectSameChoice(const std::vector<Eigen::Vector3d>& dirs, const LightGrid& grid,
                      const Eigen::MatrixXd& gram) {
    const InterpolationParams fast =
        detail::chooseInterpolation(dirs, grid, gram, detail::LooPath::Fast, 2);
    const InterpolationParams direct =
        detail::chooseInterpolation(dirs, grid, gram, detail::LooPath::Direct);
    EXPECT_EQ(int(fast.kind), int(direct.kind));
    EXPECT_EQ(fast.trendTerms, direct.trendTerms);
    EXPECT_EQ(fast.width, direct.width);
    EXPECT_EQ(fast.lambda, direct.lambda);
    EXPECT_NEAR(fast.looPiecewise, direct.looPiecewise, 1e-12 * direct.looPiecewise);
    // Rounding, amplified by the conditioning of K + lambda I (up to ~1e9 at the smallest ridges).
    EXPECT_NEAR(fast.looKernel, direct.looKernel, 1e-6 * direct.looKernel);
    ASSERT_EQ(fast.blend.size(), direct.blend.size());
    for (size_t i = 0; i < fast.blend.size(); ++i) // a share on a rounding boundary may step by 1
        EXPECT_LE(std::abs(int(fast.blend[i]) - int(direct.blend[i])), 1) << "sample " << i;
    // The figure is the setting's own (the direct single-setting evaluation).
    if (fast.kind == InterpolationParams::Kind::Kernel) {
        const double at = leaveOneOutError(dirs, grid, gram, fast);
        EXPECT_NEAR(at, fast.looKernel, 1e-6 * at);
    }
}

} // namespace

TEST(KernelLoo, FastChoiceMatchesDirectOnFortyDirections) {
    const auto dirs = test::randomDome(40, 1.2, 21);
    const Eigen::MatrixXd gram = smoothGram(dirs, 12, 0.01, 4);
    const InterpolationParams p =
        detail::chooseInterpolation(dirs, LightGrid{}, gram, detail::LooPath::Fast);
    EXPECT_EQ(p.kind, InterpolationParams::Kind::Kernel); // smooth data: the kernel wins
    expectSameChoice(dirs, LightGrid{}, gram);
}

TEST(KernelLoo, FastChoiceMatchesDirectWithABlendAndOnAGrid) {
    // Noisy data: the trend alone, blended per sample with the piecewise weights.
    const auto dirs = test::randomDome(48, 1.1, 5);
    expectSameChoice(dirs, LightGrid{}, smoothGram(dirs, 6, 0.05, 9)); // the trend, blended
    // A theta x phi grid (the piecewise LOO from its grid neighbours).
    std::vector<Eigen::Vector3d> grid;
    for (int i = 0; i < 5; ++i)
        for (int j = 0; j < 10; ++j)
            grid.push_back(anglesToDirection(0.15 + 0.25 * i, j * 2 * kPi / 10));
    const LightGrid g = detectGrid(grid);
    ASSERT_TRUE(g.isGrid);
    expectSameChoice(grid, g, smoothGram(grid, 10, 0.02, 2));
}

TEST(KernelLoo, FastChoiceMatchesDirectAboveTheLargeSetThreshold) {
    // Over 150 samples the search uses the coarser grid of widths and ridges.
    const auto dirs = test::randomDome(170, 1.25, 8);
    expectSameChoice(dirs, LightGrid{}, smoothGram(dirs, 16, 0.01, 3));
}

TEST(KernelLoo, LocalPiecewisePredictionsMatchTheOthersWholeTriangulation) {
    for (const auto& dirs : {test::randomDome(300, 1.3, 17), ringDome()}) {
        const auto fast = detail::piecewiseLooPredictions(dirs, LightGrid{}, detail::LooPath::Fast);
        const auto direct =
            detail::piecewiseLooPredictions(dirs, LightGrid{}, detail::LooPath::Direct);
        ASSERT_EQ(fast.size(), dirs.size());
        ASSERT_EQ(direct.size(), dirs.size());
        for (size_t i = 0; i < dirs.size(); ++i) {
            auto a = fast[i], b = direct[i];
            auto bySample = [](const SampleWeight& x, const SampleWeight& y) {
                return x.sample < y.sample;
            };
            std::sort(a.begin(), a.end(), bySample);
            std::sort(b.begin(), b.end(), bySample);
            ASSERT_EQ(a.size(), b.size()) << "sample " << i << " of " << dirs.size();
            for (size_t k = 0; k < a.size(); ++k) {
                EXPECT_EQ(a[k].sample, b[k].sample) << "sample " << i;
                EXPECT_NEAR(a[k].weight, b[k].weight, 1e-12) << "sample " << i;
                EXPECT_NE(a[k].sample, int(i)); // from the others
            }
        }
    }
}

TEST(KernelLoo, KernelIsOfferedUpToAThousandSamples) {
    // 600 scattered samples: beyond the former limit of 400, the kernel is chosen and used.
    const auto dirs = test::randomDome(600, 1.25, 2);
    const Eigen::MatrixXd gram = smoothGram(dirs, 8, 0.005, 6);
    const InterpolationParams p = chooseInterpolation(dirs, LightGrid{}, gram);
    ASSERT_EQ(p.kind, InterpolationParams::Kind::Kernel);
    EXPECT_LT(p.looKernel, p.looPiecewise);
    const DirectionInterpolator di(dirs, LightGrid{}, p);
    ASSERT_TRUE(di.isKernel());
    const auto w = di.weights(Eigen::Vector3d(0.2, -0.1, 0.95));
    double sum = 0;
    for (const auto& e : w)
        sum += e.weight;
    EXPECT_NEAR(sum, 1.0, 1e-9);
    std::vector<Eigen::Vector3d> tooMany = test::randomDome(kMaxKernelSamples + 1, 1.25, 3);
    EXPECT_FALSE(DirectionInterpolator(tooMany, LightGrid{}, p).isKernel());
}
