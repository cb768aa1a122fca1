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
//
// Kernel mode (InterpolationParams::Kind::Kernel, chosen per bundle by leave-one-out
// cross-validation, chooseInterpolation below): each coefficient function over the sphere of
// directions is fitted by a Gaussian radial basis function with a ridge (kernel ridge
// regression, kernel exp(-|d - x|^2 / (2 width^2)) on unit vectors) on top of an unpenalised
// low-order HSH trend (trendTerms = 1, 4, 9 or 16 terms; width 0: the trend alone, a per-pixel
// least-squares HSH fit). The fit is linear in the samples, so a direction still gets one weight
// per sample (every sample, signed; they sum to 1 because the trend holds the constant), and a
// light change costs N kernel values and an N x N plus an N x T product. Within a third of the
// distance to its nearest neighbour a sample direction blends toward that sample alone (weight 1 at
// the sample itself), so the captured directions are reproduced exactly. A direction outside the
// captured cone (outside the triangulation's hull in the stereographic projection, or beyond the
// grid's theta range) is taken at most the samples' median spacing (at most 0.35 rad) beyond the
// hull, and its weights blend from the kernel's at the hull to the piecewise ones (the nearest
// point of the hull) at that margin, with a bounded gain: no blow-up, no black frame.
#pragma once

#include "relume/light_grid.h"

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

namespace relume {

// How a bundle interpolates between its light samples (the INTP chunk, core/BUNDLE_FORMAT.md).
// Default (no chunk): Piecewise, bilinear on a grid and barycentric otherwise.
struct InterpolationParams {
    enum class Kind : uint8_t { Piecewise = 0, Kernel = 1 };
    Kind kind = Kind::Piecewise;
    int trendTerms = 9; // HSH terms of the trend: 1, 4, 9 or 16
    double width = 0;   // kernel width (chord distance on the unit sphere); 0: the trend alone
    double lambda = 0;  // ridge, relative to the kernel's diagonal (1)
    // The blend with the piecewise interpolation, where each is better: per sample the kernel's
    // share (0..255 for 0..1; empty: the kernel alone). A direction takes the share the piecewise
    // interpolation gives it from the samples' shares, w = t w_kernel + (1 - t) w_piecewise.
    std::vector<uint8_t> blend;
    // Informative: leave-one-out mean squared error per sample (coefficient units, summed over a
    // sample's coefficients) of the piecewise and of the kernel interpolation.
    double looPiecewise = 0, looKernel = 0;
};

// Kernel mode is offered for 8..kMaxKernelSamples samples. The cross-validation costs ~N^3 per
// (width, ridge) pair: one Cholesky factorisation, the inverse and its product with the Gram
// matrix, every trend size then a rank-T update (N^2 T); about 15 pairs above 150 samples.
constexpr int kMaxKernelSamples = 1000;

struct SampleWeight {
    int sample = 0;
    double weight = 0.0;
};

class DirectionInterpolator {
public:
    DirectionInterpolator() = default;
    DirectionInterpolator(const std::vector<Eigen::Vector3d>& dirs, const LightGrid& grid,
                          const InterpolationParams& params = {});

    // Piecewise: weights are >= 0 and sum to 1; at most 4 entries (grid) or 3 (scattered).
    // Kernel: signed weights summing to 1 (to rounding), up to one per sample.
    std::vector<SampleWeight> weights(const Eigen::Vector3d& dir) const;

    bool isGrid() const { return grid_.isGrid; }
    // Whether the kernel mode is in use (asked for, and the set has enough distinct samples).
    bool isKernel() const { return kernel_; }
    const std::vector<Eigen::Vector3i>& triangles() const { return triangles_; }

private:
    friend struct PiecewiseLooAccess; // direction_interpolator.cpp: LOO on a local patch
    // Scattered, with the projection frame given (that of a larger set the samples belong to).
    DirectionInterpolator(const std::vector<Eigen::Vector3d>& dirs, const Eigen::Matrix3d& frame);

    std::vector<Eigen::Vector3d> dirs_;
    LightGrid grid_;
    // scattered only
    std::vector<Eigen::Vector2d> projected_;
    std::vector<Eigen::Vector3i> triangles_;
    Eigen::Matrix3d frame_ = Eigen::Matrix3d::Identity();
    std::vector<Eigen::Vector2i> hullEdges_; // triangulation boundary, for queries outside it
    std::vector<int> lineOrder_; // degenerate sets: distinct samples sorted along their line
    // kernel mode
    bool kernel_ = false;
    InterpolationParams params_;
    Eigen::MatrixXd kernelQ_;        // N x N: the RBF part's weights are Q k(d)
    Eigen::MatrixXd trendB_;         // T x N: the trend's weights are B^T h(d)
    std::vector<double> snapRadius_; // per sample, chord distance
    double margin_ = 0;              // radians the fit may extrapolate beyond the hull
    bool buildKernel();
    std::vector<SampleWeight> kernelWeights(const Eigen::Vector3d& dir) const;
    Eigen::Vector3d clampToHull(const Eigen::Vector3d& dir) const;

    Eigen::Vector2d project(const Eigen::Vector3d& dir) const;
    void buildScattered();
    void triangulate(); // buildScattered after the frame
    std::vector<SampleWeight> gridWeights(const Eigen::Vector3d& dir) const;
    std::vector<SampleWeight> scatteredWeights(const Eigen::Vector3d& dir) const;
};

struct Model;

// Chooses the interpolation of a set of directions by leave-one-out cross-validation: the
// piecewise interpolation (bilinear or barycentric, each sample predicted from the others)
// against kernel ridge regression over a grid of widths, ridges and trend sizes (closed-form
// LOO, residual_i = (Q y)_i / Q_ii). `gram` is Y Y^T for the N x P matrix Y of the values to
// interpolate (one row per sample): the error of a prediction is measured in its squared norm.
// Per sample it also finds the share of the kernel that minimises that sample's LOO error and
// scores the blend honestly (each sample's share interpolated from the others' shares).
// Returns Kernel (blended or not) when its LOO error is lower, with the figures filled in.
// threads <= 0: every hardware thread (the (width, ridge) pairs of a sweep run side by side;
// the result does not depend on the count).
InterpolationParams chooseInterpolation(const std::vector<Eigen::Vector3d>& dirs,
                                        const LightGrid& grid, const Eigen::MatrixXd& gram,
                                        int threads = 0);
// The same over a model's relighting coefficients (each sample's coefficient vector; the
// eigenvectors are unit vectors, so its squared error is the image's).
InterpolationParams chooseInterpolation(const Model& model, int threads = 0);
// The leave-one-out mean squared error of one setting (kernel kind; width 0: trend only), and
// of the piecewise interpolation; for tests and reports.
double leaveOneOutError(const std::vector<Eigen::Vector3d>& dirs, const LightGrid& grid,
                        const Eigen::MatrixXd& gram, const InterpolationParams& params);

} // namespace relume
