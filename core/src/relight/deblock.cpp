#include "relume/deblock.h"

#include <algorithm>
#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>
#define RELUME_DEBLOCK_SSE2 1
#endif
#if defined(RELUME_DEBLOCK_SSE2) && (defined(__x86_64__) || defined(__i386__)) &&                  \
    (defined(__GNUC__) || defined(__clang__))
// The same loops built for AVX2 as well (VEX-encoded: next to the relighting engine's AVX2
// kernels, legacy SSE code pays for the switch between the two), picked at run time.
#define RELUME_DEBLOCK_VEX 1
#endif

namespace relume {

namespace {

#define RELUME_INLINE inline __attribute__((always_inline))

// The move of p0 (q0 moves by minus it); 0 where the edge is left alone.
RELUME_INLINE float edgeDelta(float p1, float p0, float q0, float q1, const DeblockParams& p) {
    const float d = q0 - p0;
    if (!(std::fabs(d) < p.threshold && std::fabs(p1 - p0) < p.flat && std::fabs(q1 - q0) < p.flat))
        return 0.0f;
    return std::clamp(p.strength * (1.0f / 16.0f) * (9.0f * d - 3.0f * (q1 - p1)), -p.clip, p.clip);
}

RELUME_INLINE void edgeScalar(float* q, ptrdiff_t across, int from, int n, int qSide,
                              const DeblockParams& p) {
    float* ps = q - across;
    const float* p1s = q - 2 * across;
    const float* q1s = qSide > 1 ? q + across : q; // no q1: it reads as q0
    for (int i = from; i < n; ++i) {
        const float d = edgeDelta(p1s[i], ps[i], q[i], q1s[i], p);
        ps[i] += d;
        q[i] -= d;
    }
}

#ifdef RELUME_DEBLOCK_SSE2
struct Sse {
    __m128 threshold, flat, clip, negClip, k, nine, three, absMask;
    RELUME_INLINE explicit Sse(const DeblockParams& p)
        : threshold(_mm_set1_ps(p.threshold)), flat(_mm_set1_ps(p.flat)), clip(_mm_set1_ps(p.clip)),
          negClip(_mm_set1_ps(-p.clip)), k(_mm_set1_ps(p.strength * (1.0f / 16.0f))),
          nine(_mm_set1_ps(9.0f)), three(_mm_set1_ps(3.0f)),
          absMask(_mm_castsi128_ps(_mm_set1_epi32(0x7fffffff))) {}

