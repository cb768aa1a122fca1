// Sample weights for an arbitrary light direction: bilinear on a (theta, phi) grid, barycentric
// in a Delaunay triangulation (Bowyer-Watson) of the stereographically projected directions.
#include "relume/direction_interpolator.h"

#include "relume/light_basis.h"
#include "relume/model.h"
#include "relume/parallel.h"

#include "relight/kernel_loo.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>

namespace relume {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kDropWeight = 1e-12;

// Merges repeated samples, drops negligible weights and renormalises to a sum of 1.
std::vector<SampleWeight> tidy(std::vector<SampleWeight> in) {
    std::vector<SampleWeight> out;
    for (const SampleWeight& w : in) {
        if (!(w.weight > kDropWeight))
            continue;
        auto it = std::find_if(out.begin(), out.end(),
                               [&](const SampleWeight& o) { return o.sample == w.sample; });
        if (it != out.end())
            it->weight += w.weight;
        else
            out.push_back(w);
    }
    double sum = 0.0;
    for (const SampleWeight& w : out)
        sum += w.weight;
    if (out.empty() || !(sum > 0.0)) {
        // Cannot happen for valid input; keep the contract (sum 1) with the strongest entry.
        auto best = std::max_element(in.begin(), in.end(),
                                     [](auto& a, auto& b) { return a.weight < b.weight; });
        return best == in.end() ? std::vector<SampleWeight>{}
                                : std::vector<SampleWeight>{{best->sample, 1.0}};
    }
    for (SampleWeight& w : out)
        w.weight /= sum;
    return out;
}

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() * b.y() - a.y() * b.x();
}

struct Triangle {
    int v[3];
    Eigen::Vector2d centre;
    double radius2 = 0.0;
    bool alive = true;
};

Triangle makeTriangle(int a, int b, int c, const std::vector<Eigen::Vector2d>& pts) {
    Triangle t{{a, b, c}, Eigen::Vector2d::Zero(), 0.0, true};
    const Eigen::Vector2d pa = pts[a], ab = pts[b] - pa, ac = pts[c] - pa;
    const double d = 2.0 * cross(ab, ac);
    const Eigen::Vector2d rel((ac.y() * ab.squaredNorm() - ab.y() * ac.squaredNorm()) / d,
                              (ab.x() * ac.squaredNorm() - ac.x() * ab.squaredNorm()) / d);
    t.centre = pa + rel;
    t.radius2 = rel.squaredNorm();
    return t;
}

// Bowyer-Watson over the given points (indices into pts). Returns counter-clockwise triangles.
// A plain scan finds the cavity (fine for a few thousand points, built once); the cavity is then
// grown until every new triangle is counter-clockwise, which keeps the mesh valid when
// floating-point circle tests disagree on nearly cocircular points (rings of a light dome).
std::vector<Eigen::Vector3i> delaunay(std::vector<Eigen::Vector2d> pts,
                                      const std::vector<int>& use) {
    Eigen::Vector2d lo = pts[use[0]], hi = pts[use[0]];
    for (int i : use) {
        lo = lo.cwiseMin(pts[i]);
        hi = hi.cwiseMax(pts[i]);
    }
    const Eigen::Vector2d mid = 0.5 * (lo + hi);
    const double extent = std::max((hi - lo).maxCoeff(), 1e-12);
    const double big = 1e3 * extent;
    const int s0 = int(pts.size());
    pts.push_back(mid + Eigen::Vector2d(-big, -big));
    pts.push_back(mid + Eigen::Vector2d(big, -big));
    pts.push_back(mid + Eigen::Vector2d(0.0, big));

    std::vector<Triangle> tris{makeTriangle(s0, s0 + 1, s0 + 2, pts)};
    std::vector<int> bad;
    std::vector<std::pair<int, int>> edges;
    for (int pi : use) {
        const Eigen::Vector2d p = pts[pi];
        bad.clear();
        for (int t = 0; t < int(tris.size()); ++t) {
            const Triangle& tr = tris[t];
            if (tr.alive && (p - tr.centre).squaredNorm() < tr.radius2 * (1.0 - 1e-12))
                bad.push_back(t);
        }
        if (bad.empty())
            continue; // numerically on every circle: a duplicate in all but name
        for (;;) {
            edges.clear();
            for (int t : bad)
                for (int k = 0; k < 3; ++k)
                    edges.push_back({tris[t].v[k], tris[t].v[(k + 1) % 3]});
            // Boundary edges: those whose reverse is not in the cavity.
            std::vector<std::pair<int, int>> boundary;
            for (const auto& e : edges)
                if (std::find(edges.begin(), edges.end(), std::make_pair(e.second, e.first)) ==
                    edges.end())
                    boundary.push_back(e);
            int grow = -1;
            for (const auto& [a, b] : boundary) {
                const double orient = cross(pts[b] - pts[a], p - pts[a]);
                const double scale = (pts[b] - pts[a]).norm() * (p - pts[a]).norm();
                if (orient <= 1e-14 * scale) {
                    // The new triangle would be flat or inverted: take in the neighbour too.
                    for (int t = 0; t < int(tris.size()) && grow < 0; ++t) {
                        if (!tris[t].alive || std::find(bad.begin(), bad.end(), t) != bad.end())
                            continue;
                        for (int k = 0; k < 3; ++k)
                            if (tris[t].v[k] == b && tris[t].v[(k + 1) % 3] == a)
                                grow = t;
                    }
                    if (grow >= 0)
                        break;
                }
            }
            if (grow >= 0) {
                bad.push_back(grow);
                continue;
            }
            for (int t : bad)
                tris[t].alive = false;
            for (const auto& [a, b] : boundary)
                tris.push_back(makeTriangle(a, b, pi, pts));
            break;
        }
        if (tris.size() > 64 && tris.size() > 4 * use.size()) {
            std::erase_if(tris, [](const Triangle& t) { return !t.alive; });
        }
    }
    std::vector<Eigen::Vector3i> out;
    for (const Triangle& t : tris)
        if (t.alive && t.v[0] < s0 && t.v[1] < s0 && t.v[2] < s0)
            out.emplace_back(t.v[0], t.v[1], t.v[2]);
    return out;
}

// The 2D segment weights of point p on segment (a, b), clamped to the segment.
double segmentParameter(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
    const Eigen::Vector2d ab = b - a;
    const double len2 = ab.squaredNorm();
    return len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
}

} // namespace

DirectionInterpolator::DirectionInterpolator(const std::vector<Eigen::Vector3d>& dirs,
                                             const LightGrid& grid,
                                             const InterpolationParams& params)
    : grid_(grid), params_(params) {
    dirs_.reserve(dirs.size());
    for (const auto& d : dirs) {
        const double n = d.norm();
        dirs_.push_back(std::isfinite(n) && n > 0.0 ? Eigen::Vector3d(d / n)
                                                    : Eigen::Vector3d(0, 0, 1));
    }
    if (grid_.isGrid) {
        const size_t cells = size_t(grid_.p()) * size_t(grid_.q());
        bool valid = grid_.p() >= 1 && grid_.q() >= 1 && grid_.sampleAt.size() == cells;
        for (size_t k = 0; valid && k < grid_.sampleAt.size(); ++k)
            valid = grid_.sampleAt[k] >= 0 && grid_.sampleAt[k] < int(dirs_.size());
        if (!valid)
            grid_ = LightGrid{}; // inconsistent grid: treat the set as scattered
    }
    if (!grid_.isGrid || params_.kind == InterpolationParams::Kind::Kernel)
        buildScattered(); // kernel mode: the hull, for directions outside the captured cone
    if (params_.kind == InterpolationParams::Kind::Kernel)
        kernel_ = buildKernel();
}

