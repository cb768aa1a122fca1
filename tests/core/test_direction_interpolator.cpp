#include "relume/direction_interpolator.h"

#include "test_util.h"

#include <Eigen/Geometry>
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

void expectValid(const std::vector<SampleWeight>& w, size_t maxEntries, int m) {
    ASSERT_FALSE(w.empty());
    EXPECT_LE(w.size(), maxEntries);
    double sum = 0;
    for (const auto& e : w) {
        EXPECT_GE(e.weight, 0.0);
        EXPECT_GE(e.sample, 0);
        EXPECT_LT(e.sample, m);
        sum += e.weight;
        for (const auto& o : w)
            if (&o != &e) {
                EXPECT_NE(o.sample, e.sample) << "duplicate entry";
            }
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
}

double weightOf(const std::vector<SampleWeight>& w, int sample) {
    for (const auto& e : w)
        if (e.sample == sample)
            return e.weight;
    return 0.0;
}

struct GridSet {
    std::vector<Eigen::Vector3d> dirs;
    LightGrid grid;
};

GridSet makeGrid(int p, int q, double phiStep, double theta0 = deg(10),
                 double thetaStep = deg(15)) {
    GridSet g;
    for (int i = 0; i < p; ++i)
        for (int j = 0; j < q; ++j)
            g.dirs.push_back(anglesToDirection(theta0 + i * thetaStep, j * phiStep));
    g.grid = detectGrid(g.dirs);
    return g;
}

// Stereographic projection from the antipode of the mean direction, in any orthonormal frame:
// the interpolator's own frame differs by a rotation of the plane, which keeps affine maps affine.
Eigen::Vector2d projectFromMean(const std::vector<Eigen::Vector3d>& dirs,
                                const Eigen::Vector3d& d) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& s : dirs)
        c += s;
    c.normalize();
    const Eigen::Vector3d e1 = c.unitOrthogonal(), e2 = c.cross(e1);
    return Eigen::Vector2d(d.dot(e1), d.dot(e2)) / (1.0 + d.dot(c));
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() * b.y() - a.y() * b.x();
}

// Area of the convex hull (monotone chain).
double hullArea(std::vector<Eigen::Vector2d> pts) {
    std::sort(pts.begin(), pts.end(),
              [](auto& a, auto& b) { return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y(); });
    std::vector<Eigen::Vector2d> h(2 * pts.size());
    size_t k = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
        while (k >= 2 && cross2(h[k - 1] - h[k - 2], pts[i] - h[k - 2]) <= 0)
            --k;
        h[k++] = pts[i];
    }
    for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
        while (k >= t && cross2(h[k - 1] - h[k - 2], pts[i - 1] - h[k - 2]) <= 0)
            --k;
        h[k++] = pts[i - 1];
    }
    h.resize(k - 1);
    double a = 0;
    for (size_t i = 0; i < h.size(); ++i)
        a += cross2(h[i], h[(i + 1) % h.size()]);
    return 0.5 * a;
}

// The triangulation is valid and Delaunay: CCW triangles, no sample strictly inside any
// circumcircle, and together they tile the convex hull of the samples.
void expectDelaunay(const std::vector<Eigen::Vector3d>& dirs, const DirectionInterpolator& di) {
    std::vector<Eigen::Vector2d> p;
    for (const auto& d : dirs)
        p.push_back(projectFromMean(dirs, d));
    double area = 0;
    ASSERT_FALSE(di.triangles().empty());
    for (const auto& t : di.triangles()) {
        const Eigen::Vector2d a = p[size_t(t[0])], b = p[size_t(t[1])], c = p[size_t(t[2])];
        const double ta = 0.5 * cross2(b - a, c - a);
        EXPECT_GT(ta, 0.0);
        area += ta;
        // Circumcircle test (determinant form), relative tolerance.
        for (size_t k = 0; k < p.size(); ++k) {
            if (int(k) == t[0] || int(k) == t[1] || int(k) == t[2])
                continue;
            const Eigen::Vector2d A = a - p[k], B = b - p[k], C = c - p[k];
            const double det = A.squaredNorm() * cross2(B, C) - B.squaredNorm() * cross2(A, C) +
                               C.squaredNorm() * cross2(A, B);
            const double scale = A.squaredNorm() * B.norm() * C.norm() + 1e-300;
            EXPECT_LE(det / scale, 1e-9) << "sample " << k << " inside a circumcircle";
        }
    }
    EXPECT_NEAR(area, hullArea(p), 1e-9 * hullArea(p));
}

} // namespace

