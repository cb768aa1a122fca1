// Separable orthonormal 8x8 DCT-II: out = C * in * C^T with C[k][n] = c_k cos((2n+1) k pi / 16),
// c_0 = sqrt(1/8), c_k = sqrt(2/8). Products accumulate in double.
#include "relume/dct.h"

#include <array>
#include <cmath>
#include <numbers>

namespace relume {

namespace {

struct CosineTable {
    std::array<double, 64> c{}; // c[k * 8 + n]
    CosineTable() {
        for (int k = 0; k < 8; ++k) {
            const double scale = k == 0 ? std::sqrt(1.0 / 8.0) : std::sqrt(2.0 / 8.0);
            for (int n = 0; n < 8; ++n)
                c[size_t(k * 8 + n)] = scale * std::cos((2 * n + 1) * k * std::numbers::pi / 16.0);
        }
    }
};

const CosineTable& table() {
    static const CosineTable t;
    return t;
}

} // namespace

void forwardDct8x8(const float in[64], float out[64]) {
    const auto& c = table().c;
    double tmp[64]; // rows transformed: tmp[y * 8 + k]
    for (int y = 0; y < 8; ++y)
        for (int k = 0; k < 8; ++k) {
            double s = 0;
            for (int n = 0; n < 8; ++n)
                s += c[size_t(k * 8 + n)] * in[y * 8 + n];
            tmp[y * 8 + k] = s;
        }
    for (int v = 0; v < 8; ++v)
        for (int k = 0; k < 8; ++k) {
            double s = 0;
            for (int y = 0; y < 8; ++y)
                s += c[size_t(v * 8 + y)] * tmp[y * 8 + k];
            out[v * 8 + k] = float(s);
        }
}

void inverseDct8x8(const float in[64], float out[64]) {
    const auto& c = table().c;
    double tmp[64]; // columns inverted: tmp[y * 8 + k]
    for (int y = 0; y < 8; ++y)
        for (int k = 0; k < 8; ++k) {
            double s = 0;
            for (int v = 0; v < 8; ++v)
                s += c[size_t(v * 8 + y)] * in[v * 8 + k];
            tmp[y * 8 + k] = s;
        }
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
            double s = 0;
            for (int k = 0; k < 8; ++k)
                s += c[size_t(k * 8 + x)] * tmp[y * 8 + k];
            out[y * 8 + x] = float(s);
        }
}

} // namespace relume
