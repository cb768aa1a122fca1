// Separable orthonormal 8x8 DCT-II: out = C * in * C^T with C[k][n] = c_k cos((2n+1) k pi / 16),
// c_0 = sqrt(1/8), c_k = sqrt(2/8). Products accumulate in double.
#include "codec/dct.h"

#include <array>
#include <bit>
#include <cmath>
#include <numbers>

namespace relume {

namespace {

struct CosineTable {
    std::array<double, 64> c{};  // c[k * 8 + n]
    std::array<double, 64> ct{}; // transposed: ct[n * 8 + k] = c[k * 8 + n]
    CosineTable() {
        for (int k = 0; k < 8; ++k) {
            const double scale = k == 0 ? std::sqrt(1.0 / 8.0) : std::sqrt(2.0 / 8.0);
            for (int n = 0; n < 8; ++n)
                c[size_t(k * 8 + n)] = scale * std::cos((2 * n + 1) * k * std::numbers::pi / 16.0);
        }
        for (int k = 0; k < 8; ++k)
            for (int n = 0; n < 8; ++n)
                ct[size_t(n * 8 + k)] = c[size_t(k * 8 + n)];
    }
};

const CosineTable& table() {
    static const CosineTable t;
    return t;
}

[[gnu::always_inline]] inline void forwardBody(const float* in, float* out) {
    // The plain matrix form's products summed in its order (n, then y, ascending, from +0.0):
    // tmp[y][k] = sum_n c[k][n] in[y][n], out[v][k] = sum_y c[v][y] tmp[y][k]. Each output's
    // sum is the same; the loops run over the 8 outputs k at once (contiguous, so they
    // vectorise) instead of one output at a time.
    const auto& t = table();
    double tmp[64]; // rows transformed: tmp[y * 8 + k]
    for (int y = 0; y < 8; ++y) {
        double s[8] = {};
        for (int n = 0; n < 8; ++n) {
            const double x = in[y * 8 + n];
            const double* cn = &t.ct[size_t(n * 8)];
            for (int k = 0; k < 8; ++k)
                s[k] += cn[k] * x;
        }
        for (int k = 0; k < 8; ++k)
            tmp[y * 8 + k] = s[k];
    }
    for (int v = 0; v < 8; ++v) {
        double s[8] = {};
        for (int y = 0; y < 8; ++y) {
            const double cv = t.c[size_t(v * 8 + y)];
            const double* row = tmp + y * 8;
            for (int k = 0; k < 8; ++k)
                s[k] += cv * row[k];
        }
        for (int k = 0; k < 8; ++k)
            out[v * 8 + k] = float(s[k]);
    }
}

[[gnu::always_inline]] inline void inverseBody(const float* in, float* out) {
    // The same products, summed in the same order (v, then k, ascending, from +0.0) as the
    // plain matrix form: tmp[y][k] = sum_v c[v][y] in[v][k], out[y][x] = sum_k c[k][x] tmp[y][k].
    // Zero coefficients are skipped, which changes no bit: s + (+-0) == s for every s that can
    // occur (a sum started at +0.0 never becomes -0.0), so sparse blocks cost little and the
    // result is bit-identical to the dense form.
    const auto& c = table().c;
    double tmp[64] = {};  // columns inverted, transposed: tmp[k * 8 + y]
    unsigned columns = 0; // bit k: column k of the input has a nonzero coefficient
    for (int v = 0; v < 8; ++v) {
        const double* cv = &c[size_t(v * 8)];
        for (int k = 0; k < 8; ++k) {
            const float a = in[v * 8 + k];
            if (a == 0.0f)
                continue;
            columns |= 1u << k;
            const double x = a;
            double* t = tmp + k * 8;
            for (int y = 0; y < 8; ++y)
                t[y] += cv[y] * x;
        }
    }
    for (int y = 0; y < 8; ++y) {
        double s[8] = {};
        for (unsigned m = columns; m != 0; m &= m - 1) {
            const int k = std::countr_zero(m);
            const double t = tmp[k * 8 + y];
            const double* ck = &c[size_t(k * 8)];
            for (int x = 0; x < 8; ++x)
                s[x] += ck[x] * t;
        }
        for (int x = 0; x < 8; ++x)
            out[y * 8 + x] = float(s[x]);
    }
}

// With AVX2 (x86-64 from 2013 on) the same loops run 4 doubles wide: the same IEEE products
// and sums in the same order, so the same bits (no FMA: a fused multiply-add rounds once).
#if defined(__x86_64__) && defined(__GNUC__)
#define RELUME_DCT_AVX2 1
__attribute__((target("avx2"))) void forwardAvx2(const float* in, float* out) {
    forwardBody(in, out);
}
__attribute__((target("avx2"))) void inverseAvx2(const float* in, float* out) {
    inverseBody(in, out);
}
bool haveAvx2() {
    static const bool yes = __builtin_cpu_supports("avx2");
    return yes;
}
#endif

} // namespace

void forwardDct8x8(const float in[64], float out[64]) {
#ifdef RELUME_DCT_AVX2
    if (haveAvx2())
        return forwardAvx2(in, out);
#endif
    forwardBody(in, out);
}

void inverseDct8x8(const float in[64], float out[64]) {
#ifdef RELUME_DCT_AVX2
    if (haveAvx2())
        return inverseAvx2(in, out);
#endif
    inverseBody(in, out);
}

namespace detail {
void forwardDct8x8Portable(const float in[64], float out[64]) {
    forwardBody(in, out);
}
void inverseDct8x8Portable(const float in[64], float out[64]) {
    inverseBody(in, out);
}
} // namespace detail

} // namespace relume