TEST(DirectionInterpolator, GridSampleDirectionsGetWeightOne) {
    GridSet g = makeGrid(4, 6, 2 * kPi / 6);
    ASSERT_TRUE(g.grid.isGrid);
    DirectionInterpolator di(g.dirs, g.grid);
    EXPECT_TRUE(di.isGrid());
    for (int s = 0; s < int(g.dirs.size()); ++s) {
        auto w = di.weights(g.dirs[size_t(s)]);
        expectValid(w, 4, int(g.dirs.size()));
        EXPECT_NEAR(weightOf(w, s), 1.0, 1e-9) << s;
    }
}

TEST(DirectionInterpolator, GridIsBilinearInThetaPhi) {
    GridSet g = makeGrid(4, 6, 2 * kPi / 6);
    DirectionInterpolator di(g.dirs, g.grid);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> th(deg(10), deg(55)), ph(0, deg(300));
    for (int n = 0; n < 300; ++n) {
        const double t = th(rng), p = ph(rng);
        auto w = di.weights(anglesToDirection(t, p));
        expectValid(w, 4, int(g.dirs.size()));
        // f = 1 + 2 theta - 3 phi is reproduced exactly inside the grid.
        double f = 0;
        for (const auto& e : w) {
            double st, sp;
            directionToAngles(g.dirs[size_t(e.sample)], st, sp);
            f += e.weight * (1 + 2 * st - 3 * sp);
        }
        EXPECT_NEAR(f, 1 + 2 * t - 3 * p, 1e-9);
    }
}

TEST(DirectionInterpolator, GridWrapsBetweenLastAndFirstColumn) {
    const int q = 6;
    GridSet g = makeGrid(3, q, 2 * kPi / q);
    ASSERT_TRUE(g.grid.phiWraps);
    DirectionInterpolator di(g.dirs, g.grid);
    // Halfway from the last column (300 deg) to the first (360 = 0 deg), on theta row 1.
    auto w = di.weights(anglesToDirection(deg(25), deg(330)));
    expectValid(w, 4, int(g.dirs.size()));
    EXPECT_NEAR(weightOf(w, 1 * q + (q - 1)), 0.5, 1e-9);
    EXPECT_NEAR(weightOf(w, 1 * q + 0), 0.5, 1e-9);
    // A quarter of the way past the last column.
    auto w2 = di.weights(anglesToDirection(deg(25), deg(315)));
    EXPECT_NEAR(weightOf(w2, 1 * q + (q - 1)), 0.75, 1e-9);
    EXPECT_NEAR(weightOf(w2, 1 * q + 0), 0.25, 1e-9);
}

TEST(DirectionInterpolator, GridClampsThetaAndUnwrappedPhi) {
    GridSet g = makeGrid(3, 6, 2 * kPi / 6);
    DirectionInterpolator di(g.dirs, g.grid);
    // Beyond the last ring (theta 40): only ring 2 samples.
    auto w = di.weights(anglesToDirection(deg(80), deg(30)));
    expectValid(w, 4, 18);
    EXPECT_NEAR(weightOf(w, 12) + weightOf(w, 13), 1.0, 1e-9);
    EXPECT_NEAR(weightOf(w, 12), 0.5, 1e-9);
    // The zenith: ring 0 only.
    auto z = di.weights({0, 0, 1});
    expectValid(z, 4, 18);
    double ring0 = 0;
    for (const auto& e : z)
        ring0 += e.sample < 6 ? e.weight : 0.0;
    EXPECT_NEAR(ring0, 1.0, 1e-12);

    // A 0..90 degree arc does not wrap: 300 deg is nearer 0 than 90 around the circle.
    GridSet arc = makeGrid(2, 4, deg(30));
    ASSERT_TRUE(arc.grid.isGrid);
    ASSERT_FALSE(arc.grid.phiWraps);
    DirectionInterpolator da(arc.dirs, arc.grid);
    auto a = da.weights(anglesToDirection(deg(10), deg(300)));
    EXPECT_NEAR(weightOf(a, 0), 1.0, 1e-9);
    auto b = da.weights(anglesToDirection(deg(10), deg(150)));
    EXPECT_NEAR(weightOf(b, 3), 1.0, 1e-9);
}