Eigen::Vector2d DirectionInterpolator::project(const Eigen::Vector3d& dir) const {
    const Eigen::Vector3d l = frame_ * dir;
    const double denom = 1.0 + l.z();
    if (denom > 1e-12)
        return Eigen::Vector2d(l.x(), l.y()) / denom;
    // The projection centre itself maps to infinity: keep a far point in a defined direction.
    const Eigen::Vector2d xy(l.x(), l.y());
    return xy.norm() > 0.0 ? Eigen::Vector2d(xy.normalized() * 1e12) : Eigen::Vector2d(1e12, 0);
}

namespace {

// The stereographic projection's frame of a set of unit directions: rows e1, e2 and the centre
// (the mean direction, unless a sample lies near its antipode).
// skip >= 0: the set without that sample (the same arithmetic, in the same order, as over a copy
// of the others).
Eigen::Matrix3d projectionFrame(const std::vector<Eigen::Vector3d>& dirs, int skip = -1) {
    const int all = int(dirs.size());
    const int m = skip >= 0 && skip < all ? all - 1 : all;
    auto worst = [&](const Eigen::Vector3d& c) {
        double w = 2.0;
        for (int j = 0; j < all; ++j)
            if (j != skip)
                w = std::min(w, 1.0 + dirs[size_t(j)].dot(c));
        return w;
    };
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int j = 0; j < all; ++j)
        if (j != skip)
            sum += dirs[size_t(j)];
    Eigen::Vector3d centre =
        sum.norm() > 1e-9 * m ? Eigen::Vector3d(sum.normalized()) : Eigen::Vector3d(0, 0, 1);
    if (worst(centre) < 0.05) {
        std::vector<Eigen::Vector3d> candidates{centre,     {1, 0, 0}, {-1, 0, 0}, {0, 1, 0},
                                                {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
        for (int i = 0; i < std::min(m, 64); ++i)
            candidates.push_back(dirs[size_t(skip >= 0 && i >= skip ? i + 1 : i)]);
        double best = -1.0;
        for (const auto& c : candidates) {
            const double w = worst(c);
            if (w > best + 1e-12) {
                best = w;
                centre = c;
            }
        }
    }
    Eigen::Matrix3d frame;
    Eigen::Vector3d e1 = centre.unitOrthogonal();
    Eigen::Vector3d e2 = centre.cross(e1);
    frame.row(0) = e1.transpose();
    frame.row(1) = e2.transpose();
    frame.row(2) = centre.transpose();
    return frame;
}

} // namespace

DirectionInterpolator::DirectionInterpolator(const std::vector<Eigen::Vector3d>& dirs,
                                             const Eigen::Matrix3d& frame) {
    dirs_.reserve(dirs.size());
    for (const auto& d : dirs) {
        const double n = d.norm();
        dirs_.push_back(std::isfinite(n) && n > 0.0 ? Eigen::Vector3d(d / n)
                                                    : Eigen::Vector3d(0, 0, 1));
    }
    frame_ = frame;
    if (!dirs_.empty())
        triangulate();
}

void DirectionInterpolator::buildScattered() {
    if (dirs_.empty())
        return;
    frame_ = projectionFrame(dirs_);
    triangulate();
}

void DirectionInterpolator::triangulate() {
    const int m = int(dirs_.size());
    projected_.resize(m);
    for (int i = 0; i < m; ++i)
        projected_[i] = project(dirs_[i]);

    // Distinct points only (a repeated direction carries no extra information).
    std::vector<int> order(m);
    for (int i = 0; i < m; ++i)
        order[i] = i;
    std::sort(order.begin(), order.end(), [&](int a, int b) {
        const auto &pa = projected_[a], &pb = projected_[b];
        return pa.x() != pb.x() ? pa.x() < pb.x() : (pa.y() != pb.y() ? pa.y() < pb.y() : a < b);
    });
    std::vector<int> distinct;
    for (int i : order) {
        bool repeat = false;
        for (int k = int(distinct.size()) - 1; k >= 0; --k) {
            const auto& q = projected_[distinct[k]];
            if (projected_[i].x() - q.x() > 1e-12)
                break;
            if ((projected_[i] - q).norm() <= 1e-12)
                repeat = true;
        }
        if (!repeat)
            distinct.push_back(i);
    }

    // Collinear (or one or two points): no triangle to build.
    const Eigen::Vector2d a = projected_[distinct.front()];
    int far = distinct.front();
    for (int i : distinct)
        if ((projected_[i] - a).squaredNorm() > (projected_[far] - a).squaredNorm())
            far = i;
    const Eigen::Vector2d axis = projected_[far] - a;
    double offLine = 0.0;
    for (int i : distinct)
        offLine = std::max(offLine, std::abs(cross(axis, projected_[i] - a)));
    if (distinct.size() < 3 || offLine <= 1e-9 * axis.squaredNorm()) {
        lineOrder_ = distinct;
        std::sort(lineOrder_.begin(), lineOrder_.end(), [&](int p, int q) {
            return (projected_[p] - a).dot(axis) < (projected_[q] - a).dot(axis);
        });
        return;
    }

    triangles_ = delaunay(projected_, distinct);
    // Boundary: edges that appear in one triangle only.
    std::vector<std::pair<int, int>> edges;
    for (const auto& t : triangles_)
        for (int k = 0; k < 3; ++k)
            edges.push_back({t[k], t[(k + 1) % 3]});
    std::sort(edges.begin(), edges.end());
    for (const auto& e : edges)
        if (!std::binary_search(edges.begin(), edges.end(), std::make_pair(e.second, e.first)))
            hullEdges_.emplace_back(e.first, e.second);
}

std::vector<SampleWeight> DirectionInterpolator::weights(const Eigen::Vector3d& dir) const {
    if (dirs_.empty())
        return {};
    const double n = dir.norm();
    const Eigen::Vector3d d =
        std::isfinite(n) && n > 0.0 ? Eigen::Vector3d(dir / n) : Eigen::Vector3d(0, 0, 1);
    if (kernel_)
        return kernelWeights(d);
    return grid_.isGrid ? gridWeights(d) : scatteredWeights(d);
}

std::vector<SampleWeight> DirectionInterpolator::gridWeights(const Eigen::Vector3d& dir) const {
    double theta = 0.0, phi = 0.0;
    directionToAngles(dir, theta, phi);
    const auto& th = grid_.theta;
    const auto& ph = grid_.phi;
    const int p = grid_.p(), q = grid_.q();

    int i0 = 0, i1 = 0;
    double t = 0.0;
    if (theta >= th.back()) {
        i0 = i1 = p - 1;
    } else if (theta > th.front()) {
        i1 = int(std::upper_bound(th.begin(), th.end(), theta) - th.begin());
        i0 = i1 - 1;
        t = (theta - th[i0]) / (th[i1] - th[i0]);
    }

    int j0 = 0, j1 = 0;
    double s = 0.0;
    // Azimuth measured from the first column, in [0, 2pi).
    double rel = std::fmod(phi - ph.front(), kTwoPi);
    if (rel < 0.0)
        rel += kTwoPi;
    const double lastRel = ph.back() - ph.front();
    if (rel <= lastRel) {
        j1 = std::min(int(std::upper_bound(ph.begin(), ph.end(), ph.front() + rel) - ph.begin()),
                      q - 1);
        j0 = std::max(j1 - 1, 0);
        if (ph[j1] <= ph.front() + rel) // at the last column exactly
            j0 = j1;
        else
            s = (ph.front() + rel - ph[j0]) / (ph[j1] - ph[j0]);
    } else if (grid_.phiWraps) {
        j0 = q - 1;
        j1 = 0;
        s = (rel - lastRel) / (kTwoPi - lastRel);
    } else {
        // Beyond the covered arc: the nearer end around the circle.
        j0 = j1 = (rel - lastRel < kTwoPi - rel) ? q - 1 : 0;
    }

    auto at = [&](int i, int j) { return grid_.sampleAt[size_t(i) * q + j]; };
    return tidy({{at(i0, j0), (1 - t) * (1 - s)},
                 {at(i0, j1), (1 - t) * s},
                 {at(i1, j0), t * (1 - s)},
                 {at(i1, j1), t * s}});
}

std::vector<SampleWeight>
DirectionInterpolator::scatteredWeights(const Eigen::Vector3d& dir) const {
    const Eigen::Vector2d x = project(dir);
    if (!lineOrder_.empty()) {
        if (lineOrder_.size() == 1)
            return {{lineOrder_[0], 1.0}};
        double bestDist = INFINITY;
        std::vector<SampleWeight> best;
        for (size_t k = 0; k + 1 < lineOrder_.size(); ++k) {
            const auto& a = projected_[lineOrder_[k]];
            const auto& b = projected_[lineOrder_[k + 1]];
            const double u = segmentParameter(x, a, b);
            const double dist = (a + u * (b - a) - x).squaredNorm();
            if (dist < bestDist) {
                bestDist = dist;
                best = {{lineOrder_[k], 1 - u}, {lineOrder_[k + 1], u}};
            }
        }
        return tidy(best);
    }

    // The triangle whose smallest barycentric coordinate is largest contains x (if >= 0).
    double bestMin = -INFINITY;
    Eigen::Vector3d bestBary = Eigen::Vector3d::Zero();
    int bestTri = -1;
    for (int k = 0; k < int(triangles_.size()); ++k) {
        const auto& tr = triangles_[k];
        const auto &a = projected_[tr[0]], &b = projected_[tr[1]], &c = projected_[tr[2]];
        const double area = cross(b - a, c - a);
        if (!(area > 0.0))
            continue;
        const Eigen::Vector3d bary(cross(b - x, c - x) / area, cross(c - x, a - x) / area,
                                   cross(a - x, b - x) / area);
        const double lowest = bary.minCoeff();
        if (lowest > bestMin) {
            bestMin = lowest;
            bestBary = bary;
            bestTri = k;
        }
    }
    if (bestTri >= 0 && bestMin >= -1e-9) {
        const auto& tr = triangles_[bestTri];
        const Eigen::Vector3d w = bestBary.cwiseMax(0.0);
        return tidy({{tr[0], w[0]}, {tr[1], w[1]}, {tr[2], w[2]}});
    }
    // Outside: the nearest point of the boundary.
    double bestDist = INFINITY;
    std::vector<SampleWeight> best;
    for (const auto& e : hullEdges_) {
        const auto &a = projected_[e[0]], &b = projected_[e[1]];
        const double u = segmentParameter(x, a, b);
        const double dist = (a + u * (b - a) - x).squaredNorm();
        if (dist < bestDist) {
            bestDist = dist;
            best = {{e[0], 1 - u}, {e[1], u}};
        }
    }
    return tidy(best);
}

// Leave-one-out of the scattered piecewise interpolation: sample i predicted from the Delaunay
// triangulation of the others, in their own projection frame. Removing a sample changes the
// triangulation only around it (the projection keeps circles, so the triangles do not depend on
// the frame away from the hull): the triangle of the others that holds an interior vertex of the
// whole set's triangulation has its corners among that vertex's neighbours. So a triangulation of
// its neighbours and theirs, in the others' frame, gives the weights the others' whole
// triangulation gives (a few dozen points instead of N - 1 per sample: O(N) instead of O(N^3) in
// all). Hull vertices, samples with a repeat, and a patch that does not hold the sample strictly
// take the others' whole triangulation, as before.
struct PiecewiseLooAccess {
    const std::vector<Eigen::Vector3d>& dirs; // unit directions
    std::vector<Eigen::Vector3d> unit;        // normalised as the constructor does it
    std::vector<std::vector<int>> ring;       // neighbours in the whole set's triangulation
    std::vector<char> local;                  // an interior vertex of it, without a repeat

