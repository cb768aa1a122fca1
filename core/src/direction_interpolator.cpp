// Sample weights for an arbitrary light direction: bilinear on a (theta, phi) grid, barycentric
// in a Delaunay triangulation (Bowyer-Watson) of the stereographically projected directions.
#include "relume/direction_interpolator.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numbers>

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
                                             const LightGrid& grid)
    : grid_(grid) {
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
    if (!grid_.isGrid)
        buildScattered();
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

void DirectionInterpolator::buildScattered() {
    const int m = int(dirs_.size());
    if (m == 0)
        return;
    // Projection centre: the mean direction, unless a sample lies near its antipode.
    auto worst = [&](const Eigen::Vector3d& c) {
        double w = 2.0;
        for (const auto& d : dirs_)
            w = std::min(w, 1.0 + d.dot(c));
        return w;
    };
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const auto& d : dirs_)
        sum += d;
    Eigen::Vector3d centre =
        sum.norm() > 1e-9 * m ? Eigen::Vector3d(sum.normalized()) : Eigen::Vector3d(0, 0, 1);
    if (worst(centre) < 0.05) {
        std::vector<Eigen::Vector3d> candidates{centre,     {1, 0, 0}, {-1, 0, 0}, {0, 1, 0},
                                                {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
        for (int i = 0; i < std::min(m, 64); ++i)
            candidates.push_back(dirs_[i]);
        double best = -1.0;
        for (const auto& c : candidates) {
            const double w = worst(c);
            if (w > best + 1e-12) {
                best = w;
                centre = c;
            }
        }
    }
    Eigen::Vector3d e1 = centre.unitOrthogonal();
    Eigen::Vector3d e2 = centre.cross(e1);
    frame_.row(0) = e1.transpose();
    frame_.row(1) = e2.transpose();
    frame_.row(2) = centre.transpose();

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

} // namespace relume
