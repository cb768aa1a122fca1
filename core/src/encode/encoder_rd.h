// Profile Rd's streams: one quality knob, every quantiser step weighted by how much an error in
// that value shows in the images, ranks chosen per block at the quantisers' slope.
//
// Per block the PCA gives X - 1 m^T = A B with A = U S (coefficients) and B = V^T (unit
// eigenvectors), so
//   - an error in coefficient column j costs ||dA_j||^2 (||B_j|| = 1): step D for every one;
//   - an error in eigenvector row j costs s_j^2 ||dB_j||^2: step D / s^_j, where s^_j^2 is the
//     energy of the decoded coefficients (the decoder computes it: no side information);
//   - an error in the mean shows in all N images: step D / sqrt(N).
// Each channel's step is further divided by the square root of its weight in the RGB error
// (Y, Cr and Cb errors land in R, G, B with different gains). D = sqrt(12) 10^(-quality / 20).
#pragma once

#include "bundle/stream_method.h"
#include "codec/rd_codec.h"
#include "pca/block_decomposition.h"
#include "relume/bundle.h"
#include "relume/encoder.h"
#include "relume/model.h"

#include <functional>
#include <span>
#include <vector>

namespace relume::detail {

// Block modes (the optional MODE chunk, one byte per block; absent: every block kBlockPca).
// kBlockPca: the block's own PCA. kBlockSamples: the block keeps its m samples themselves as its
// components (coefficients the identity, not coded; no mean; rank m), where that costs less at
// the quantisers' slope, e.g. sharp detail that differs from light to light.
constexpr uint8_t kBlockPca = 0, kBlockSamples = 1;

struct RdStreams {
    int k = 0;                               // components of the model written (>= m with samples)
    std::vector<uint8_t> ranks;              // [group * blocks + block]
    std::vector<uint8_t> modes;              // per block; empty: every block kBlockPca
    std::vector<uint8_t> mean, eigen, coeff; // chunk payloads (writeParts)
    std::vector<uint8_t> lightBasis;         // LBAS payload; empty: coefficients predicted
    int coefficientCoder = 1;                // of predicted coefficients (LightPath::coder)
    double meanPlaneMse = 0, eigenPlaneMse = 0, coeffMse = 0;
    std::vector<double> tileBytes;
    int passes = 0;
};

// The base step of a quality.
double rdBaseStep(double quality);
// The slope every rd decision is made at: squared error (per value, in [0, 1] units of the coded
// domain, summed) per bit.
double rdLambda(double quality);

// Codes the decomposition (A = U sqrt(S), B = sqrt(S) V^T as decomposeBlocks gives them).
// samples (optional): the data set's planes, for the choice of sample blocks (adaptive ranks,
// m <= 255). progress(f) with f in [0, 1]; false cancels (the result is a Cancelled status).
Result<RdStreams> encodeRdStreams(const Model& h, const Decomposition& dec, const EncodeSettings& s,
                                  const std::vector<Eigen::Vector3d>& pathDirections,
                                  const SamplePlanes* samples,
                                  const std::function<bool(double)>& progress);

// Decodes the three chunks into m (whose header, ranks and quality are read already); modes:
// the MODE chunk's payload, lightBasis the LBAS chunk's (each empty when the bundle has none);
// eigenCoder 1: one EIGN part per plane (methods 1-3), 2: one plane set per channel (methods 4-6),
// 3: plane sets with plane coder 3 (methods 7-11); coefficientCoder the COEF streams' coder
// (LightPath::coder: 2 for methods 10-11).
Status decodeRdStreams(Model& m, double quality, std::span<const uint8_t> mean,
                       std::span<const uint8_t> eigen, std::span<const uint8_t> coeff,
                       std::span<const uint8_t> modes, std::span<const uint8_t> lightBasis,
                       int eigenCoder, int threads, int coefficientCoder = 1);

// The META method of rd streams the encoder writes: 7 (no MODE, no LBAS), 8 (MODE) or 9 (LBAS,
// MODE where a block keeps its samples): methods 1-3 with the eigenimages as plane sets of plane
// coder 3; 10 or 11 for 7 or 8 with the coefficients' coder 2.
inline int rdMethod(const RdStreams& s) {
    if (!s.lightBasis.empty())
        return kMethodRdSets3LightBasis;
    if (s.coefficientCoder == 2)
        return s.modes.empty() ? kMethodRdSets3Coef2 : kMethodRdSets3Coef2Modes;
    return s.modes.empty() ? kMethodRdSets3 : kMethodRdSets3Modes;
}

} // namespace relume::detail
