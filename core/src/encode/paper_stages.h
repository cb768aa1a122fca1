// Profile Paper's stream coders: the stages EncoderSession::encode runs for the mean image, the
// eigenimages and the relighting coefficients, each over the blocks the rank map keeps. The
// bench's stage sweeps call them too, so a sweep point is the encoder's own stream.
#pragma once

#include "codec/coefficient_codec.h"
#include "codec/masked_layout.h"
#include "codec/plane_codec.h"
#include "relume/model.h"
#include "relume/status.h"
#include "util/serial_progress.h"

#include <cstdint>
#include <vector>

namespace relume::detail {

struct CodedPlanes {
    std::vector<std::vector<uint8_t>> payloads;
    std::vector<PlaneStats> stats;
    std::vector<std::vector<double>> bits; // per plane, per 8x8 block
    std::vector<float> reconstructed;      // all planes, when asked for
};

struct CodedCoefficients {
    std::vector<uint8_t> payload;     // the COEF chunk: one part per component
    CoefficientStats stats;           // rates and bytes per component, the mean squared error
    std::vector<float> reconstructed; // Model::coeff layout, when asked for
};

// The rate of each plane of a plane stream (mean image, eigenimages) coded at `streamRate`:
// plane i is channel i % 3 (channelRate, bundle.h).
std::vector<double> planeRates(double streamRate, int planes);

// `count` planes whose every tile is coded (the mean image; an unquantised model's eigenimages).
std::vector<PackedPlane> wholePlanes(const BlockLayout& L, int count);

// Codes `count` planes; plane i is coded over layouts[i] (the tiles its component keeps) at
// rates[i]. bits and reconstructed are mapped back to the full plane. Progress goes to `rep`
// under `stage`, from f0 to f1.
Result<CodedPlanes> codePlanes(const BlockLayout& L, const std::vector<float>& planes, int count,
                               const std::vector<PackedPlane>& layouts,
                               const std::vector<double>& rates, bool keepReconstruction,
                               int threads, SerialProgress& rep, const char* stage, double f0,
                               double f1);

// The coefficients, one part per component over the blocks that keep it (ranks: the RANK
// chunk). `rate` (R_A) is allocated among the components by the variances of the values sent.
Result<CodedCoefficients> codeCoefficients(const Model& h, const std::vector<uint8_t>& ranks,
                                           const std::vector<float>& coeff, double rate,
                                           int threads, bool keepReconstruction);

} // namespace relume::detail
