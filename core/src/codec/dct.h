// Orthonormal 8x8 DCT-II and its inverse, row-major 64 values.
#pragma once

namespace relume {

void forwardDct8x8(const float in[64], float out[64]);
void inverseDct8x8(const float in[64], float out[64]);

} // namespace relume