    explicit PiecewiseLooAccess(const std::vector<Eigen::Vector3d>& d) : dirs(d) {
        const int n = int(dirs.size());
        unit.reserve(size_t(n));
        for (const auto& v : dirs) {
            const double len = v.norm();
            unit.push_back(std::isfinite(len) && len > 0.0 ? Eigen::Vector3d(v / len)
                                                           : Eigen::Vector3d(0, 0, 1));
        }
        ring.assign(size_t(n), {});
        local.assign(size_t(n), 0);
        const DirectionInterpolator whole(dirs, LightGrid{});
        for (const auto& t : whole.triangles_)
            for (int k = 0; k < 3; ++k) {
                ring[size_t(t[k])].push_back(t[(k + 1) % 3]);
                ring[size_t(t[k])].push_back(t[(k + 2) % 3]);
            }
        for (int i = 0; i < n; ++i) {
            auto& r = ring[size_t(i)];
            std::sort(r.begin(), r.end());
            r.erase(std::unique(r.begin(), r.end()), r.end());
            local[size_t(i)] = r.size() >= 3;
        }
        for (const auto& e : whole.hullEdges_)
            local[size_t(e[0])] = local[size_t(e[1])] = 0;
        for (int i = 0; i < n; ++i)
            for (int j = i + 1; j < n; ++j)
                if ((unit[size_t(i)] - unit[size_t(j)]).squaredNorm() < 1e-18)
                    local[size_t(i)] = local[size_t(j)] = 0;
    }

    // Sample i's prediction from the others (their indices).
    std::vector<SampleWeight> predict(int i) const {
        if (local[size_t(i)]) {
            std::vector<int> patch;
            for (int a : ring[size_t(i)]) {
                patch.push_back(a);
                patch.insert(patch.end(), ring[size_t(a)].begin(), ring[size_t(a)].end());
            }
            std::sort(patch.begin(), patch.end());
            patch.erase(std::unique(patch.begin(), patch.end()), patch.end());
            std::erase(patch, i);
            std::vector<Eigen::Vector3d> pd;
            pd.reserve(patch.size());
            for (int j : patch)
                pd.push_back(dirs[size_t(j)]);
            const DirectionInterpolator di(pd, projectionFrame(unit, i));
            if (!di.triangles_.empty() && di.lineOrder_.empty()) {
                // The same search as scatteredWeights: a triangle must hold the sample.
                const Eigen::Vector2d x = di.project(unit[size_t(i)]);
                double bestMin = -INFINITY;
                int best = -1;
                for (int k = 0; k < int(di.triangles_.size()); ++k) {
                    const auto& tr = di.triangles_[size_t(k)];
                    const auto &a = di.projected_[size_t(tr[0])], &b = di.projected_[size_t(tr[1])],
                               &c = di.projected_[size_t(tr[2])];
                    const double area = cross(b - a, c - a);
                    if (!(area > 0.0))
                        continue;
                    const double lowest =
                        std::min({cross(b - x, c - x) / area, cross(c - x, a - x) / area,
                                  cross(a - x, b - x) / area});
                    if (lowest > bestMin) {
                        bestMin = lowest;
                        best = k;
                    }
                }
                // A fourth point on (or nearly on) that triangle's circle: the others' whole
                // triangulation may split the cocircular points the other way (rings of a dome).
                bool tie = best < 0;
                if (!tie) {
                    const auto& tr = di.triangles_[size_t(best)];
                    const Triangle circle = makeTriangle(tr[0], tr[1], tr[2], di.projected_);
                    for (int k = 0; k < int(patch.size()) && !tie; ++k)
                        if (k != tr[0] && k != tr[1] && k != tr[2])
                            tie =
                                std::abs((di.projected_[size_t(k)] - circle.centre).squaredNorm() -
                                         circle.radius2) <= 1e-7 * circle.radius2;
                }
                if (!tie && bestMin >= -1e-9) {
                    std::vector<SampleWeight> w = di.weights(dirs[size_t(i)]);
                    for (auto& e : w)
                        e.sample = patch[size_t(e.sample)];
                    return w;
                }
            }
        }
        return predictFull(i);
    }

