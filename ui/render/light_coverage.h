// Where the captured light directions are, to flag a preview light the data set never saw:
// below the horizon, lower than the lowest captured light, or far from every captured one. The
// relighting still works there, but it extrapolates.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace relume::ui {

// A light this much lower than the lowest captured one counts as outside.
constexpr double kElevationMarginDegrees = 2.0;

struct LightCheck {
    int nearest = -1;        // the captured direction closest to the light (-1: none)
    double angleDegrees = 0; // the angle between them
    double elevationDegrees = 0;
    bool outside = false;
    std::string reason; // why it is outside ("below the horizon", ...), empty when inside
};

class LightCoverage {
public:
    LightCoverage() = default;
    explicit LightCoverage(const std::vector<Eigen::Vector3d>& captured);

    bool empty() const { return dirs_.empty(); }
    double minElevationDegrees() const { return minElevation_; }
    // The median over the captured lights of the angle to their nearest neighbour.
    double spacingDegrees() const { return spacing_; }
    // How far from the nearest captured light a light may be and still count as inside.
    double maxGapDegrees() const;
    LightCheck check(const Eigen::Vector3d& dir) const;

private:
    std::vector<Eigen::Vector3d> dirs_;
    double minElevation_ = 0, spacing_ = 0;
};

} // namespace relume::ui
