// The leave-one-out machinery of chooseInterpolation (relume/direction_interpolator.h), with its
// reference path, for tests and measurements.
//  - Fast (what chooseInterpolation runs): per (width, ridge) pair one Cholesky factorisation of
//    K + lambda I, its inverse and the inverse times the Gram matrix; each trend size then a
//    rank-T update; the pairs of a sweep side by side on threads. The scattered piecewise
//    prediction of an interior sample from a triangulation of its neighbourhood.
//  - Direct (the code before it): per setting the kernel's eigendecomposition (cached per
//    width), the operators formed and multiplied by the Gram matrix; every scattered sample
//    predicted from the others' whole triangulation. One thread.
// Both search the same settings in the same order: the same choice and figures, to rounding.
#pragma once

#include "relume/direction_interpolator.h"

#include <Eigen/Core>
#include <vector>

namespace relume::detail {

enum class LooPath { Fast, Direct };

InterpolationParams chooseInterpolation(const std::vector<Eigen::Vector3d>& dirs,
                                        const LightGrid& grid, const Eigen::MatrixXd& gram,
                                        LooPath path, int threads = 0);

// The piecewise interpolation's leave-one-out prediction of every sample from the others.
std::vector<std::vector<SampleWeight>>
piecewiseLooPredictions(const std::vector<Eigen::Vector3d>& dirs, const LightGrid& grid,
                        LooPath path);

} // namespace relume::detail
