#include "render/light_coverage.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

namespace relume::ui {

namespace {
constexpr double kDeg = 180.0 / std::numbers::pi;
double elevationOf(const Eigen::Vector3d& d) {
    return std::asin(std::clamp(d.z(), -1.0, 1.0)) * kDeg;
}
double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::acos(std::clamp(a.dot(b), -1.0, 1.0)) * kDeg;
}
std::string formatDegrees(double d) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0f°", d);
    return buf;
}
} // namespace

LightCoverage::LightCoverage(const std::vector<Eigen::Vector3d>& captured) {
    for (const Eigen::Vector3d& d : captured)
        if (d.allFinite() && d.norm() > 0)
            dirs_.push_back(d.normalized());
    if (dirs_.empty())
        return;
    minElevation_ = 90.0;
    for (const Eigen::Vector3d& d : dirs_)
        minElevation_ = std::min(minElevation_, elevationOf(d));
    if (dirs_.size() < 2)
        return;
    // Nearest-neighbour angles (at most 512 lights looked at: enough for a median).
    const size_t step = std::max<size_t>(1, dirs_.size() / 512);
    std::vector<double> nearest;
    for (size_t i = 0; i < dirs_.size(); i += step) {
        double best = 1e9;
        for (size_t j = 0; j < dirs_.size(); ++j)
            if (j != i)
                best = std::min(best, angleBetween(dirs_[i], dirs_[j]));
        nearest.push_back(best);
    }
    std::nth_element(nearest.begin(), nearest.begin() + long(nearest.size() / 2), nearest.end());
    spacing_ = nearest[nearest.size() / 2];
}

double LightCoverage::maxGapDegrees() const {
    return std::max(5.0, 2.0 * spacing_);
}

LightCheck LightCoverage::check(const Eigen::Vector3d& dir) const {
    LightCheck c;
    if (!dir.allFinite() || !(dir.norm() > 0)) {
        c.outside = true;
        c.reason = "no direction";
        return c;
    }
    const Eigen::Vector3d d = dir.normalized();
    c.elevationDegrees = elevationOf(d);
    if (dirs_.empty())
        return c;
    double best = 1e9;
    for (size_t i = 0; i < dirs_.size(); ++i) {
        const double a = angleBetween(d, dirs_[i]);
        if (a < best) {
            best = a;
            c.nearest = int(i);
        }
    }
    c.angleDegrees = best;
    // Below the lowest ring the relighting extrapolates at once: a small margin only.
    const double tolerance = kElevationMarginDegrees;
    if (c.elevationDegrees <= 0.0) {
        c.outside = true;
        c.reason = "at or below the horizon";
    } else if (c.elevationDegrees < minElevation_ - tolerance) {
        c.outside = true;
        c.reason = "elevation " + formatDegrees(c.elevationDegrees) +
                   ", below the lowest captured light (" + formatDegrees(minElevation_) + ")";
    } else if (best > maxGapDegrees()) {
        c.outside = true;
        c.reason = formatDegrees(best) + " from the nearest captured light (they are about " +
                   formatDegrees(spacing_) + " apart)";
    }
    return c;
}

} // namespace relume::ui
