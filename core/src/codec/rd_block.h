// The rd plane coder's per-block arithmetic before the models (rd_codec.cpp): the values of an
// 8x8 block in steps and their dead-zone indices, two values at a time with SSE2 where the
// compiler has it (every x86-64), else one at a time. Both forms give the same bits: the same
// IEEE operations on each value (|v| / step; min, + 0.5, - offset, and floor as a truncation
// where the result is >= 1). Private to the codec; tests/core/test_rd_block.cpp holds them to
// the plain forms.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace relume::detail {

// Indices beyond this are clamped: far above anything a finite plane at a sane step gives.
inline constexpr double kRdMaxIndex = double(1u << 28);

// Dead-zone rounding of a = |x| / step: floor(v) for v = min(a, 2^28) + 0.5 - offset where v >= 1,
// else 0 (also for NaN). For such v (at most 2^28 + 0.5) floor is the truncation.
inline uint32_t rdQuantiseMagnitude(double a, double offset) {
    const double v = std::min(a, kRdMaxIndex) + 0.5 - offset;
    return v >= 1.0 ? uint32_t(int32_t(v)) : 0u;
}

// a[z] = |v[z]| / step and neg[z] = v[z] < 0 for the 64 values; false where some a[z] is not
// finite (a[] and neg[] are written in full either way).
inline bool rdScaleBlockPlain(const double* v, double step, double* a, bool* neg) {
    bool finite = true;
    for (int z = 0; z < 64; ++z) {
        a[z] = std::abs(v[z]) / step;
        neg[z] = v[z] < 0;
        finite &= std::isfinite(a[z]);
    }
    return finite;
}

// idx[z] = +-rdQuantiseMagnitude(a[z], z == 0 ? dcOffset : acOffset), negative where v[z] < 0.
inline void rdDeadZoneIndicesPlain(const double* v, const double* a, double dcOffset,
                                   double acOffset, int* idx) {
    for (int z = 0; z < 64; ++z) {
        const int m = int(rdQuantiseMagnitude(a[z], z == 0 ? dcOffset : acOffset));
        idx[z] = v[z] < 0 ? -m : m;
    }
}

#if defined(__SSE2__)

inline bool rdScaleBlock(const double* v, double step, double* a, bool* neg) {
    const __m128d signBit = _mm_set1_pd(-0.0), s = _mm_set1_pd(step),
                  largest = _mm_set1_pd(std::numeric_limits<double>::max()),
                  zero = _mm_setzero_pd();
    int finite = 3;
    for (int z = 0; z < 64; z += 2) {
        const __m128d x = _mm_loadu_pd(v + z);
        const __m128d q = _mm_div_pd(_mm_andnot_pd(signBit, x), s); // |x| / step
        _mm_storeu_pd(a + z, q);
        // q >= 0 or NaN: finite exactly where q <= the largest double.
        finite &= _mm_movemask_pd(_mm_cmple_pd(q, largest));
        const int n = _mm_movemask_pd(_mm_cmplt_pd(x, zero));
        neg[z] = n & 1;
        neg[z + 1] = (n >> 1) & 1;
    }
    return finite == 3;
}

inline void rdDeadZoneIndices(const double* v, const double* a, double dcOffset, double acOffset,
                              int* idx) {
    const __m128d top = _mm_set1_pd(kRdMaxIndex), half = _mm_set1_pd(0.5), one = _mm_set1_pd(1.0),
                  zero = _mm_setzero_pd(), ac = _mm_set1_pd(acOffset);
    for (int z = 0; z < 64; z += 2) {
        const __m128d offset = z == 0 ? _mm_set_pd(acOffset, dcOffset) : ac;
        // min(a, top): MINPD(top, a) is top < a ? top : a, as std::min(a, top).
        __m128d t = _mm_sub_pd(_mm_add_pd(_mm_min_pd(top, _mm_loadu_pd(a + z)), half), offset);
        t = _mm_and_pd(t, _mm_cmpge_pd(t, one)); // below 1 (or NaN): 0
        __m128i m = _mm_cvttpd_epi32(t);         // two int32 in the low half
        // The signs: the 64-bit masks of v < 0 as two 32-bit lanes; -m = (m ^ -1) - (-1).
        const __m128i n = _mm_shuffle_epi32(
            _mm_castpd_si128(_mm_cmplt_pd(_mm_loadu_pd(v + z), zero)), _MM_SHUFFLE(3, 3, 2, 0));
        m = _mm_sub_epi32(_mm_xor_si128(m, n), n);
        _mm_storel_epi64(reinterpret_cast<__m128i*>(idx + z), m);
    }
}

#else

inline bool rdScaleBlock(const double* v, double step, double* a, bool* neg) {
    return rdScaleBlockPlain(v, step, a, neg);
}
inline void rdDeadZoneIndices(const double* v, const double* a, double dcOffset, double acOffset,
                              int* idx) {
    rdDeadZoneIndicesPlain(v, a, dcOffset, acOffset, idx);
}

#endif

} // namespace relume::detail