    std::vector<SampleWeight> predictFull(int i) const {
        const int n = int(dirs.size());
        std::vector<Eigen::Vector3d> others;
        std::vector<int> index;
        for (int j = 0; j < n; ++j)
            if (j != i) {
                others.push_back(dirs[size_t(j)]);
                index.push_back(j);
            }
        const DirectionInterpolator di(others, LightGrid{});
        std::vector<SampleWeight> w = di.weights(dirs[size_t(i)]);
        for (auto& e : w)
            e.sample = index[size_t(e.sample)];
        return w;
    }
};

// --- kernel mode ------------------------------------------------------------------------------

namespace {

int trendOrder(int terms) {
    return terms >= 16 ? 4 : terms >= 9 ? 3 : terms >= 4 ? 2 : 1;
}

Eigen::MatrixXd trendMatrix(const std::vector<Eigen::Vector3d>& dirs, int terms) {
    const int order = trendOrder(terms), T = order * order;
    Eigen::MatrixXd H(Eigen::Index(dirs.size()), T);
    std::vector<double> row(static_cast<size_t>(T));
    for (size_t i = 0; i < dirs.size(); ++i) {
        evaluateBasis(BasisKind::HemisphericalHarmonics, order, dirs[i], row.data());
        for (int t = 0; t < T; ++t)
            H(Eigen::Index(i), t) = row[size_t(t)];
    }
    return H;
}

Eigen::VectorXd trendRow(const Eigen::Vector3d& d, int terms) {
    const int order = trendOrder(terms);
    Eigen::VectorXd h(order * order);
    evaluateBasis(BasisKind::HemisphericalHarmonics, order, d, h.data());
    return h;
}

double kernelValue(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double width) {
    return std::exp(-(a - b).squaredNorm() / (2.0 * width * width));
}

Eigen::MatrixXd kernelMatrix(const std::vector<Eigen::Vector3d>& dirs, double width) {
    const Eigen::Index n = Eigen::Index(dirs.size());
    Eigen::MatrixXd K(n, n);
    for (Eigen::Index i = 0; i < n; ++i)
        for (Eigen::Index j = 0; j <= i; ++j)
            K(i, j) = K(j, i) = kernelValue(dirs[size_t(i)], dirs[size_t(j)], width);
    return K;
}

struct KernelEigen {
    Eigen::MatrixXd U;
    Eigen::VectorXd values;
};

KernelEigen kernelEigen(const std::vector<Eigen::Vector3d>& dirs, double width) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(kernelMatrix(dirs, width));
    return {es.eigenvectors(), es.eigenvalues().cwiseMax(0.0)};
}

// The operators of one kernel setting: the fit at a direction d is y^T (Q k(d) + B^T h(d)),
// and the residual at the samples is lambda Q y (so leave-one-out residuals are (Q y)_i / Q_ii).
struct KernelOperators {
    Eigen::MatrixXd Q; // N x N, symmetric
    Eigen::MatrixXd B; // T x N
    bool ok = false;
};

KernelOperators kernelOperators(const KernelEigen& ke, const Eigen::MatrixXd& H, double lambda) {
    KernelOperators op;
    const Eigen::VectorXd dinv = (ke.values.array() + lambda).inverse().matrix();
    const Eigen::MatrixXd Ainv = ke.U * dinv.asDiagonal() * ke.U.transpose();
    const Eigen::MatrixXd M = Ainv * H; // N x T
    Eigen::MatrixXd C = H.transpose() * M;
    C.diagonal().array() +=
        1e-12 * std::max(C.trace() / double(std::max<Eigen::Index>(1, C.rows())), 1e-300);
    op.B = C.ldlt().solve(M.transpose());
    op.Q = Ainv - M * op.B;
    op.ok = op.B.allFinite() && op.Q.allFinite();
    return op;
}

// Least-squares trend alone: B = (H^T H)^-1 H^T.
Eigen::MatrixXd trendOperator(const Eigen::MatrixXd& H) {
    Eigen::MatrixXd G = H.transpose() * H;
    G.diagonal().array() +=
        1e-9 * std::max(G.trace() / double(std::max<Eigen::Index>(1, G.rows())), 1e-300);
    return G.ldlt().solve(H.transpose());
}

double nearestDistance(const std::vector<Eigen::Vector3d>& dirs, size_t i) {
    double best = INFINITY;
    for (size_t j = 0; j < dirs.size(); ++j) {
        const double d = (dirs[i] - dirs[j]).norm();
        if (j != i && d > 1e-9)
            best = std::min(best, d);
    }
    return best;
}

std::vector<Eigen::Vector3d> unitDirections(const std::vector<Eigen::Vector3d>& dirs) {
    std::vector<Eigen::Vector3d> out;
    out.reserve(dirs.size());
    for (const auto& d : dirs) {
        const double n = d.norm();
        out.push_back(std::isfinite(n) && n > 0.0 ? Eigen::Vector3d(d / n)
                                                  : Eigen::Vector3d(0, 0, 1));
    }
    return out;
}

// Squared error of predicting sample i by weights w over the other samples: r^T G r with
// r = e_i - w.
double predictionError(const Eigen::MatrixXd& gram, int i, const std::vector<SampleWeight>& w) {
    double e = gram(i, i);
    for (const auto& a : w) {
        e -= 2.0 * a.weight * gram(i, a.sample);
        for (const auto& b : w)
            e += a.weight * b.weight * gram(a.sample, b.sample);
    }
    return std::max(0.0, e);
}

// The piecewise interpolation's leave-one-out predictions. Scattered: sample i from the
// triangulation of the others. Grid: the average of the linear predictions from its theta
// neighbours and its phi neighbours (those that exist on both sides; else the nearest
// neighbour in the grid). `tries` samples, evenly spread, are left out in turn.
struct PiecewiseLoo {
    std::vector<int> samples;                    // the samples left out
    std::vector<std::vector<SampleWeight>> pred; // their prediction from the others
    std::vector<double> error;                   // its squared error
    double mean() const {
        double s = 0;
        for (double e : error)
            s += e;
        return error.empty() ? INFINITY : s / double(error.size());
    }
};

// exact: every scattered sample from the others' whole triangulation (the reference path).
PiecewiseLoo piecewiseLoo(const std::vector<Eigen::Vector3d>& dirs, const LightGrid& grid,
                          const Eigen::MatrixXd& gram, int tries, bool exact = false) {
    PiecewiseLoo out;
    const int n = int(dirs.size());
    if (n < 2)
        return out;
    tries = std::min(n, tries);
    std::optional<PiecewiseLooAccess> scattered;
    if (!grid.isGrid)
        scattered.emplace(dirs);
    for (int t = 0; t < tries; ++t) {
        const int i = int((int64_t(t) * n) / tries);
        std::vector<SampleWeight> w;
        if (grid.isGrid) {
            const int p = grid.p(), q = grid.q();
            int a = -1, b = -1;
            for (int k = 0; k < int(grid.sampleAt.size()); ++k)
                if (grid.sampleAt[size_t(k)] == i) {
                    a = k / q;
                    b = k % q;
                }
            if (a < 0)
                continue;
            auto at = [&](int r, int c) { return grid.sampleAt[size_t(r) * q + size_t(c)]; };
            std::vector<std::vector<SampleWeight>> preds;
            if (a > 0 && a + 1 < p) {
                const double u = (grid.theta[size_t(a)] - grid.theta[size_t(a - 1)]) /
                                 (grid.theta[size_t(a + 1)] - grid.theta[size_t(a - 1)]);
                preds.push_back({{at(a - 1, b), 1 - u}, {at(a + 1, b), u}});
            }
            const bool wraps = grid.phiWraps && q >= 3;
            if (wraps || (b > 0 && b + 1 < q)) {
                const int b0 = (b + q - 1) % q, b1 = (b + 1) % q;
                double span = grid.phi[size_t(b1)] - grid.phi[size_t(b0)];
                double off = grid.phi[size_t(b)] - grid.phi[size_t(b0)];
                if (span <= 0)
                    span += kTwoPi;
                if (off < 0)
                    off += kTwoPi;
                const double u = span > 0 ? std::clamp(off / span, 0.0, 1.0) : 0.5;
                preds.push_back({{at(a, b0), 1 - u}, {at(a, b1), u}});
            }
            if (preds.empty()) {
                const int s = p > 1 ? at(a > 0 ? a - 1 : a + 1, b) : at(a, b > 0 ? b - 1 : b + 1);
                preds.push_back({{s, 1.0}});
            }
            for (const auto& pr : preds)
                for (const auto& e : pr)
                    w.push_back({e.sample, e.weight / double(preds.size())});
        } else {
            w = exact ? scattered->predictFull(i) : scattered->predict(i);
        }
        out.samples.push_back(i);
        out.error.push_back(predictionError(gram, i, w));
        out.pred.push_back(std::move(w));
    }
    return out;
}

// A kernel setting's leave-one-out figures, from its residual operator R (symmetric; the LOO
// residual of sample i is (R y)_i / R_ii): the kernel alone, and blended per sample with the
// piecewise interpolation (pw must cover every sample, in order).
struct KernelScore {
    double kernel = INFINITY, blend = INFINITY;
    std::vector<double> share; // per sample, the kernel's share that minimises its LOO error
};

// RG = R G, given.
KernelScore scoreOperator(const Eigen::MatrixXd& R, const Eigen::MatrixXd& RG,
                          const PiecewiseLoo& pw) {
    KernelScore sc;
    const Eigen::Index n = R.rows();
    const bool blend = Eigen::Index(pw.samples.size()) == n;
    // (R G R)_ii = sum_j (RG)_ij R_ji = sum_j (RG)_ij R_ij: column by column (contiguous).
    Eigen::VectorXd rgr = Eigen::VectorXd::Zero(n);
    for (Eigen::Index j = 0; j < n; ++j)
        rgr += RG.col(j).cwiseProduct(R.col(j));
    std::vector<double> ekk(static_cast<size_t>(n)), ekp(static_cast<size_t>(n));
    double sum = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
        const double r = R(i, i);
        const double num = rgr[i];
        if (!(r * r > 1e-300) || !std::isfinite(num))
            return sc;
        ekk[size_t(i)] = std::max(0.0, num) / (r * r);
        sum += ekk[size_t(i)];
        if (blend) {
            double cross = RG(i, i);
            for (const auto& e : pw.pred[size_t(i)])
                cross -= e.weight * RG(i, e.sample);
            ekp[size_t(i)] = cross / r;
        }
    }
    sc.kernel = n > 0 ? sum / double(n) : INFINITY;
    if (!blend)
        return sc;
    sc.share.resize(size_t(n));
    for (Eigen::Index i = 0; i < n; ++i) {
        const double kk = ekk[size_t(i)], pp = pw.error[size_t(i)], kp = ekp[size_t(i)];
        const double den = kk + pp - 2 * kp;
        sc.share[size_t(i)] = den > 1e-300 ? std::clamp((pp - kp) / den, 0.0, 1.0) : 1.0;
    }
    // Honest: sample i's share interpolated from the others' (as a new direction gets it).
    double b = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
        double t = 0;
        for (const auto& e : pw.pred[size_t(i)])
            t += e.weight * sc.share[size_t(e.sample)];
        t = std::clamp(t, 0.0, 1.0);
        const double kk = ekk[size_t(i)], pp = pw.error[size_t(i)], kp = ekp[size_t(i)];
        b += std::max(0.0, t * t * kk + (1 - t) * (1 - t) * pp + 2 * t * (1 - t) * kp);
    }
    sc.blend = b / double(n);
    return sc;
}

