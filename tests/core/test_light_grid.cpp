#include "relume/light_grid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

using namespace relume;

namespace {

constexpr double kPi = std::numbers::pi;
double deg(double d) {
    return d * kPi / 180.0;
}

std::vector<Eigen::Vector3d> grid(const std::vector<double>& thetas,
                                  const std::vector<double>& phis) {
    std::vector<Eigen::Vector3d> dirs;
    for (double t : thetas)
        for (double p : phis)
            dirs.push_back(anglesToDirection(t, p));
    return dirs;
}

std::vector<double> uniform(int count, double from, double step) {
    std::vector<double> v;
    for (int i = 0; i < count; ++i)
        v.push_back(from + i * step);
    return v;
}

} // namespace

TEST(LightGrid, AngleConvention) {
    double t = 0, p = 0;
    directionToAngles({0, 0, 1}, t, p);
    EXPECT_NEAR(t, 0.0, 1e-15);
    directionToAngles({1, 0, 0}, t, p);
    EXPECT_NEAR(t, kPi / 2, 1e-15);
    EXPECT_NEAR(p, 0.0, 1e-15);
    directionToAngles({0, 2, 0}, t, p);
    EXPECT_NEAR(p, kPi / 2, 1e-15);
    directionToAngles({0, -1, 0}, t, p);
    EXPECT_NEAR(p, 1.5 * kPi, 1e-15); // in [0, 2pi)
    directionToAngles({0, 0, -1}, t, p);
    EXPECT_NEAR(t, kPi, 1e-15);
    directionToAngles({1e-9, -1e-18, 1}, t, p);
    EXPECT_GE(p, 0.0);
    EXPECT_LT(p, 2 * kPi);

    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1, 1);
    for (int i = 0; i < 200; ++i) {
        Eigen::Vector3d d(u(rng), u(rng), u(rng));
        d.normalize();
        directionToAngles(d, t, p);
        EXPECT_NEAR((anglesToDirection(t, p) - d).norm(), 0.0, 1e-14);
    }
}

TEST(LightGrid, DetectsAWrappingGridInAnyOrder) {
    const auto thetas = uniform(5, deg(9), deg(18));
    const auto phis = uniform(8, 0.0, 2 * kPi / 8);
    auto dirs = grid(thetas, phis);
    std::vector<int> perm(dirs.size());
    for (size_t i = 0; i < perm.size(); ++i)
        perm[i] = int(i);
    std::shuffle(perm.begin(), perm.end(), std::mt19937(7));
    std::vector<Eigen::Vector3d> shuffled;
    for (int k : perm)
        shuffled.push_back(dirs[size_t(k)]);

    LightGrid g = detectGrid(shuffled);
    ASSERT_TRUE(g.isGrid);
    EXPECT_EQ(g.p(), 5);
    EXPECT_EQ(g.q(), 8);
    EXPECT_TRUE(g.phiWraps);
    for (int i = 0; i < 5; ++i)
        EXPECT_NEAR(g.theta[size_t(i)], thetas[size_t(i)], 1e-12);
    for (int j = 0; j < 8; ++j)
        EXPECT_NEAR(g.phi[size_t(j)], phis[size_t(j)], 1e-12);
    // sampleAt points back at the shuffled index of (theta_i, phi_j).
    for (int i = 0; i < 5; ++i)
        for (int j = 0; j < 8; ++j) {
            const int s = g.sampleAt[size_t(i) * 8 + j];
            EXPECT_EQ(perm[size_t(s)], i * 8 + j);
        }
}

TEST(LightGrid, ToleratesSmallNoiseAndTheTwoPiSeam) {
    auto thetas = uniform(3, deg(20), deg(20));
    auto phis = uniform(6, 0.0, 2 * kPi / 6);
    std::vector<Eigen::Vector3d> dirs;
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> noise(-1e-6, 1e-6);
    for (double t : thetas)
        for (double p : phis) {
            // Column 0 alternates between just above 0 and just below 2 pi.
            double pp = p == 0.0 ? (dirs.size() % 2 ? 2 * kPi - 1e-7 : 1e-7) : p;
            dirs.push_back(anglesToDirection(t + noise(rng), pp + noise(rng)));
        }
    LightGrid g = detectGrid(dirs);
    ASSERT_TRUE(g.isGrid);
    EXPECT_EQ(g.q(), 6);
    EXPECT_TRUE(g.phiWraps);
    EXPECT_GE(g.phi[0], 0.0);
}

TEST(LightGrid, PartialArcDoesNotWrap) {
    LightGrid g = detectGrid(grid(uniform(3, deg(30), deg(20)), uniform(4, 0.0, deg(30))));
    ASSERT_TRUE(g.isGrid);
    EXPECT_FALSE(g.phiWraps);

    // Full circle but uneven spacing.
    LightGrid u =
        detectGrid(grid(uniform(2, deg(30), deg(20)), {0.0, deg(80), deg(200), deg(300)}));
    ASSERT_TRUE(u.isGrid);
    EXPECT_FALSE(u.phiWraps);
}

TEST(LightGrid, RejectsNonGrids) {
    const auto thetas = uniform(4, deg(10), deg(20));
    const auto phis = uniform(6, 0.0, 2 * kPi / 6);
    auto dirs = grid(thetas, phis);
    EXPECT_TRUE(detectGrid(dirs).isGrid);

    auto missing = dirs;
    missing.pop_back();
    EXPECT_FALSE(detectGrid(missing).isGrid);

    auto moved = dirs; // one sample off the grid, count still p*q
    moved[5] = anglesToDirection(deg(15), deg(33));
    EXPECT_FALSE(detectGrid(moved).isGrid);

    auto doubled = dirs; // a repeated point replaces another: p*q holds but a cell is empty
    doubled[3] = doubled[2];
    EXPECT_FALSE(detectGrid(doubled).isGrid);

    auto pole = grid({0.0, deg(30)}, phis);
    EXPECT_FALSE(detectGrid(pole).isGrid);

    EXPECT_FALSE(detectGrid(grid(thetas, {0.5})).isGrid); // q = 1
    EXPECT_FALSE(detectGrid(grid({0.5}, phis)).isGrid);   // p = 1
    EXPECT_FALSE(detectGrid({}).isGrid);

    std::vector<Eigen::Vector3d> noisy;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> noise(-1e-2, 1e-2);
    for (double t : thetas)
        for (double p : phis)
            noisy.push_back(anglesToDirection(t + noise(rng), p + noise(rng)));
    EXPECT_FALSE(detectGrid(noisy).isGrid);
}
