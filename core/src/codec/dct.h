// Orthonormal 8x8 DCT-II and its inverse, row-major 64 values.
#pragma once

namespace relume {

void forwardDct8x8(const float in[64], float out[64]);
void inverseDct8x8(const float in[64], float out[64]);

namespace detail {
// The forms without AVX2 (what forwardDct8x8 and inverseDct8x8 run on a CPU without it), for
// the tests that hold both to the plain matrix form's bits.
void forwardDct8x8Portable(const float in[64], float out[64]);
void inverseDct8x8Portable(const float in[64], float out[64]);
} // namespace detail

} // namespace relume