// The direct path (the reference): every setting from the kernel's eigendecomposition, its
// operators formed and multiplied by the Gram matrix (~2 N^3 per setting).
KernelScore kernelScore(const KernelEigen* ke, const Eigen::MatrixXd& H, double lambda,
                        const Eigen::MatrixXd& gram, const PiecewiseLoo& pw) {
    if (!ke) { // trend alone: R = I - H B
        const Eigen::MatrixXd B = trendOperator(H);
        Eigen::MatrixXd R = -H * B;
        R.diagonal().array() += 1.0;
        return scoreOperator(R, R * gram, pw);
    }
    const KernelOperators op = kernelOperators(*ke, H, lambda);
    return op.ok ? scoreOperator(op.Q, op.Q * gram, pw) : KernelScore{};
}

// The fast path. Trend alone: R G = G - H (B G), O(N^2 T).
KernelScore trendScoreFast(const Eigen::MatrixXd& H, const Eigen::MatrixXd& gram,
                           const PiecewiseLoo& pw) {
    const Eigen::MatrixXd B = trendOperator(H);
    Eigen::MatrixXd R = -H * B;
    R.diagonal().array() += 1.0;
    const Eigen::MatrixXd BG = B * gram;
    Eigen::MatrixXd RG = gram;
    RG.noalias() -= H * BG;
    return scoreOperator(R, RG, pw);
}

// One (width, ridge) pair for every trend size: A = K + lambda I by one Cholesky factorisation,
// A^-1 and A^-1 G once (~3 N^3 flops); then per trend Q = A^-1 - M B with M = A^-1 H,
// B = (H^T M)^-1 M^T (the operators of kernelOperators) and Q G = A^-1 G - M (B G), O(N^2 T).
// The same figures as the direct path, to rounding.
std::vector<KernelScore> kernelScoresFast(const std::vector<Eigen::Vector3d>& dirs, double width,
                                          double lambda,
                                          const std::vector<const Eigen::MatrixXd*>& Hs,
                                          const Eigen::MatrixXd& gram, const PiecewiseLoo& pw) {
    const Eigen::Index n = Eigen::Index(dirs.size());
    Eigen::MatrixXd Ainv;
    {
        Eigen::MatrixXd A = kernelMatrix(dirs, width);
        A.diagonal().array() += lambda;
        Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(A);
        if (llt.info() == Eigen::Success) {
            Ainv = llt.solve(Eigen::MatrixXd::Identity(n, n));
        } else { // numerically indefinite (a tiny ridge): the eigendecomposition, clamped
            const KernelEigen ke = kernelEigen(dirs, width);
            const Eigen::VectorXd dinv = (ke.values.array() + lambda).inverse().matrix();
            Ainv = ke.U * dinv.asDiagonal() * ke.U.transpose();
        }
    }
    std::vector<KernelScore> out(Hs.size());
    if (!Ainv.allFinite())
        return out;
    Eigen::MatrixXd AinvG(n, n);
    AinvG.noalias() = Ainv * gram;
    Eigen::MatrixXd Q, QG;
    for (size_t t = 0; t < Hs.size(); ++t) {
        const Eigen::MatrixXd& H = *Hs[t];
        const Eigen::MatrixXd M = Ainv * H; // N x T
        Eigen::MatrixXd C = H.transpose() * M;
        C.diagonal().array() +=
            1e-12 * std::max(C.trace() / double(std::max<Eigen::Index>(1, C.rows())), 1e-300);
        const Eigen::MatrixXd B = C.ldlt().solve(M.transpose()); // T x N
        if (!B.allFinite())
            continue;
        Q = Ainv;
        Q.noalias() -= M * B;
        const Eigen::MatrixXd BG = B * gram;
        QG = AinvG;
        QG.noalias() -= M * BG;
        if (Q.allFinite() && QG.allFinite())
            out[t] = scoreOperator(Q, QG, pw);
    }
    return out;
}

} // namespace

