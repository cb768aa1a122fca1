// Coding of the relighting coefficients: source j = column j of every block's A (all samples,
// all blocks), bit allocation over the sources (alpha = 4.5), a uniform quantiser with
// step^2 = max^2 / 2^(2R) per source, adaptive arithmetic coding.
#pragma once

#include "relume/status.h"
#include "util/byte_io.h"

#include <cstddef>
#include <span>
#include <vector>

namespace relume {

struct CoefficientStats {
    std::vector<double> rates; // per source (0: not sent)
    std::vector<size_t> bytes; // per source
    double mse = 0;            // mean squared quantisation error over all coefficients
};

// coeff is laid out as Model::coeff: [(sample * sources + source) * blocks + block].
// reconstructed (optional) receives the dequantised table, same layout.
// rowLength: when the samples are the rows of a light grid in order (sample s at row
// s / rowLength, column s % rowLength; e.g. LightGrid::q() when sampleAt is the identity), the
// entropy coder may predict each value from its neighbours in both directions; 0 = the samples'
// order is all that is known (prediction from the previous sample only). It never changes the
// quantised values, only their cost.
Status encodeCoefficients(const std::vector<float>& coeff, int samples, int sources, int blocks,
                          double rate, int threads, ByteWriter& out,
                          std::vector<float>* reconstructed, CoefficientStats* stats,
                          int rowLength = 0);
Status decodeCoefficients(ByteReader& in, int samples, int sources, int blocks, int threads,
                          std::vector<float>& coeff);
// Decodes a table of one source (sources = 1, blocks = offsets.size()) straight into a larger
// array: the value of sample s and block b goes to out[s * sampleStride + offsets[b]]. Same
// stream and checks as decodeCoefficients; nothing else in out is written. On error, out may
// hold part of the table.
Status decodeCoefficientsInto(ByteReader& in, int samples, std::span<const size_t> offsets,
                              size_t sampleStride, float* out);

} // namespace relume