    // edgeDelta on four lanes (NaN anywhere: 0, as the scalar comparisons give).
    RELUME_INLINE __m128 delta(__m128 p1, __m128 p0, __m128 q0, __m128 q1) const {
        const __m128 d = _mm_sub_ps(q0, p0);
        __m128 on = _mm_cmplt_ps(_mm_and_ps(d, absMask), threshold);
        on = _mm_and_ps(on, _mm_cmplt_ps(_mm_and_ps(_mm_sub_ps(p1, p0), absMask), flat));
        on = _mm_and_ps(on, _mm_cmplt_ps(_mm_and_ps(_mm_sub_ps(q1, q0), absMask), flat));
        __m128 v =
            _mm_mul_ps(k, _mm_sub_ps(_mm_mul_ps(nine, d), _mm_mul_ps(three, _mm_sub_ps(q1, p1))));
        v = _mm_max_ps(_mm_min_ps(v, clip), negClip);
        return _mm_and_ps(on, v);
    }
};

// Four values at a time, the rest one by one.
RELUME_INLINE void edgeVector(float* q, ptrdiff_t across, int n, int qSide,
                              const DeblockParams& p) {
    float* ps = q - across;
    const float* p1s = q - 2 * across;
    const float* q1s = qSide > 1 ? q + across : q;
    const Sse v(p);
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        const __m128 p0 = _mm_loadu_ps(ps + i), q0 = _mm_loadu_ps(q + i);
        const __m128 d = v.delta(_mm_loadu_ps(p1s + i), p0, q0, _mm_loadu_ps(q1s + i));
        _mm_storeu_ps(ps + i, _mm_add_ps(p0, d));
        _mm_storeu_ps(q + i, _mm_sub_ps(q0, d));
    }
    edgeScalar(q, across, i, n, qSide, p);
}

// An RGB pixel's three channels in the low lanes; the fourth (the next pixel's first channel)
// is masked out and stored back as it was read. Needs pixel x + 2.
RELUME_INLINE void columnVector(float* rows, size_t stride, int count, int x,
                                const DeblockParams& p) {
    const Sse v(p);
    const __m128 lanes = _mm_castsi128_ps(_mm_set_epi32(0, -1, -1, -1));
    for (int r = 0; r < count; ++r) {
        float* q = rows + r * stride + ptrdiff_t(x) * 3;
        const __m128 p0 = _mm_loadu_ps(q - 3), q0 = _mm_loadu_ps(q);
        const __m128 d =
            _mm_and_ps(lanes, v.delta(_mm_loadu_ps(q - 6), p0, q0, _mm_loadu_ps(q + 3)));
        _mm_storeu_ps(q - 3, _mm_add_ps(p0, d));
        _mm_storeu_ps(q, _mm_sub_ps(q0, d));
    }
}

void edgeSse2(float* q, ptrdiff_t across, int n, int qSide, const DeblockParams& p) {
    edgeVector(q, across, n, qSide, p);
}
void columnSse2(float* rows, size_t stride, int count, int x, const DeblockParams& p) {
    columnVector(rows, stride, count, x, p);
}
#endif

#ifdef RELUME_DEBLOCK_VEX
__attribute__((target("avx2"))) void edgeVex(float* q, ptrdiff_t across, int n, int qSide,
                                             const DeblockParams& p) {
    edgeVector(q, across, n, qSide, p);
}
__attribute__((target("avx2"))) void columnVex(float* rows, size_t stride, int count, int x,
                                               const DeblockParams& p) {
    columnVector(rows, stride, count, x, p);
}
bool useVex() {
    static const bool yes = __builtin_cpu_supports("avx2");
    return yes;
}
#endif

} // namespace

DeblockParams deblockParams(const Model& m) {
    DeblockParams p;
    p.block = m.layout.block;
    if (!m.deblock || !(m.codedStep > 0) || m.domain == CodedDomain::Linear)
        return p;
    p.threshold = kDeblockThreshold * m.codedStep;
    p.flat = kDeblockFlat * m.codedStep;
    p.clip = kDeblockClip * m.codedStep;
    p.strength = kDeblockStrength;
    return p;
}

void deblockEdge(float* q, ptrdiff_t across, int n, int qSide, const DeblockParams& p) {
#ifdef RELUME_DEBLOCK_VEX
    if (useVex())
        return edgeVex(q, across, n, qSide, p);
#endif
#ifdef RELUME_DEBLOCK_SSE2
    edgeSse2(q, across, n, qSide, p);
#else
    edgeScalar(q, across, 0, n, qSide, p);
#endif
}

void deblockColumn(float* rows, size_t stride, int count, int x, int width, int channels,
                   const DeblockParams& p) {
    if (!p.active() || x <= 0 || x >= width)
        return;
#ifdef RELUME_DEBLOCK_SSE2
    if (channels == 3 && x + 2 < width) {
#ifdef RELUME_DEBLOCK_VEX
        if (useVex())
            return columnVex(rows, stride, count, x, p);
#endif
        return columnSse2(rows, stride, count, x, p);
    }
#endif
    for (int r = 0; r < count; ++r)
        deblockEdge(rows + r * stride + ptrdiff_t(x) * channels, channels, channels,
                    std::min(2, width - x), p);
}

void deblockRow(float* row, int width, int channels, const DeblockParams& p) {
    for (int x = p.block; x < width && p.block > 0; x += p.block)
        deblockColumn(row, 0, 1, x, width, channels, p);
}

void deblockImage(ImageF& img, const DeblockParams& p) {
    if (!p.active() || img.empty())
        return;
    const int w = img.width, h = img.height, ch = img.channels, b = p.block;
    const ptrdiff_t row = ptrdiff_t(w) * ch;
    float* data = img.data.data();
    for (int y = 0; y < h; ++y) // vertical edges, row by row
        deblockRow(data + y * row, w, ch, p);
    for (int y = b; y < h; y += b) // horizontal edges, over that
        deblockEdge(data + y * row, row, int(row), std::min(2, h - y), p);
}

} // namespace relume