namespace {

// Whether x (projected) lies in one of the triangles.
bool insideTriangles(const Eigen::Vector2d& x, const std::vector<Eigen::Vector3i>& triangles,
                     const std::vector<Eigen::Vector2d>& pts) {
    for (const auto& tr : triangles) {
        const auto &a = pts[tr[0]], &b = pts[tr[1]], &c = pts[tr[2]];
        const double area = cross(b - a, c - a);
        if (!(area > 0.0))
            continue;
        const double tol = -1e-9 * area;
        if (cross(b - x, c - x) >= tol && cross(c - x, a - x) >= tol && cross(a - x, b - x) >= tol)
            return true;
    }
    return false;
}

// Outside the hull the kernel's weights may sum their magnitudes to at most this; beyond, they
// are blended toward the piecewise (non-negative) weights until they do.
constexpr double kMaxOutsideGain = 3.0;

} // namespace

bool DirectionInterpolator::buildKernel() {
    const int n = int(dirs_.size());
    if (n < 8 || n > kMaxKernelSamples || triangles_.empty())
        return false; // too few, too many, or all on one line: the piecewise interpolation
    if (!params_.blend.empty() && params_.blend.size() != size_t(n))
        params_.blend.clear(); // shares for another set of samples: the kernel alone
    int terms = trendOrder(params_.trendTerms);
    while (terms > 1 && terms * terms * 2 > n)
        --terms;
    params_.trendTerms = terms * terms;
    const Eigen::MatrixXd H = trendMatrix(dirs_, params_.trendTerms);
    if (params_.width > 0) {
        const KernelOperators op =
            kernelOperators(kernelEigen(dirs_, params_.width), H, std::max(params_.lambda, 1e-9));
        if (!op.ok)
            return false;
        kernelQ_ = op.Q;
        trendB_ = op.B;
    } else {
        trendB_ = trendOperator(H);
        if (!trendB_.allFinite())
            return false;
    }
    snapRadius_.resize(size_t(n));
    std::vector<double> spacing;
    for (int i = 0; i < n; ++i) {
        const double d = nearestDistance(dirs_, size_t(i));
        snapRadius_[size_t(i)] = std::isfinite(d) ? d / 3.0 : 0.0;
        if (std::isfinite(d))
            spacing.push_back(d);
    }
    // Extrapolation margin beyond the hull: the median spacing of the samples (chord ~ angle).
    std::sort(spacing.begin(), spacing.end());
    margin_ = spacing.empty() ? 0.0 : std::min(spacing[spacing.size() / 2], 0.35);
    return true;
}

Eigen::Vector3d DirectionInterpolator::clampToHull(const Eigen::Vector3d& dir) const {
    if (triangles_.empty())
        return dir;
    const Eigen::Vector2d x = project(dir);
    if (insideTriangles(x, triangles_, projected_))
        return dir; // inside the captured cone
    double bestDist = INFINITY;
    Eigen::Vector2d best = x;
    for (const auto& e : hullEdges_) {
        const auto &a = projected_[e[0]], &b = projected_[e[1]];
        const Eigen::Vector2d p = a + segmentParameter(x, a, b) * (b - a);
        const double dist = (p - x).squaredNorm();
        if (dist < bestDist) {
            bestDist = dist;
            best = p;
        }
    }
    // Inverse stereographic projection: the nearest direction of the hull.
    const double r2 = best.squaredNorm();
    const Eigen::Vector3d l(2 * best.x() / (1 + r2), 2 * best.y() / (1 + r2), (1 - r2) / (1 + r2));
    const Eigen::Vector3d edge = (frame_.transpose() * l).normalized();
    // Up to `margin_` (radians) beyond the hull the fit extrapolates (a held-out light of the
    // lowest ring lies just outside the chords between its neighbours); further out, the
    // direction at that margin on the great circle from the hull toward the query.
    const double angle = std::acos(std::clamp(edge.dot(dir), -1.0, 1.0));
    if (angle <= margin_)
        return dir;
    const Eigen::Vector3d away = dir - edge * edge.dot(dir);
    if (!(away.norm() > 1e-12))
        return edge;
    return (std::cos(margin_) * edge + std::sin(margin_) * away.normalized()).normalized();
}

std::vector<SampleWeight> DirectionInterpolator::kernelWeights(const Eigen::Vector3d& dirIn) const {
    const Eigen::Vector3d d = clampToHull(dirIn);
    const int n = int(dirs_.size());
    Eigen::VectorXd w = trendB_.transpose() * trendRow(d, params_.trendTerms);
    if (kernelQ_.size() > 0) {
        Eigen::VectorXd k(n);
        for (int i = 0; i < n; ++i)
            k[i] = kernelValue(d, dirs_[size_t(i)], params_.width);
        w.noalias() += kernelQ_ * k;
    }
    if (!insideTriangles(project(d), triangles_, projected_)) {
        // Extrapolating: toward the piecewise weights (the nearest point of the hull, a convex
        // combination of captured images) as the direction leaves the hull, all of the way at
        // the margin; and no weight set that amplifies the samples' differences much.
        const std::vector<SampleWeight> pw = scatteredWeights(d);
        Eigen::Vector3d onHull = Eigen::Vector3d::Zero();
        for (const SampleWeight& e : pw)
            onHull += e.weight * dirs_[size_t(e.sample)];
        const double beyond = onHull.norm() > 1e-12
                                  ? std::acos(std::clamp(d.dot(onHull.normalized()), -1.0, 1.0))
                                  : margin_;
        const double kernelShare = margin_ > 0 ? std::clamp(1.0 - beyond / margin_, 0.0, 1.0) : 0.0;
        w *= kernelShare;
        for (const SampleWeight& e : pw)
            w[e.sample] += (1.0 - kernelShare) * e.weight;
        const double gain = w.cwiseAbs().sum();
        if (gain > kMaxOutsideGain) {
            const double keep = (kMaxOutsideGain - 1.0) / (gain - 1.0);
            w *= keep;
            for (const SampleWeight& e : scatteredWeights(d))
                w[e.sample] += (1.0 - keep) * e.weight;
        }
    }
    // Near a sample: toward that sample alone (exact at the captured direction).
    int nearest = 0;
    double best = -INFINITY;
    for (int i = 0; i < n; ++i) {
        const double c = d.dot(dirs_[size_t(i)]);
        if (c > best) {
            best = c;
            nearest = i;
        }
    }
    const double dist = (d - dirs_[size_t(nearest)]).norm();
    const double radius = snapRadius_[size_t(nearest)];
    if (dist < radius) {
        double t = 1.0 - dist / radius;
        t = t * t * (3.0 - 2.0 * t);
        w *= 1.0 - t;
        w[nearest] += t;
    }
    if (!params_.blend.empty()) {
        // The kernel's share here, from the samples' shares by the piecewise weights.
        const std::vector<SampleWeight> pw = grid_.isGrid ? gridWeights(d) : scatteredWeights(d);
        double share = 0;
        for (const SampleWeight& e : pw)
            share += e.weight * double(params_.blend[size_t(e.sample)]) / 255.0;
        share = std::clamp(share, 0.0, 1.0);
        w *= share;
        for (const SampleWeight& e : pw)
            w[e.sample] += (1.0 - share) * e.weight;
    }
    std::vector<SampleWeight> out;
    const double floor = 1e-7 * w.cwiseAbs().maxCoeff();
    for (int i = 0; i < n; ++i)
        if (std::abs(w[i]) > floor && std::isfinite(w[i]))
            out.push_back({i, w[i]});
    if (out.empty())
        out.push_back({nearest, 1.0});
    // The trend holds the constant, so the weights sum to 1 up to the ridge and the dropped
    // entries: make it exact (the mean's weight is their sum).
    double sum = 0;
    for (const SampleWeight& e : out)
        sum += e.weight;
    if (std::abs(sum - 1.0) < 0.5)
        for (SampleWeight& e : out)
            e.weight /= sum;
    return out;
}