TEST(DirectionInterpolator, ScatteredSamplesGetWeightOne) {
    auto dirs = test::randomDome(80, deg(80), 42);
    DirectionInterpolator di(dirs, detectGrid(dirs));
    EXPECT_FALSE(di.isGrid());
    for (int s = 0; s < int(dirs.size()); ++s) {
        auto w = di.weights(dirs[size_t(s)]);
        expectValid(w, 3, int(dirs.size()));
        EXPECT_NEAR(weightOf(w, s), 1.0, 1e-9) << s;
    }
}

TEST(DirectionInterpolator, ScatteredIsDelaunayAndLinearInTheProjection) {
    auto dirs = test::randomDome(200, deg(85), 7);
    DirectionInterpolator di(dirs, LightGrid{});
    expectDelaunay(dirs, di);
    auto queries = test::randomDome(300, deg(60), 99); // well inside the hull
    for (const auto& q : queries) {
        auto w = di.weights(q);
        expectValid(w, 3, int(dirs.size()));
        Eigen::Vector2d sum = Eigen::Vector2d::Zero();
        for (const auto& e : w)
            sum += e.weight * projectFromMean(dirs, dirs[size_t(e.sample)]);
        EXPECT_NEAR((sum - projectFromMean(dirs, q)).norm(), 0.0, 1e-9);
    }
}

TEST(DirectionInterpolator, CocircularDomeRingsTriangulate) {
    // A regular dome treated as scattered: every ring is cocircular in the projection.
    GridSet g = makeGrid(6, 24, 2 * kPi / 24, deg(7.5), deg(15));
    DirectionInterpolator di(g.dirs, LightGrid{});
    EXPECT_FALSE(di.isGrid());
    expectDelaunay(g.dirs, di);
    for (const auto& q : test::randomDome(200, deg(70), 5)) {
        auto w = di.weights(q);
        expectValid(w, 3, int(g.dirs.size()));
        Eigen::Vector2d sum = Eigen::Vector2d::Zero();
        for (const auto& e : w)
            sum += e.weight * projectFromMean(g.dirs, g.dirs[size_t(e.sample)]);
        EXPECT_NEAR((sum - projectFromMean(g.dirs, q)).norm(), 0.0, 1e-9);
    }
}

TEST(DirectionInterpolator, OutsideTheHullTakesTheNearestHullPoint) {
    auto dirs = test::randomDome(50, deg(40), 3);
    DirectionInterpolator di(dirs, LightGrid{});
    for (double phi = 0; phi < 360; phi += 17) {
        const Eigen::Vector3d q = anglesToDirection(deg(75), deg(phi));
        auto w = di.weights(q);
        expectValid(w, 2, int(dirs.size()));
        // The blend lies on the hull boundary and no hull point is nearer to the query.
        Eigen::Vector2d blend = Eigen::Vector2d::Zero();
        for (const auto& e : w)
            blend += e.weight * projectFromMean(dirs, dirs[size_t(e.sample)]);
        const Eigen::Vector2d x = projectFromMean(dirs, q);
        for (const auto& s : dirs)
            EXPECT_LE((blend - x).norm(), (projectFromMean(dirs, s) - x).norm() + 1e-12);
    }
    // Continuity across the boundary: a point just inside, next to the nearest hull point of
    // an outside query, gets nearly the same weights.
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& s : dirs)
        c += s;
    c.normalize();
    const Eigen::Vector3d e1 = c.unitOrthogonal(), e2 = c.cross(e1);
    auto unproject = [&](const Eigen::Vector2d& p) {
        const double r2 = p.squaredNorm();
        return Eigen::Vector3d((2 * p.x() * e1 + 2 * p.y() * e2 + (1 - r2) * c) / (1 + r2));
    };
    const Eigen::Vector3d outside = anglesToDirection(deg(70), deg(10));
    auto wo = di.weights(outside);
    Eigen::Vector2d edgePoint = Eigen::Vector2d::Zero();
    for (const auto& e : wo)
        edgePoint += e.weight * projectFromMean(dirs, dirs[size_t(e.sample)]);
    auto wi = di.weights(unproject(edgePoint * (1 - 1e-7))); // towards the centre: inside
    double diff = 0;
    for (int sIdx = 0; sIdx < int(dirs.size()); ++sIdx)
        diff += std::abs(weightOf(wo, sIdx) - weightOf(wi, sIdx));
    EXPECT_LT(diff, 1e-5);
}

