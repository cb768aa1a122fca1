// Weights of the captured samples for an arbitrary light direction.
//  - grid: bilinear in (theta, phi) over the <= 4 neighbouring samples, phi wrapping around when
//    the grid covers the circle, theta clamped at the ends;
//  - scattered: Delaunay triangulation of the directions (stereographic projection from the
//    point opposite their mean direction), barycentric weights in the containing triangle; a
//    direction outside the hull takes the nearest point of the hull. One sample: weight 1 on it;
//    two samples, or all on one line in the projection: linear along the nearest segment.
// A zero or non-finite query direction is taken as the zenith +z. The projection suits sets
// within a hemisphere or so (light domes); samples near the projection centre (a set around the
// whole sphere) map far out and get long, thin triangles. A non-wrapping grid clamps phi to the
// nearer end of its arc (measured around the circle).
#pragma once

#include "relume/light_grid.h"

#include <Eigen/Core>
#include <vector>

namespace relume {

struct SampleWeight {
    int sample = 0;
    double weight = 0.0;
};

class DirectionInterpolator {
public:
    DirectionInterpolator() = default;
    DirectionInterpolator(const std::vector<Eigen::Vector3d>& dirs, const LightGrid& grid);

    // Weights are >= 0 and sum to 1; at most 4 entries (grid) or 3 (scattered).
    std::vector<SampleWeight> weights(const Eigen::Vector3d& dir) const;

    bool isGrid() const { return grid_.isGrid; }
    const std::vector<Eigen::Vector3i>& triangles() const { return triangles_; }

private:
    std::vector<Eigen::Vector3d> dirs_;
    LightGrid grid_;
    // scattered only
    std::vector<Eigen::Vector2d> projected_;
    std::vector<Eigen::Vector3i> triangles_;
    Eigen::Matrix3d frame_ = Eigen::Matrix3d::Identity();
    std::vector<Eigen::Vector2i> hullEdges_; // triangulation boundary, for queries outside it
    std::vector<int> lineOrder_; // degenerate sets: distinct samples sorted along their line

    Eigen::Vector2d project(const Eigen::Vector3d& dir) const;
    void buildScattered();
    std::vector<SampleWeight> gridWeights(const Eigen::Vector3d& dir) const;
    std::vector<SampleWeight> scatteredWeights(const Eigen::Vector3d& dir) const;
};

} // namespace relume