double leaveOneOutError(const std::vector<Eigen::Vector3d>& dirsIn, const LightGrid& grid,
                        const Eigen::MatrixXd& gram, const InterpolationParams& params) {
    const auto dirs = unitDirections(dirsIn);
    const int n = int(dirs.size());
    if (gram.rows() != n || gram.cols() != n)
        return INFINITY;
    const DirectionInterpolator probe(dirs, grid);
    const LightGrid& g = probe.isGrid() ? grid : LightGrid{};
    if (params.kind == InterpolationParams::Kind::Piecewise)
        return piecewiseLoo(dirs, g, gram, n).mean();
    const PiecewiseLoo pw = params.blend.empty() ? PiecewiseLoo{} : piecewiseLoo(dirs, g, gram, n);
    const Eigen::MatrixXd H = trendMatrix(dirs, params.trendTerms);
    KernelScore sc;
    if (params.width > 0) {
        const KernelEigen ke = kernelEigen(dirs, params.width);
        sc = kernelScore(&ke, H, std::max(params.lambda, 1e-9), gram, pw);
    } else {
        sc = kernelScore(nullptr, H, 0, gram, pw);
    }
    return params.blend.empty() ? sc.kernel : sc.blend;
}

namespace detail {

InterpolationParams chooseInterpolation(const std::vector<Eigen::Vector3d>& dirsIn,
                                        const LightGrid& grid, const Eigen::MatrixXd& gram,
                                        LooPath path, int threads) {
    InterpolationParams out;
    const auto dirs = unitDirections(dirsIn);
    const int n = int(dirs.size());
    if (gram.rows() != n || gram.cols() != n || !gram.allFinite())
        return out;
    const DirectionInterpolator probe(dirs, grid);
    const LightGrid& g = probe.isGrid() ? grid : LightGrid{};
    const bool kernelOffered = n >= 8 && n <= kMaxKernelSamples &&
                               !DirectionInterpolator(dirs, LightGrid{}).triangles().empty();
    // Every sample once when the kernel is offered (the blend needs all); else a spread subset.
    const PiecewiseLoo pw =
        piecewiseLoo(dirs, g, gram, kernelOffered ? n : 160, path == LooPath::Direct);
    out.looPiecewise = pw.mean();
    if (!kernelOffered)
        return out;
    std::vector<double> spacing;
    for (int i = 0; i < n; ++i) {
        const double d = nearestDistance(dirs, size_t(i));
        if (std::isfinite(d))
            spacing.push_back(d);
    }
    if (spacing.empty())
        return out;
    std::nth_element(spacing.begin(), spacing.begin() + spacing.size() / 2, spacing.end());
    const double h = spacing[spacing.size() / 2];

    std::vector<int> trends;
    for (int t : {1, 4, 9, 16})
        if (2 * t <= n)
            trends.push_back(t);
    std::vector<std::pair<int, Eigen::MatrixXd>> trendCache;
    for (int t : trends)
        trendCache.emplace_back(t, trendMatrix(dirs, t));
    auto trendFor = [&](int terms) -> const Eigen::MatrixXd& {
        for (const auto& e : trendCache)
            if (e.first == terms)
                return e.second;
        trendCache.emplace_back(terms, trendMatrix(dirs, terms));
        return trendCache.back().second;
    };
    std::vector<std::pair<double, KernelEigen>> eigenCache; // the direct path
    auto eigenFor = [&](double width) -> const KernelEigen& {
        for (const auto& e : eigenCache)
            if (e.first == width)
                return e.second;
        eigenCache.emplace_back(width, kernelEigen(dirs, width));
        return eigenCache.back().second;
    };
    // Every setting's score, computed once: a sweep's (width, ridge) pairs side by side (each
    // for every trend size, which costs little more than one), then the search below reads them in
    // its order, so the choice does not depend on the threads.
    std::map<std::tuple<int, double, double>, KernelScore> scores;
    const int maxThreads = std::min(resolveThreads(threads), 8); // ~5 N x N matrices each
    auto evaluate = [&](const std::vector<std::pair<double, double>>& pairs) {
        std::vector<std::pair<double, double>> todo;
        for (const auto& pr : pairs)
            if (!scores.count({trends.front(), pr.first, pr.second}) &&
                std::find(todo.begin(), todo.end(), pr) == todo.end())
                todo.push_back(pr);
        if (todo.empty())
            return;
        std::vector<const Eigen::MatrixXd*> Hs;
        for (int t : trends)
            Hs.push_back(&trendFor(t));
        std::vector<std::vector<KernelScore>> got(todo.size());
        if (path == LooPath::Direct) {
            for (size_t k = 0; k < todo.size(); ++k)
                for (int t : trends)
                    got[k].push_back(kernelScore(&eigenFor(todo[k].first), trendFor(t),
                                                 todo[k].second, gram, pw));
        } else {
            parallelFor(int(todo.size()), maxThreads, [&](int k, int) {
                got[size_t(k)] = kernelScoresFast(dirs, todo[size_t(k)].first,
                                                  todo[size_t(k)].second, Hs, gram, pw);
            });
        }
        for (size_t k = 0; k < todo.size(); ++k)
            for (size_t t = 0; t < trends.size(); ++t)
                scores.emplace(std::make_tuple(trends[t], todo[k].first, todo[k].second),
                               std::move(got[k][t]));
    };
    auto scoreOf = [&](int terms, double width, double lambda) -> const KernelScore& {
        const auto key = std::make_tuple(terms, width, width > 0 ? lambda : 0.0);
        auto it = scores.find(key);
        if (it != scores.end())
            return it->second;
        if (width > 0) {
            evaluate({{width, lambda}});
            it = scores.find(key);
            if (it != scores.end())
                return it->second;
        }
        // The trend alone, or a trend size outside the list.
        const Eigen::MatrixXd& H = trendFor(terms);
        KernelScore sc;
        if (width > 0)
            sc = path == LooPath::Direct
                     ? kernelScore(&eigenFor(width), H, lambda, gram, pw)
                     : std::move(kernelScoresFast(dirs, width, lambda, {&H}, gram, pw)[0]);
        else
            sc = path == LooPath::Direct ? kernelScore(nullptr, H, 0, gram, pw)
                                         : trendScoreFast(H, gram, pw);
        return scores.emplace(key, std::move(sc)).first->second;
    };
    InterpolationParams bestP;
    bestP.kind = InterpolationParams::Kind::Kernel;
    double bestE = INFINITY;
    std::vector<double> bestShare;
    bool bestBlends = false;
    auto tryOne = [&](int terms, double width, double lambda) {
        const KernelScore& sc = scoreOf(terms, width, lambda);
        const bool blends = sc.blend < sc.kernel;
        const double e = std::min(sc.kernel, sc.blend);
        if (e < bestE) {
            bestE = e;
            bestBlends = blends;
            bestShare = sc.share;
            bestP.trendTerms = terms;
            bestP.width = width;
            bestP.lambda = width > 0 ? lambda : 0;
        }
    };
    const bool large = n > 150;
    const std::vector<double> widths =
        large ? std::vector<double>{0.7, 1.0, 1.4, 2.0, 2.8, 4.0}
              : std::vector<double>{0.5, 0.7, 1.0, 1.4, 2.0, 2.8, 4.0, 5.6};
    const std::vector<double> lambdas =
        large ? std::vector<double>{1e-6, 1e-4, 1e-3, 1e-2, 0.1, 1.0}
              : std::vector<double>{1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0};
    {
        std::vector<std::pair<double, double>> pairs;
        for (double f : widths)
            pairs.emplace_back(f * h, 1e-3);
        evaluate(pairs);
    }
    for (int t : trends) {
        tryOne(t, 0, 0);
        for (double f : widths)
            tryOne(t, f * h, 1e-3);
    }
    for (int round = 0; round < (large ? 1 : 2) && bestP.width > 0; ++round) {
        const double w0 = bestP.width;
        {
            std::vector<std::pair<double, double>> pairs;
            for (double l : lambdas)
                pairs.emplace_back(w0, l);
            evaluate(pairs);
        }
        for (double l : lambdas)
            tryOne(bestP.trendTerms, w0, l);
        const double l0 = bestP.lambda;
        {
            std::vector<std::pair<double, double>> pairs;
            for (double f : {0.8, 0.9, 1.1, 1.25})
                pairs.emplace_back(w0 * f, l0);
            evaluate(pairs);
        }
        for (double f : {0.8, 0.9, 1.1, 1.25})
            tryOne(bestP.trendTerms, w0 * f, l0);
        const double w1 = bestP.width;
        for (int t : trends)
            tryOne(t, w1, bestP.lambda);
    }
    out.looKernel = bestE;
    if (!(bestE < out.looPiecewise))
        return out;
    bestP.looPiecewise = out.looPiecewise;
    bestP.looKernel = bestE;
    if (bestBlends) {
        bestP.blend.resize(size_t(n));
        for (int i = 0; i < n; ++i)
            bestP.blend[size_t(i)] = uint8_t(std::lround(255.0 * bestShare[size_t(i)]));
    }
    return bestP;
}

std::vector<std::vector<SampleWeight>>
piecewiseLooPredictions(const std::vector<Eigen::Vector3d>& dirsIn, const LightGrid& grid,
                        LooPath path) {
    const auto dirs = unitDirections(dirsIn);
    const int n = int(dirs.size());
    const DirectionInterpolator probe(dirs, grid);
    const PiecewiseLoo pw = piecewiseLoo(dirs, probe.isGrid() ? grid : LightGrid{},
                                         Eigen::MatrixXd::Zero(n, n), n, path == LooPath::Direct);
    return pw.pred;
}

} // namespace detail

