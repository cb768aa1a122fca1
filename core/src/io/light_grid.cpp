// The (theta, phi) angle convention and detection of a regular light grid.
#include "relume/light_grid.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace relume {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kAngleTolerance = 1e-4; // radians

// Groups sorted values whose neighbours differ by less than the tolerance; returns the mean of
// each group and, for every input position (in the original order), its group.
std::vector<double> cluster(const std::vector<double>& values, std::vector<int>& groupOf) {
    std::vector<size_t> order(values.size());
    for (size_t i = 0; i < order.size(); ++i)
        order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](size_t a, size_t b) { return values[a] < values[b]; });
    std::vector<double> means;
    groupOf.assign(values.size(), -1);
    double sum = 0.0;
    int members = 0;
    for (size_t k = 0; k < order.size(); ++k) {
        const double v = values[order[k]];
        if (k > 0 && v - values[order[k - 1]] >= kAngleTolerance) {
            means.push_back(sum / members);
            sum = 0.0;
            members = 0;
        }
        sum += v;
        ++members;
        groupOf[order[k]] = int(means.size());
    }
    if (members > 0)
        means.push_back(sum / members);
    return means;
}

} // namespace

void directionToAngles(const Eigen::Vector3d& dir, double& theta, double& phi) {
    // atan2 keeps full precision near the zenith, where acos(z) would not.
    theta = std::atan2(std::hypot(dir.x(), dir.y()), dir.z());
    phi = std::atan2(dir.y(), dir.x());
    if (phi < 0.0)
        phi += kTwoPi;
    if (phi >= kTwoPi || !std::isfinite(phi))
        phi = 0.0;
    if (!std::isfinite(theta))
        theta = 0.0;
}

Eigen::Vector3d anglesToDirection(double theta, double phi) {
    const double s = std::sin(theta);
    return {s * std::cos(phi), s * std::sin(phi), std::cos(theta)};
}

LightGrid detectGrid(const std::vector<Eigen::Vector3d>& dirs) {
    LightGrid none;
    const size_t m = dirs.size();
    if (m < 4)
        return none;
    std::vector<double> thetas(m), phis(m);
    for (size_t i = 0; i < m; ++i) {
        if (!dirs[i].allFinite() || !(dirs[i].norm() > 0.0))
            return none;
        directionToAngles(dirs[i], thetas[i], phis[i]);
        // At a pole the azimuth is undefined: such a set cannot be a product grid.
        if (thetas[i] < kAngleTolerance || thetas[i] > std::numbers::pi - kAngleTolerance)
            return none;
        // An azimuth just below 2pi is the same column as one just above 0.
        if (phis[i] > kTwoPi - kAngleTolerance)
            phis[i] -= kTwoPi;
    }
    std::vector<int> thetaOf, phiOf;
    LightGrid grid;
    grid.theta = cluster(thetas, thetaOf);
    grid.phi = cluster(phis, phiOf);
    for (double& v : grid.phi)
        v = std::max(v, 0.0);
    const int p = grid.p(), q = grid.q();
    if (p < 2 || q < 2 || size_t(p) * size_t(q) != m)
        return none;
    grid.sampleAt.assign(m, -1);
    for (size_t i = 0; i < m; ++i) {
        int& slot = grid.sampleAt[size_t(thetaOf[i]) * q + phiOf[i]];
        if (slot >= 0)
            return none; // two samples at one grid point, so another is missing
        slot = int(i);
    }
    const double spacing = kTwoPi / q;
    grid.phiWraps = true;
    for (int j = 0; j < q; ++j) {
        if (std::abs(grid.phi[j] - (grid.phi[0] + j * spacing)) > kAngleTolerance) {
            grid.phiWraps = false;
            break;
        }
    }
    grid.isGrid = true;
    return grid;
}

} // namespace relume
