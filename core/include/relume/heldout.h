// Held-out evaluation: how well a bundle relights at directions no photograph of it was taken
// from. Every n-th light is left out, the rest are encoded, the bundle is relit at the
// held-out directions and compared with the held-out photographs (PSNR on the 8-bit images, as
// metrics.h measures), next to per-pixel least-squares fits of the same kept lights,
// uncompressed: PTM (6 terms) and HSH (9 and 16 terms).
#pragma once

#include "relume/dataset.h"
#include "relume/direction_interpolator.h"
#include "relume/encoder.h"
#include "relume/light_basis.h"
#include "relume/progress.h"
#include "relume/status.h"

#include <Eigen/Core>
#include <algorithm>
#include <string>
#include <vector>

namespace relume {

// The images `keep` (indices into data, in that order) as a data set of their own.
DataSet subsetDataSet(const DataSet& data, const std::vector<int>& keep);

// The per-pixel least-squares fit of a basis over the lights `kept`, evaluated at `queries`,
// as weights on the kept images: prediction(query q) = sum_k W(q, k) image_k, the same matrix
// for every pixel and channel. queries x kept.
Eigen::MatrixXd basisFitWeights(BasisKind kind, int order, const std::vector<Eigen::Vector3d>& kept,
                                const std::vector<Eigen::Vector3d>& queries);

struct HoldoutSettings {
    int every = 6; // images 0, n, 2n, ... are held out (n >= 2)
    EncodeSettings encode;
};

// PSNR (dB) of one prediction method.
struct HoldoutScores {
    double relume = 0;    // the bundle with its own interpolation (the INTP chunk's choice)
    double piecewise = 0; // the same bundle, bilinear or barycentric interpolation
    double ptm = 0;       // 6-term PTM, per-pixel least squares, uncompressed
    double hsh9 = 0;      // HSH, 9 terms
    double hsh16 = 0;     // HSH, 16 terms (0 when fewer than 24 lights are kept)
    double bestFit() const { return std::max({ptm, hsh9, hsh16}); }
};

struct HoldoutImage {
    std::string name;
    Eigen::Vector3d dir{0, 0, 1};
    HoldoutScores psnr;
};

struct HoldoutResult {
    int kept = 0, heldOut = 0;
    HoldoutScores psnr; // over all held-out images (mean squared error pooled)
    std::vector<HoldoutImage> images;
    // The fits are made both on the stored 8-bit values (as RTI tools fit) and on linear
    // radiance; each basis reports the better of the two, named here per basis.
    std::string ptmDomain, hsh9Domain, hsh16Domain;
    HoldoutScores linearFits, storedFits; // both, for the record (relume fields unused)
    double capturedRelume = 0;    // the bundle relit at the kept lights through its interpolation
    double capturedPiecewise = 0; // the same through the piecewise interpolation
    InterpolationParams interpolation;
    uint64_t bundleBytes = 0;
    double encodeSeconds = 0, seconds = 0;
};

Result<HoldoutResult> evaluateHoldout(const DataSet& data, const HoldoutSettings& settings,
                                      const ProgressFn& progress = {});

} // namespace relume
