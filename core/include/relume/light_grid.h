// Light directions on a regular (theta, phi) grid, and the angle convention.
// theta: angle from the zenith, which is +z (toward the camera, the top of a light dome);
// phi: azimuth atan2(y, x) in [0, 2*pi).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace relume {

void directionToAngles(const Eigen::Vector3d& dir, double& theta, double& phi);
Eigen::Vector3d anglesToDirection(double theta, double phi);

struct LightGrid {
    bool isGrid = false;
    std::vector<double> theta; // ascending, size p
    std::vector<double> phi;   // ascending in [0, 2pi), size q
    std::vector<int> sampleAt; // sampleAt[ti * q + pj] = sample index
    bool phiWraps = false;     // phi spacing is uniform around the full circle

    int p() const { return int(theta.size()); }
    int q() const { return int(phi.size()); }
};

// A grid when every sample is one (theta_i, phi_j) pair of a p x q product with p*q = m (angles
// compared within a small tolerance) and p, q >= 2; anything else is scattered.
LightGrid detectGrid(const std::vector<Eigen::Vector3d>& dirs);

} // namespace relume
