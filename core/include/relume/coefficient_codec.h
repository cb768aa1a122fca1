// Coding of the relighting coefficients: source j = column j of every block's A (all samples,
// all blocks), bit allocation over the sources (alpha = 4.5), a uniform quantiser with
// step^2 = max^2 / 2^(2R) per source, adaptive arithmetic coding.
#pragma once

#include "relume/byte_io.h"
#include "relume/status.h"

#include <vector>

namespace relume {

struct CoefficientStats {
    std::vector<double> rates; // per source (0: not sent)
    std::vector<size_t> bytes; // per source
    double mse = 0;            // mean squared quantisation error over all coefficients
};

// coeff is laid out as Model::coeff: [(sample * sources + source) * blocks + block].
// reconstructed (optional) receives the dequantised table, same layout.
Status encodeCoefficients(const std::vector<float>& coeff, int samples, int sources, int blocks,
                          double rate, int threads, ByteWriter& out,
                          std::vector<float>* reconstructed, CoefficientStats* stats);
Status decodeCoefficients(ByteReader& in, int samples, int sources, int blocks, int threads,
                          std::vector<float>& coeff);

} // namespace relume
