// The light transform of the rd coefficients (META method 3, LBAS chunk): one orthonormal basis
// over the m light samples, shared by every block and component, in which each block's
// coefficient column (its m values over the lights) is coded instead of being predicted along
// the light path. The encoder takes the principal directions of all coefficient columns (a KLT
// over the lights: shading varies alike from block to block, so a few modes hold most of the
// energy). The basis travels quantised and both sides orthonormalise the quantised columns the
// same way, so quantising it costs only compaction, never accuracy. Private to the codec;
// layout in CODED_STREAMS.md, "Rd light basis".
#pragma once

#include "relume/status.h"

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

namespace relume::detail {

// The most light samples the transform is offered for: it costs m^2 per coded column, and the
// basis m^2 values.
constexpr int kMaxTransformSamples = 400;

struct LightModes {
    Eigen::MatrixXd modes;  // m x m, column u = mode u, strongest first
    Eigen::VectorXd energy; // each mode's energy over the columns
    int columns = 0;        // how many columns were summed
};

// The principal modes of `columns` columns whose sum of outer products is `gram` (m x m).
LightModes principalLightModes(const Eigen::MatrixXd& gram, int columns);

// The LBAS payload of `modes`, each column quantised with a step from its energy against the
// coefficients' step `base`; `basis` receives the orthonormal basis the decoder will use.
std::vector<uint8_t> writeLightBasis(const LightModes& modes, double base, Eigen::MatrixXd& basis);
// Reads an LBAS payload for m samples into its orthonormal basis.
Status readLightBasis(std::span<const uint8_t> payload, int m, Eigen::MatrixXd& basis);

} // namespace relume::detail