TEST(DirectionInterpolator, DegenerateSets) {
    DirectionInterpolator empty({}, LightGrid{});
    EXPECT_TRUE(empty.weights({0, 0, 1}).empty());

    DirectionInterpolator one({Eigen::Vector3d(0.3, 0.1, 1)}, LightGrid{});
    for (const auto& q : test::randomDome(10, deg(90), 1)) {
        auto w = one.weights(q);
        ASSERT_EQ(w.size(), 1u);
        EXPECT_EQ(w[0].sample, 0);
        EXPECT_DOUBLE_EQ(w[0].weight, 1.0);
    }

    // Two samples symmetric about the zenith: the zenith is halfway.
    std::vector<Eigen::Vector3d> two{anglesToDirection(deg(30), 0),
                                     anglesToDirection(deg(30), kPi)};
    DirectionInterpolator di2(two, LightGrid{});
    auto w = di2.weights({0, 0, 1});
    expectValid(w, 2, 2);
    EXPECT_NEAR(weightOf(w, 0), 0.5, 1e-12);
    EXPECT_NEAR(weightOf(di2.weights(two[1]), 1), 1.0, 1e-12);

    // Samples on one great circle through their mean: a line in the projection.
    std::vector<Eigen::Vector3d> line;
    for (double t : {-40.0, -10.0, 20.0, 50.0})
        line.push_back(Eigen::Vector3d(std::sin(deg(t)), 0, std::cos(deg(t))));
    DirectionInterpolator dl(line, LightGrid{});
    EXPECT_TRUE(dl.triangles().empty());
    auto between = dl.weights(Eigen::Vector3d(std::sin(deg(5)), 0.3, std::cos(deg(5))));
    expectValid(between, 2, 4);
    EXPECT_GT(weightOf(between, 1), 0.0);
    EXPECT_GT(weightOf(between, 2), 0.0);
    EXPECT_NEAR(weightOf(dl.weights(line[3]), 3), 1.0, 1e-12);
    EXPECT_NEAR(weightOf(dl.weights(Eigen::Vector3d(1, 0, 0)), 3), 1.0, 1e-12);

    // Repeated directions do not break the triangulation.
    auto dirs = test::randomDome(30, deg(70), 8);
    dirs.push_back(dirs[4]);
    DirectionInterpolator dup(dirs, LightGrid{});
    expectValid(dup.weights({0, 0, 1}), 3, int(dirs.size()));
}

TEST(DirectionInterpolator, OddQueriesStayValid) {
    auto dirs = test::randomDome(40, deg(80), 12);
    DirectionInterpolator di(dirs, LightGrid{});
    expectValid(di.weights(Eigen::Vector3d::Zero()), 3, 40);
    expectValid(di.weights(Eigen::Vector3d(NAN, 0, 1)), 3, 40);
    expectValid(di.weights(Eigen::Vector3d(0, 0, -1)), 3, 40); // the projection centre
    GridSet g = makeGrid(3, 4, kPi / 2);
    DirectionInterpolator dg(g.dirs, g.grid);
    expectValid(dg.weights(Eigen::Vector3d(0, 0, -1)), 4, 12);
    expectValid(dg.weights(Eigen::Vector3d(INFINITY, 0, 0)), 4, 12);
}