InterpolationParams chooseInterpolation(const std::vector<Eigen::Vector3d>& dirs,
                                        const LightGrid& grid, const Eigen::MatrixXd& gram,
                                        int threads) {
    return detail::chooseInterpolation(dirs, grid, gram, detail::LooPath::Fast, threads);
}

InterpolationParams chooseInterpolation(const Model& m, int threads) {
    const int n = m.count, p = m.components() * m.layout.count();
    if (n <= 0 || p <= 0 || m.coeff.size() != size_t(n) * size_t(p) ||
        m.directions.size() != size_t(n))
        return {};
    if (n > kMaxKernelSamples) {
        InterpolationParams out; // the piecewise interpolation; no figures
        return out;
    }
    // The Gram matrix of what the samples' images hold, sum over blocks of A M A^T with M the
    // inner products of the block's eigenimage patches: a coefficient error costs what it does
    // in the image (rd: unit eigenvectors, M ~ I; paper: M = S; a block that keeps its samples
    // themselves: identity coefficients, M the samples' own Gram).
    const int nc = m.components(), blocks = m.layout.count(), B = m.layout.block;
    const size_t ps = m.planeSize();
    Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(n, n);
    // The eigenimage patches from the full planes, or from a packed model's tiles (the same
    // values, laid out as E's rows: Y, Cr, Cb tiles, row by row).
    const bool planes = m.eigenYcc.size() == ps * 3 * size_t(nc);
    if (!planes && !m.packed()) {
        using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
        const Eigen::Map<const RowMajor> Y(m.coeff.data(), n, p);
        const Eigen::MatrixXd Yd = Y.cast<double>();
        gram.selfadjointView<Eigen::Lower>().rankUpdate(Yd);
        gram = gram.selfadjointView<Eigen::Lower>();
        return chooseInterpolation(m.directions, m.grid, gram, threads);
    }
    std::vector<int> comps;
    Eigen::MatrixXd batch(n, std::max(256, nc));
    Eigen::Index used = 0;
    auto flush = [&] {
        if (used > 0)
            gram.selfadjointView<Eigen::Lower>().rankUpdate(batch.leftCols(used));
        used = 0;
    };
    for (int b = 0; b < blocks; ++b) {
        comps.clear();
        for (int j = 0; j < nc; ++j) {
            const int group = m.k > 0 ? j / m.k : 0, order = m.k > 0 ? j % m.k : 0;
            if (order < m.rankOf(group, b))
                comps.push_back(j);
        }
        const int r = int(comps.size());
        if (r == 0)
            continue;
        const int bx = b % m.layout.blocksX, by = b / m.layout.blocksX;
        Eigen::MatrixXd E(r, 3 * B * B);
        for (int c = 0; c < r; ++c) {
            if (!planes) {
                const float* t = m.packedTile(comps[size_t(c)], b);
                for (int i = 0; i < 3 * B * B; ++i)
                    E(c, i) = t ? t[i] : 0.0f;
                continue;
            }
            for (int ch = 0; ch < 3; ++ch)
                for (int y = 0; y < B; ++y)
                    for (int x = 0; x < B; ++x)
                        E(c, (ch * B + y) * B + x) =
                            m.eigenYcc[(size_t(comps[size_t(c)]) * 3 + ch) * ps +
                                       size_t(by * B + y) * m.layout.paddedWidth +
                                       size_t(bx * B + x)];
        }
        const Eigen::MatrixXd M = E * E.transpose();
        Eigen::MatrixXd A(n, r);
        for (int i = 0; i < n; ++i)
            for (int c = 0; c < r; ++c)
                A(i, c) = m.coeff[(size_t(i) * nc + comps[size_t(c)]) * blocks + b];
        // A M A^T = F F^T with F = A V S^1/2 (M = V S V^T, S >= 0 to rounding): the blocks'
        // F side by side, one symmetric rank update per batch (half the flops of A M A^T).
        const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(M);
        const Eigen::MatrixXd F =
            A * es.eigenvectors() * es.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
        if (used + r > batch.cols())
            flush();
        batch.middleCols(used, r) = F;
        used += r;
    }
    flush();
    gram = gram.selfadjointView<Eigen::Lower>();
    return chooseInterpolation(m.directions, m.grid, gram, threads);
}

} // namespace relume
