#include "relume/relight.h"

#include "relume/color.h"
#include "relume/deblock.h"
#include "relume/parallel.h"
#include "util/fresh_memory.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <sstream>
#include <type_traits>

#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define RELUME_RELIGHT_AVX2 1
#endif

namespace relume {

// Float buffers kept between frames (a fresh one costs its pages' zeroing every frame).
struct RelightScratch {
    std::mutex mutex;
    std::vector<std::vector<float>> idle;

    std::vector<float> take(size_t n) {
        std::vector<float> b;
        {
            std::lock_guard lock(mutex);
            if (!idle.empty()) {
                b = std::move(idle.back());
                idle.pop_back();
            }
        }
        if (b.size() < n)
            b.resize(n);
        return b;
    }
    void give(std::vector<float>&& b) {
        std::lock_guard lock(mutex);
        if (idle.size() < 16)
            idle.push_back(std::move(b));
    }
};

// A large array whose every value is written before it is read: not value-initialised (a
// vector zero-fills it first, on top of the kernel's zeroing of fresh pages), in fresh memory
// prepared for one populate (util/fresh_memory.h).
template <class T> class WrittenArray {
public:
    void allocate(size_t n) {
        data_.reset(n ? new T[n] : nullptr);
        size_ = n;
        detail::prepareFresh(data_.get(), n * sizeof(T));
    }
    void clear() {
        data_.reset();
        size_ = 0;
    }
    T* data() { return data_.get(); }
    const T* data() const { return data_.get(); }
    size_t size() const { return size_; }
    bool empty() const { return size_ == 0; }

private:
    std::unique_ptr<T[]> data_;
    size_t size_ = 0;
};

// The coefficients a light sum can need: those of the components within each block's rank (the
// others are zero, relume/model.h). With adaptive rank most of a sample's components x blocks
// coefficients lie beyond it (a real capture at the defaults: 4.4 of 32 components per block on
// average), and the kernel interpolation weighs every sample: combine sums only these, packed
// per sample, then places them.
struct ActiveCoefficients {
    size_t full = 0;           // components x blocks: one sample's coefficients
    bool valid = false;        // the model holds every sample's coefficients
    std::vector<uint32_t> at;  // where each packed entry sits in a sample's full vector
    std::vector<float> values; // [sample * at.size() + i]; empty: all are active (Model::coeff),
                               // or the lanes below hold them

    explicit ActiveCoefficients(const Model& m) {
        const int nc = m.components(), blocks = m.layout.count();
        full = size_t(nc) * size_t(std::max(blocks, 0));
        valid = m.coeff.size() >= full * size_t(std::max(m.count, 0));
        if (!valid || full > UINT32_MAX)
            return;
        for (int j = 0; j < nc; ++j) {
            const int group = m.k > 0 ? j / m.k : 0, order = m.k > 0 ? j % m.k : 0;
            for (int b = 0; b < blocks; ++b)
                if (order < m.rankOf(group, b))
                    at.push_back(uint32_t(size_t(j) * blocks + b));
        }
        const bool pack = at.size() * 4 <= full * 3; // else most are active: the model's array
        if (!pack)
            at.clear();
        packed_ = pack;
        // The kernel interpolation weighs every sample: a light's sum reads all of them, so they
        // are laid out for that read instead (one forward stream), straight from the model's
        // coefficients (no packed copy first).
        if (m.interpolation.kind == InterpolationParams::Kind::Kernel && m.count >= kLaneSamples) {
            buildLanes(m);
            return;
        }
        if (pack) {
            values.resize(at.size() * size_t(m.count));
            for (int s = 0; s < m.count; ++s) {
                const float* src = m.coeff.data() + size_t(s) * full;
                float* dst = values.data() + size_t(s) * at.size();
                for (size_t i = 0; i < at.size(); ++i)
                    dst[i] = src[at[i]];
            }
        }
    }
    // The lanes and their 16-bit form, chunk by chunk over the threads (a chunk is the kLane
    // entries of every sample: each is gathered, scaled and rounded by one thread, the same
    // values in any order).
    void buildLanes(const Model& m) {
        const size_t n = count();
        const size_t chunks = (n + kLane - 1) / kLane;
        samples = m.count;
        const size_t S = size_t(samples);
        lanes.allocate(chunks * S * kLane);
        // And as 16-bit integers, one scale per entry over its samples (half the bytes a light
        // change streams; setRelightCompact chooses per frame).
        laneScale.resize(chunks * kLane);
        lanes16.allocate(lanes.size());
        std::atomic<bool> finiteAll{true};
        const int jobs = int(std::min<size_t>(chunks, 256));
        parallelFor(jobs, 0, [&](int job, int) {
            const size_t c0 = chunks * size_t(job) / size_t(jobs);
            const size_t c1 = chunks * size_t(job + 1) / size_t(jobs);
            for (size_t c = c0; c < c1; ++c) {
                float* chunk = lanes.data() + c * S * kLane;
                const size_t i0 = c * kLane, live = std::min(kLane, n - i0);
                for (size_t s = 0; s < S; ++s) {
                    const float* src = m.coeff.data() + s * full;
                    float* dst = chunk + s * kLane;
                    for (size_t l = 0; l < live; ++l)
                        dst[l] = src[packed() ? at[i0 + l] : i0 + l];
                    for (size_t l = live; l < kLane; ++l)
                        dst[l] = 0.0f;
                }
                for (size_t l = 0; l < kLane; ++l) {
                    float largest = 0;
                    bool finite = true;
                    for (size_t s = 0; s < S; ++s) {
                        const float v = chunk[s * kLane + l];
                        finite = finite && std::isfinite(v);
                        largest = std::max(largest, std::abs(v));
                    }
                    if (!finite) {
                        finiteAll = false;
                        continue;
                    }
                    laneScale[c * kLane + l] = largest / 32767.0f;
                    const float inv = largest > 0 ? 32767.0f / largest : 0.0f;
                    int16_t* q = lanes16.data() + c * S * kLane;
                    for (size_t s = 0; s < S; ++s) {
                        const size_t i = s * kLane + l;
                        q[i] = int16_t(std::clamp(std::lrint(chunk[i] * inv), -32767L, 32767L));
                    }
                }
            }
        });
        if (!finiteAll) { // the floats keep them all (a NaN shows as it does)
            lanes16.clear();
            laneScale.clear();
        }
    }
    // Kernel models: the active entries in chunks of kLane, each chunk's values sample after
    // sample ([(chunk * samples + sample) * kLane + i % kLane]); empty otherwise.
    static constexpr size_t kLane = 8;
    static constexpr int kLaneSamples = 16;
    int samples = 0;
    WrittenArray<float> lanes;     // every value written by buildLanes
    WrittenArray<int16_t> lanes16; // the same as integers: value = q * laneScale[entry]
    std::vector<float> laneScale;  // [chunk * kLane + i % kLane]
    bool packed_ = false;
    bool packed() const { return packed_; }
    size_t count() const { return packed() ? at.size() : full; }
    const float* row(const Model& m, int sample) const {
        return packed() ? values.data() + size_t(sample) * at.size()
                        : m.coeff.data() + size_t(sample) * full;
    }
    // Sums of the active entries [a, b) (acc[0 .. b - a)) into dst, a full vector.
    void place(const double* acc, size_t a, size_t b, float* dst) const {
        for (size_t i = a; i < b; ++i)
            dst[packed() ? at[i] : i] = float(acc[i - a]);
    }
    void place(const double* acc, size_t a, size_t b, float* dst, double scale) const {
        for (size_t i = a; i < b; ++i)
            dst[packed() ? at[i] : i] = float(acc[i - a] * scale);
    }
};

// The eigenimages as the engine streams them: 16-bit integers with one scale per component and
// block (over its RGB values), value = q * scale, |error| <= scale / 2 = (the block's largest
// magnitude) / 65534. A frame reads half the bytes of the model's floats (the planes' traffic is
// what a frame costs); the scale goes into the terms' weights, so the kernels only widen the
// integers. Laid out in the order a frame reads them: block row by block row, and in a block row
// pixel row by pixel row, each block's kept components (those within its rank, in component
// order) one after the other, B * 3 values each (RGB interleaved). A block row is then one
// forward stream, and a component beyond a block's rank takes no memory (a model with k up to 64
// and 8 kept on average: an eighth of the planes).
// lrint(v) clamped to +-32767 as an int16, in a form the compiler vectorises: adding and
// subtracting 1.5 * 2^23 rounds a float below 2^22 in magnitude to the nearest integer, ties
// to even, as lrint does in the default rounding mode.
inline int16_t quantise16(float v) {
    v = std::min(32767.0f, std::max(-32767.0f, v));
    return int16_t((v + 12582912.0f) - 12582912.0f);
}

// A packed YCrCb tile (its Y, Cr and Cb planes of n values one after the other) to R, G and B
// planes, as yccToRgb takes each value (restrict: the compiler vectorises it).
inline void tileToRgb(const float* __restrict t, size_t n, float* __restrict r, float* __restrict g,
                      float* __restrict b) {
    for (size_t p = 0; p < n; ++p)
        yccToRgb(t[p], t[n + p], t[2 * n + p], r[p], g[p], b[p]);
}

struct CompactEigen {
    bool valid = false;
    int blocks = 0;
    // Every value is written below (each kept tile's rows cover its block row's stride), so the
    // array is not zero-filled first.
    WrittenArray<int16_t> values;
    std::vector<int64_t> at; // [comp * blocks + block]: its first row's values, -1 beyond the rank
    std::vector<size_t> rowStride; // [block row]: from one pixel row of its terms to the next
    std::vector<float> scale;      // [comp * blocks + block]

    explicit CompactEigen(const Model& m) {
        const BlockLayout& L = m.layout;
        const int nc = m.components();
        blocks = L.count();
        const size_t ps = m.planeSize();
        const bool fromPacked = !m.hasPlanes(); // the packed YCrCb tiles, taken to RGB here
        if (nc <= 0 || blocks <= 0 || (fromPacked && !m.packed()))
            return;
        const int B = L.block, pw = L.paddedWidth;
        const size_t n = size_t(B) * 3; // one pixel row of a block
        at.assign(size_t(nc) * blocks, -1);
        rowStride.assign(size_t(L.blocksY), 0);
        size_t total = 0;
        for (int by = 0; by < L.blocksY; ++by) {
            size_t kept = 0; // in this block row
            for (int bx = 0; bx < L.blocksX; ++bx) {
                const int b = by * L.blocksX + bx;
                for (int j = 0; j < nc; ++j) {
                    const int group = m.k > 0 ? j / m.k : 0, order = m.k > 0 ? j % m.k : 0;
                    if (order < m.rankOf(group, b))
                        at[size_t(j) * blocks + b] = int64_t(total + kept++ * n);
                }
            }
            rowStride[size_t(by)] = kept * n;
            total += kept * n * B;
        }
        values.allocate(total);
        scale.assign(size_t(nc) * blocks, 0.0f);
        std::atomic<bool> finite{true};
        parallelFor(blocks, 0, [&](int b, int) {
            const int by = b / L.blocksX, bx = b % L.blocksX;
            const size_t x0 = size_t(bx) * B * 3;
            const size_t tb = size_t(B) * B;
            std::vector<float> rgb; // a packed tile in RGB: the R, G and B planes (tb each)
            if (fromPacked)
                rgb.resize(3 * tb);
            // The largest magnitude: the largest of the values' bits without the sign (for
            // non-negative floats the bits order as the values do, infinity above every finite
            // value and NaN above infinity), an integer maximum the compiler vectorises.
            auto magnitudeBits = [](float v) { return std::bit_cast<uint32_t>(v) & 0x7fffffffu; };
            for (int j = 0; j < nc; ++j) {
                const int64_t first = at[size_t(j) * blocks + b];
                if (first < 0)
                    continue;
                // The block's RGB values: the full plane's, or the packed tile's taken to RGB
                // as Model::buildRgb takes the planes (the same values), plane by plane so that
                // the conversion vectorises.
                uint32_t largestBits = 0;
                const float* src = nullptr;
                if (fromPacked) {
                    const float* t = m.packedTile(j, b);
                    float* R = rgb.data();
                    float* G = R + tb;
                    float* Bl = G + tb;
                    tileToRgb(t, tb, R, G, Bl);
                    for (size_t i = 0; i < 3 * tb; ++i)
                        largestBits = std::max(largestBits, magnitudeBits(R[i]));
                } else {
                    src = m.eigenRgb.data() + size_t(j) * ps * 3 + size_t(by * B) * pw * 3 + x0;
                    for (int y = 0; y < B; ++y) {
                        const float* row = src + size_t(y) * pw * 3;
                        for (size_t i = 0; i < n; ++i)
                            largestBits = std::max(largestBits, magnitudeBits(row[i]));
                    }
                }
                if (largestBits >= 0x7f800000u) // an infinity or a NaN
                    finite = false;
                const float largest =
                    largestBits >= 0x7f800000u ? 0.0f : std::bit_cast<float>(largestBits);
                const float sc = largest > 0 ? largest / 32767.0f : 0.0f;
                const float inv = largest > 0 ? 32767.0f / largest : 0.0f;
                scale[size_t(j) * blocks + b] = sc;
                int16_t* out = values.data() + first;
                for (int y = 0; y < B; ++y, out += rowStride[size_t(by)]) {
                    if (fromPacked) {
                        const float* R = rgb.data() + size_t(y) * B;
                        for (int x = 0; x < B; ++x)
                            for (int c = 0; c < 3; ++c)
                                out[x * 3 + c] = quantise16(R[size_t(c) * tb + x] * inv);
                    } else {
                        const float* row = src + size_t(y) * pw * 3;
                        for (size_t i = 0; i < n; ++i)
                            out[i] = quantise16(row[i] * inv);
                    }
                }
            }
        });
        valid = finite; // a non-finite plane keeps the floats (their NaN shows as it does)
        if (!valid) {
            values.clear();
            scale.clear();
            at.clear();
        }
    }
    // Component j's values in block b, its first pixel row (row r at r * rowStride of the
    // block row); null beyond its rank.
    const int16_t* tile(int j, int b) const {
        const int64_t first = at[size_t(j) * blocks + b];
        return first < 0 ? nullptr : values.data() + first;
    }
    size_t strideOf(int blockRow) const { return rowStride[size_t(blockRow)]; }
    float scaleOf(int j, int b) const { return scale[size_t(j) * blocks + b]; }
};

namespace {

// --- coded domain -> linear: tables ----------------------------------------------------------
// Entry i holds value = domainToLinear(i / scale) and step = the next entry's value minus this
// one's, side by side (one 64-bit load per lookup: gathers are slower); between entries linear
// interpolation (an input at the top end gives the last entry exactly). Above `hi`: the last
// entry (sRGB, which clamps at 1) or the exact curve (Log).
struct CurveTable {
    CodedDomain domain = CodedDomain::Linear;
    Transfer transfer = Transfer::Linear;
    int size = 0;
    float hi = 0, scale = 0;
    bool exactAbove = false;
    bool srgb = false;          // the SIMD kernel evaluates it as a polynomial (kSrgbPoly)
    std::vector<float> entries; // [2 i]: value, [2 i + 1]: step

    CurveTable(CodedDomain d, Transfer t, int n, float top, bool exact)
        : domain(d), transfer(t), size(n), hi(top), scale(float(n - 1) / top), exactAbove(exact),
          srgb(d == CodedDomain::Stored && t == Transfer::SRGB), entries(size_t(2) * n, 0.0f) {
        for (int i = 0; i < n; ++i)
            entries[size_t(2) * i] = domainToLinear(d, t, float(double(i) * top / double(n - 1)));
        for (int i = 0; i + 1 < n; ++i)
            entries[size_t(2) * i + 1] = entries[size_t(2) * i + 2] - entries[size_t(2) * i];
    }

    float operator()(float v) const {
        if (!(v > 0.0f)) // a negative lobe (or NaN) is no light
            return 0.0f;
        if (exactAbove && v > hi)
            return domainToLinear(domain, transfer, v);
        const float x = std::min(v, hi) * scale;
        const int i = std::min(int(x), size - 2);
        const float* e = &entries[size_t(2) * i];
        return e[0] + (x - float(i)) * e[1];
    }
};

// Null: no table, the value itself (negative to 0).
const CurveTable* curveTable(CodedDomain domain, Transfer transfer) {
    if (domain == CodedDomain::Stored && transfer == Transfer::SRGB) {
        static const CurveTable srgb(CodedDomain::Stored, Transfer::SRGB, 4096, 1.0f, false);
        return &srgb;
    }
    if (domain == CodedDomain::Log) { // whatever the transfer
        static const CurveTable log(CodedDomain::Log, Transfer::Linear, 8192, 2.0f, true);
        return &log;
    }
    return nullptr;
}

float applyCurve(const CurveTable* t, float v) {
    if (t)
        return (*t)(v);
    return v > 0.0f ? v : 0.0f;
}

std::atomic<bool> gSimdAllowed{true};
std::atomic<bool> gCompactAllowed{true};
std::atomic<bool> gCompactCoefficientsAllowed{true};

// --- per-light frames ------------------------------------------------------------------------
// One row segment of one block (n values, RGB interleaved, starting on a pixel) for a group of
// G <= 8 lights: per light the mean times its weight plus each of the block's terms times the
// light's coefficient, clamped and taken to linear, times the light's RGB weight; added to
// `dst` (accumulate) or written there. Coded (the deblocking path): each light's values are
// only stored, in the coded domain, at coded + g * codedStride (curveSum takes them on).
constexpr int kGroup = 8;
constexpr int kPattern = 24; // lcm(3, 8): a light's RGB weights repeated

struct Segment {
    const float* mean;          // at the segment
    const float* const* planes; // the block's terms (component RGB planes, from their start)
    const int16_t* const* qplanes = nullptr; // or their 16-bit tiles (CompactEigen)
    int terms;
    size_t at;            // offset of the segment in every plane
    size_t qat = 0;       // and in every 16-bit term (CompactEigen::strideOf per pixel row)
    const float* weights; // weights[e * stride + g]: term e, light g of the group
    int stride;
    const float* meanWeight; // [g]
    const float* pattern;    // [g * kPattern + t]: the light's weight of channel t % 3
    const CurveTable* curve;
    int n;
    float* dst;
    bool accumulate;
    float* coded = nullptr;
    size_t codedStride = 0;
};

template <int G, bool Coded, bool Q> void segmentScalar(const Segment& s, int from) {
    for (int i = from; i < s.n; ++i) {
        float acc[G];
        const float mean = s.mean[i];
        for (int g = 0; g < G; ++g)
            acc[g] = s.meanWeight[g] * mean;
        for (int e = 0; e < s.terms; ++e) {
            const float ev =
                Q ? float(s.qplanes[e][s.qat + size_t(i)]) : s.planes[e][s.at + size_t(i)];
            const float* w = s.weights + size_t(e) * size_t(s.stride);
            for (int g = 0; g < G; ++g)
                acc[g] += w[g] * ev;
        }
        if constexpr (Coded) {
            for (int g = 0; g < G; ++g)
                s.coded[size_t(g) * s.codedStride + size_t(i)] = acc[g];
        } else {
            float sum = s.accumulate ? s.dst[i] : 0.0f;
            for (int g = 0; g < G; ++g)
                sum += applyCurve(s.curve, acc[g]) * s.pattern[g * kPattern + i % 3];
            s.dst[i] = sum;
        }
    }
}

// Coded values of G lights (light g's at coded + g * stride) taken to linear, times each
// light's RGB weight (pattern[g * kPattern + t]), summed into dst (n values from a pixel).
void curveSumScalar(const float* coded, size_t stride, int lights, const float* pattern,
                    const CurveTable* curve, int from, int n, float* dst, bool accumulate) {
    for (int i = from; i < n; ++i) {
        float sum = accumulate ? dst[i] : 0.0f;
        for (int g = 0; g < lights; ++g)
            sum += applyCurve(curve, coded[size_t(g) * stride + size_t(i)]) *
                   pattern[g * kPattern + i % 3];
        dst[i] = sum;
    }
}

#ifdef RELUME_RELIGHT_AVX2
bool cpuHasAvx2() {
    static const bool yes = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    return yes;
}

#define RELUME_AVX2 __attribute__((target("avx2,fma")))

// ((x + 0.055) / 1.055)^2.4 on (0.04045, 1], the sRGB curve above its linear foot, as a degree-8
// polynomial in x (least squares on Chebyshev nodes): within 7.7e-7 of the curve in float Horner
// evaluation (2.4e-4 of the value at the foot; a hundredth of an 8-bit level at most).
constexpr float kSrgbPoly[9] = {0.000855218968f, 0.0352814198f, 0.485476524f,
                                0.86286509f,     -0.869963408f, 0.959058046f,
                                -0.748934329f,   0.344726026f,  -0.0693649277f};

// Coded values to linear, eight at a time (as CurveTable::operator(), float rounding aside; the
// sRGB curve by kSrgbPoly instead of the table).
RELUME_AVX2 inline __attribute__((always_inline)) __m256 curveAvx2(const CurveTable* t,
                                                                   __m256 acc) {
    // max(v, 0) with v first: a NaN gives the second operand, 0.
    const __m256 v = _mm256_max_ps(acc, _mm256_setzero_ps());
    if (!t)
        return v;
    if (t->srgb) { // a polynomial: no lookups (eight loads and their shuffles cost more)
        const __m256 one = _mm256_set1_ps(1.0f);
        const __m256 x = _mm256_min_ps(v, one);
        __m256 p = _mm256_set1_ps(kSrgbPoly[8]);
#pragma GCC unroll 8
        for (int i = 7; i >= 0; --i)
            p = _mm256_fmadd_ps(p, x, _mm256_set1_ps(kSrgbPoly[i]));
        const __m256 low = _mm256_mul_ps(x, _mm256_set1_ps(1.0f / 12.92f));
        const __m256 r =
            _mm256_blendv_ps(low, p, _mm256_cmp_ps(x, _mm256_set1_ps(0.04045f), _CMP_GT_OQ));
        return _mm256_blendv_ps(r, one, _mm256_cmp_ps(v, one, _CMP_GE_OQ));
    }
    const __m256 hi = _mm256_set1_ps(t->hi);
    const __m256 x = _mm256_mul_ps(_mm256_min_ps(v, hi), _mm256_set1_ps(t->scale));
    const __m256i idx = _mm256_min_epi32(_mm256_cvttps_epi32(x), _mm256_set1_epi32(t->size - 2));
    const __m256 f = _mm256_sub_ps(x, _mm256_cvtepi32_ps(idx));
    // Eight (value, step) pairs, then values and steps apart.
    alignas(32) int at[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(at), idx);
    const float* pairs = t->entries.data();
    auto two = [&](int a, int b) { // __m64 may alias floats
        const __m128 low =
            _mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(pairs + 2 * at[a]));
        return _mm_loadh_pi(low, reinterpret_cast<const __m64*>(pairs + 2 * at[b]));
    };
    const __m256 p0 = _mm256_set_m128(two(4, 5), two(0, 1));
    const __m256 p1 = _mm256_set_m128(two(6, 7), two(2, 3));
    const __m256 value = _mm256_shuffle_ps(p0, p1, _MM_SHUFFLE(2, 0, 2, 0));
    const __m256 step = _mm256_shuffle_ps(p0, p1, _MM_SHUFFLE(3, 1, 3, 1));
    __m256 lin = _mm256_fmadd_ps(f, step, value);
    if (t->exactAbove) {
        const int above = _mm256_movemask_ps(_mm256_cmp_ps(v, hi, _CMP_GT_OQ));
        if (above) {
            alignas(32) float lv[8], vv[8];
            _mm256_store_ps(lv, lin);
            _mm256_store_ps(vv, v);
            for (int k = 0; k < 8; ++k)
                if (above & (1 << k))
                    lv[k] = (*t)(vv[k]);
            lin = _mm256_load_ps(lv);
        }
    }
    return lin;
}

// C runs of eight values at once (more independent work in flight when G is small), from
// value i while C runs fit in [i, end); returns where it stopped.
template <int G, int C, bool Coded, bool Q>
RELUME_AVX2 inline __attribute__((always_inline)) int chunksAvx2(const Segment& s, int i, int end) {
    for (; i + 8 * C <= end; i += 8 * C) {
        __m256 acc[C][G];
#pragma GCC unroll 2
        for (int c = 0; c < C; ++c) {
            const __m256 mean = _mm256_loadu_ps(s.mean + i + 8 * c);
#pragma GCC unroll 8
            for (int g = 0; g < G; ++g)
                acc[c][g] = _mm256_mul_ps(_mm256_set1_ps(s.meanWeight[g]), mean);
        }
        for (int e = 0; e < s.terms; ++e) {
            const float* w = s.weights + size_t(e) * size_t(s.stride);
            __m256 ev[C];
            if constexpr (Q) {
                const int16_t* plane = s.qplanes[e] + s.qat + size_t(i);
#pragma GCC unroll 2
                for (int c = 0; c < C; ++c)
                    ev[c] = _mm256_cvtepi32_ps(_mm256_cvtepi16_epi32(
                        _mm_loadu_si128(reinterpret_cast<const __m128i*>(plane + 8 * c))));
            } else {
                const float* plane = s.planes[e] + s.at + size_t(i);
#pragma GCC unroll 2
                for (int c = 0; c < C; ++c)
                    ev[c] = _mm256_loadu_ps(plane + 8 * c);
            }
#pragma GCC unroll 8
            for (int g = 0; g < G; ++g) {
                const __m256 wg = _mm256_set1_ps(w[g]);
#pragma GCC unroll 2
                for (int c = 0; c < C; ++c)
                    acc[c][g] = _mm256_fmadd_ps(wg, ev[c], acc[c][g]);
            }
        }
        if constexpr (Coded) {
#pragma GCC unroll 2
            for (int c = 0; c < C; ++c)
#pragma GCC unroll 8
                for (int g = 0; g < G; ++g)
                    _mm256_storeu_ps(s.coded + size_t(g) * s.codedStride + size_t(i + 8 * c),
                                     acc[c][g]);
            continue;
        }
#pragma GCC unroll 2
        for (int c = 0; c < C; ++c) {
            const int at = i + 8 * c;
            __m256 sum = s.accumulate ? _mm256_loadu_ps(s.dst + at) : _mm256_setzero_ps();
            const int phase = at % kPattern;
#pragma GCC unroll 8
            for (int g = 0; g < G; ++g)
                sum = _mm256_fmadd_ps(curveAvx2(s.curve, acc[c][g]),
                                      _mm256_loadu_ps(s.pattern + g * kPattern + phase), sum);
            _mm256_storeu_ps(s.dst + at, sum);
        }
    }
    return i;
}

template <int G, bool Coded, bool Q> RELUME_AVX2 void segmentAvx2(const Segment& s) {
    const int whole = s.n - s.n % 8;
    int i = 0;
    if constexpr (G <= 4)
        i = chunksAvx2<G, 2, Coded, Q>(s, i, whole);
    i = chunksAvx2<G, 1, Coded, Q>(s, i, whole);
    segmentScalar<G, Coded, Q>(s, i);
}

RELUME_AVX2 void curveSumAvx2(const float* coded, size_t stride, int lights, const float* pattern,
                              const CurveTable* curve, int n, float* dst, bool accumulate) {
    int i = 0;
    for (; i + 8 <= n; i += 8) {
        __m256 sum = accumulate ? _mm256_loadu_ps(dst + i) : _mm256_setzero_ps();
        const int phase = i % kPattern;
        for (int g = 0; g < lights; ++g)
            sum = _mm256_fmadd_ps(
                curveAvx2(curve, _mm256_loadu_ps(coded + size_t(g) * stride + size_t(i))),
                _mm256_loadu_ps(pattern + g * kPattern + phase), sum);
        _mm256_storeu_ps(dst + i, sum);
    }
    curveSumScalar(coded, stride, lights, pattern, curve, i, n, dst, accumulate);
}
#endif

void curveSum(const float* coded, size_t stride, int lights, const float* pattern,
              const CurveTable* curve, int n, float* dst, bool accumulate, bool simd) {
#ifdef RELUME_RELIGHT_AVX2
    if (simd) {
        curveSumAvx2(coded, stride, lights, pattern, curve, n, dst, accumulate);
        return;
    }
#endif
    (void)simd;
    curveSumScalar(coded, stride, lights, pattern, curve, 0, n, dst, accumulate);
}

template <int G, bool Coded, bool Q> void segment(const Segment& s, bool simd) {
#ifdef RELUME_RELIGHT_AVX2
    if (simd) {
        segmentAvx2<G, Coded, Q>(s);
        return;
    }
#endif
    (void)simd;
    segmentScalar<G, Coded, Q>(s, 0);
}

template <bool Coded, bool Q> void segmentGroupOf(const Segment& s, int lights, bool simd) {
    switch (lights) {
    case 1:
        return segment<1, Coded, Q>(s, simd);
    case 2:
        return segment<2, Coded, Q>(s, simd);
    case 3:
        return segment<3, Coded, Q>(s, simd);
    case 4:
        return segment<4, Coded, Q>(s, simd);
    case 5:
        return segment<5, Coded, Q>(s, simd);
    case 6:
        return segment<6, Coded, Q>(s, simd);
    case 7:
        return segment<7, Coded, Q>(s, simd);
    default:
        return segment<8, Coded, Q>(s, simd);
    }
}

template <bool Coded> void segmentGroup(const Segment& s, int lights, bool simd) {
    if (s.qplanes)
        segmentGroupOf<Coded, true>(s, lights, simd);
    else
        segmentGroupOf<Coded, false>(s, lights, simd);
}

// One block row's terms: per block, the components its rank keeps, each with the coefficients
// of every light (weights[e * lights + l]); block bx's are [first[bx], first[bx + 1]).
struct RowTerms {
    std::vector<const float*> planes;
    std::vector<const int16_t*> qplanes; // with CompactEigen (weights then times the scales)
    std::vector<float> weights;
    std::vector<int> first;
};

void rowTerms(const Model& m, const CompactEigen* ce, const LightCombination& comb, int by,
              RowTerms& t) {
    const BlockLayout& L = m.layout;
    const int nc = m.components(), blocks = L.count(), lights = comb.lights;
    const int k = m.k > 0 ? m.k : nc, groups = m.k > 0 ? nc / m.k : 1;
    const size_t ps = m.planeSize(), lightStride = size_t(nc) * blocks;
    t.planes.clear();
    t.qplanes.clear();
    t.weights.clear();
    t.first.assign(size_t(L.blocksX) + 1, 0);
    for (int bx = 0; bx < L.blocksX; ++bx) {
        const int b = by * L.blocksX + bx;
        for (int g = 0; g < groups; ++g) {
            const int rank = std::min(m.rankOf(g, b), k);
            for (int j = g * k; j < g * k + rank; ++j) {
                // A component no light weighs costs nothing (a sample block under a light
                // between samples: only the neighbouring samples' components).
                const float* c = comb.lightCoeff.data() + size_t(j) * blocks + b;
                bool any = false;
                for (int l = 0; l < lights && !any; ++l)
                    any = c[size_t(l) * lightStride] != 0.0f;
                if (!any)
                    continue;
                t.planes.push_back(m.hasPlanes() ? m.eigenRgb.data() + size_t(j) * ps * 3
                                                 : nullptr);
                const float scale = ce ? ce->scaleOf(j, b) : 1.0f;
                if (ce)
                    t.qplanes.push_back(ce->tile(j, b));
                for (int l = 0; l < lights; ++l)
                    t.weights.push_back(c[size_t(l) * lightStride] * scale);
            }
        }
        t.first[size_t(bx) + 1] = int(t.planes.size());
    }
}

// Per-light frames with the deblocking filter (relume/deblock.h): each light's rows are rebuilt in
// the coded domain into a buffer, filtered across the tile edges there, and only then taken to
// linear, weighted and summed. The task of block row `by` (rows y0 .. y1 - 1) owns the output
// rows [y0 + 1, y1 + 1) (the first from row 0, the last to the bottom): it rebuilds also the 2
// rows below its bottom edge (with the next block row's terms) and filters that edge itself;
// row y0, which the edge above changes, is the task above's. Rows y1 - 2 .. y1 + 1 wait in a
// band buffer for the horizontal edge; the others are taken to linear as they come. Every pixel
// gets what deblockImage gives that light's coded image (float rounding aside).
void renderPerLightDeblocked(const Model& m, const CompactEigen* ce, const LightCombination& comb,
                             ImageF& out, int threads, const DeblockParams& db,
                             const CurveTable* curve, bool simd, const std::vector<float>& pattern,
                             RelightScratch& scratch) {
    const BlockLayout& L = m.layout;
    const int W = L.width, H = L.height, B = L.block, pw = L.paddedWidth;
    const int lights = comb.lights;
    const size_t w3 = size_t(W) * 3;
    // A buffered row: each light's values of the row, lightStride apart.
    const size_t lightStride = w3, rowFloats = size_t(kGroup) * lightStride;
    constexpr int kRead = 2, kWrite = 1; // rows the filter reads and writes each side of an edge
    // Per thread: 2 kRead band rows and one row for the rest, each of kGroup lights.
    struct Buffers { // back to the scratch pool however the frame ends
        RelightScratch& pool;
        std::vector<std::vector<float>> list;
        ~Buffers() {
            for (auto& b : list)
                pool.give(std::move(b));
        }
    } buffers{scratch, {}};
    for (int i = std::min(resolveThreads(threads), L.blocksY); i > 0; --i)
        buffers.list.push_back(scratch.take((2 * kRead + 1) * rowFloats));
    // Each block row's terms, once (a task also rebuilds the rows below its bottom edge).
    std::vector<RowTerms> rows(size_t(L.blocksY));
    parallelFor(L.blocksY, threads,
                [&](int by, int) { rowTerms(m, ce, comb, by, rows[size_t(by)]); });
    parallelFor(L.blocksY, threads, [&](int by, int slot) {
        const int y0 = by * B, y1 = std::min(H, y0 + B);
        const bool below = y1 < H;
        const int qSide = below ? std::min(kRead, H - y1) : 0;
        const int outStart = by == 0 ? 0 : std::min(H, y0 + kWrite);
        const int outEnd = below ? std::min(H, y1 + kWrite) : H;
        const int computeEnd = below ? y1 + qSide : H;
        if (outStart >= outEnd)
            return;
        const RowTerms& cur = rows[size_t(by)];
        const RowTerms& next = rows[size_t(below ? by + 1 : by)];
        float* buf = buffers.list[size_t(slot)].data();
        const int bandFirst = y1 - kRead;
        auto rowBuffer = [&](int y) {
            return below && y >= bandFirst ? buf + size_t(y - bandFirst) * rowFloats
                                           : buf + size_t(2 * kRead) * rowFloats;
        };
        for (int g0 = 0; g0 < lights; g0 += kGroup) {
            const int group = std::min(kGroup, lights - g0);
            const float* groupPattern = pattern.data() + size_t(g0) * kPattern;
            // Tile fb of row y once both its vertical edges are filtered: taken to linear unless
            // the horizontal edge below still changes it; in the last row rebuilt, that edge
            // filtered over the tile's columns and its rows taken to linear.
            auto finish = [&](int y, int fb) {
                const int xs = fb * B, n = 3 * (std::min(W, xs + B) - xs);
                if (!below || y < y1 - kWrite)
                    curveSum(rowBuffer(y) + size_t(xs) * 3, lightStride, group, groupPattern, curve,
                             n, &out.data[size_t(y) * w3 + size_t(xs) * 3], g0 > 0, simd);
                if (!below || y != computeEnd - 1)
                    return;
                for (int g = 0; g < group; ++g)
                    deblockEdge(rowBuffer(y1) + size_t(g) * lightStride + size_t(xs) * 3,
                                ptrdiff_t(rowFloats), n, qSide, db);
                for (int r = y1 - kWrite; r < outEnd; ++r)
                    curveSum(rowBuffer(r) + size_t(xs) * 3, lightStride, group, groupPattern, curve,
                             n, &out.data[size_t(r) * w3 + size_t(xs) * 3], g0 > 0, simd);
            };
            for (int y = outStart; y < computeEnd; ++y) {
                const RowTerms& t = y < y1 ? cur : next;
                float* coded = rowBuffer(y);
                const size_t rowIn = size_t(y) * pw * 3;
                for (int bx = 0; bx < L.blocksX; ++bx) {
                    const int x0 = bx * B;
                    Segment s;
                    s.at = rowIn + size_t(x0) * 3;
                    s.qat = ce ? (y < y1 ? size_t(y - y0) * ce->strideOf(by)
                                         : size_t(y - y1) * ce->strideOf(by + 1))
                               : 0;
                    s.mean = m.meanRgb.data() + s.at;
                    s.planes = t.planes.data() + t.first[size_t(bx)];
                    s.qplanes = ce ? t.qplanes.data() + t.first[size_t(bx)] : nullptr;
                    s.terms = t.first[size_t(bx) + 1] - t.first[size_t(bx)];
                    s.stride = lights;
                    s.curve = curve;
                    s.n = 3 * (std::min(W, x0 + B) - x0);
                    s.dst = nullptr;
                    s.accumulate = false;
                    s.coded = coded + size_t(x0) * 3;
                    s.codedStride = lightStride;
                    s.weights = t.weights.data() + size_t(t.first[size_t(bx)]) * lights + g0;
                    s.meanWeight = comb.lightMean.data() + g0;
                    s.pattern = groupPattern;
                    segmentGroup<true>(s, group, simd);
                    if (bx == 0)
                        continue;
                    deblockColumn(coded, lightStride, group, x0, W, 3, db);
                    finish(y, bx - 1);
                }
                finish(y, L.blocksX - 1);
            }
        }
    });
}

void renderPerLight(const Model& m, const CompactEigen* ce, const LightCombination& comb,
                    ImageF& out, int threads, RelightScratch& scratch) {
    const BlockLayout& L = m.layout;
    const int nc = m.components(), blocks = L.count(), pw = L.paddedWidth, B = L.block;
    const int lights = comb.lights;
    const bool valid = lights > 0 && comb.lightMean.size() >= size_t(lights) &&
                       comb.lightRgb.size() >= size_t(lights) * 3 &&
                       comb.lightCoeff.size() >= size_t(lights) * nc * blocks;
    if (!valid) {
        std::fill(out.data.begin(), out.data.end(), 0.0f);
        return;
    }
    const CurveTable* curve = curveTable(m.domain, m.transfer);
#ifdef RELUME_RELIGHT_AVX2
    const bool simd = gSimdAllowed.load(std::memory_order_relaxed) && cpuHasAvx2();
#else
    const bool simd = false;
#endif
    std::vector<float> pattern(size_t(lights) * kPattern);
    for (int l = 0; l < lights; ++l)
        for (int t = 0; t < kPattern; ++t)
            pattern[size_t(l) * kPattern + size_t(t)] =
                comb.lightRgb[size_t(l) * 3 + size_t(t % 3)];
    const DeblockParams db = deblockParams(m);
    if (db.active()) {
        renderPerLightDeblocked(m, ce, comb, out, threads, db, curve, simd, pattern, scratch);
        return;
    }
    parallelFor(L.blocksY, threads, [&](int by, int) {
        RowTerms terms;
        rowTerms(m, ce, comb, by, terms);
        const auto& planes = terms.planes;
        const auto& weights = terms.weights;
        const auto& first = terms.first;
        const int y0 = by * B, y1 = std::min(L.height, y0 + B);
        for (int y = y0; y < y1; ++y) {
            float* rowOut = &out.data[size_t(y) * L.width * 3];
            const size_t rowIn = size_t(y) * pw * 3;
            for (int bx = 0; bx < L.blocksX; ++bx) {
                const int x0 = bx * B;
                Segment s;
                s.at = rowIn + size_t(x0) * 3;
                s.qat = ce ? size_t(y - y0) * ce->strideOf(by) : 0;
                s.mean = m.meanRgb.data() + s.at;
                s.planes = planes.data() + first[size_t(bx)];
                s.qplanes = ce ? terms.qplanes.data() + first[size_t(bx)] : nullptr;
                s.terms = first[size_t(bx) + 1] - first[size_t(bx)];
                s.stride = lights;
                s.curve = curve;
                s.n = 3 * (std::min(L.width, x0 + B) - x0);
                s.dst = rowOut + size_t(x0) * 3;
                for (int g0 = 0; g0 < lights; g0 += kGroup) {
                    s.weights = weights.data() + size_t(first[size_t(bx)]) * lights + g0;
                    s.meanWeight = comb.lightMean.data() + g0;
                    s.pattern = pattern.data() + size_t(g0) * kPattern;
                    s.accumulate = g0 > 0;
                    segmentGroup<false>(s, std::min(kGroup, lights - g0), simd);
                }
            }
        }
    });
}

} // namespace

float codedToLinear(CodedDomain domain, Transfer transfer, float v) {
    if (domain == CodedDomain::Linear)
        return v > 0.0f ? v : 0.0f;
    return applyCurve(curveTable(domain, transfer), v);
}

bool setRelightSimd(bool allowed) {
    return gSimdAllowed.exchange(allowed);
}

bool setRelightCompact(bool allowed) {
    return gCompactAllowed.exchange(allowed);
}

bool setRelightCompactCoefficients(bool allowed) {
    return gCompactCoefficientsAllowed.exchange(allowed);
}

RelightEngine::RelightEngine(std::shared_ptr<const Model> model)
    : model_(std::move(model)), interp_(model_->directions, model_->grid, model_->interpolation),
      scratch_(std::make_shared<RelightScratch>()),
      active_(std::make_shared<const ActiveCoefficients>(*model_)),
      compact_(std::make_shared<const CompactEigen>(*model_)) {
    // A packed model whose 16-bit copy could not be made (a non-finite value) relights from
    // full planes of its own.
    if (!model_->hasPlanes() && !compact_->valid && model_->packed()) {
        auto full = std::make_shared<Model>(*model_);
        full->expandPlanes();
        model_ = std::move(full);
    }
}

namespace {

// combine's sums: `sources` weighted sums (a light, or an RGB channel) of the samples' active
// coefficients, each into its own full vector. A job is one source over one stretch of the
// coefficients (every value summed over the samples in the same order, whatever the threads).
struct WeightedSum {
    std::vector<std::vector<SampleWeight>> weights; // per source: sample, weight (0 skipped)
    float* out = nullptr;                           // source s: out + s * full
    // Non-empty (one source): the sum goes to scale.size() vectors, vector c times scale[c]
    // (linear-domain lights of one colour: the RGB channels' weights are proportional).
    std::vector<double> scale;
};

// sum[i] += w * src[i] in double: the same multiply and add, four at a time where the CPU has
// AVX2 (no FMA: every value as the plain loop gives it).
void addWeightedPlain(double* sum, const float* src, double w, size_t n) {
    for (size_t i = 0; i < n; ++i)
        sum[i] += w * src[i];
}

#ifdef RELUME_RELIGHT_AVX2
__attribute__((target("avx2"))) void addWeightedAvx2(double* sum, const float* src, double w,
                                                     size_t n) {
    const __m256d wv = _mm256_set1_pd(w);
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        const __m256d x0 = _mm256_cvtps_pd(_mm_loadu_ps(src + i));
        const __m256d x1 = _mm256_cvtps_pd(_mm_loadu_ps(src + i + 4));
        _mm256_storeu_pd(sum + i, _mm256_add_pd(_mm256_loadu_pd(sum + i), _mm256_mul_pd(wv, x0)));
        _mm256_storeu_pd(sum + i + 4,
                         _mm256_add_pd(_mm256_loadu_pd(sum + i + 4), _mm256_mul_pd(wv, x1)));
    }
    addWeightedPlain(sum + i, src + i, w, n - i);
}
#endif

#ifdef RELUME_RELIGHT_AVX2
#define RELUME_LANES_AVX2 __attribute__((target("avx2")))
RELUME_LANES_AVX2 inline __m256d lanes4(const float* x) {
    return _mm256_cvtps_pd(_mm_loadu_ps(x));
}
RELUME_LANES_AVX2 inline __m256d lanes4(const int16_t* x) {
    return _mm256_cvtepi32_pd(
        _mm_cvtepi16_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(x))));
}

// The 16-bit lanes (approximate anyway): four chunks in float with FMA, each run of 64 samples
// summed in float and the runs in double (the float sums' error stays under the integers').
__attribute__((target("avx2,fma"))) void laneSums16Avx2(const int16_t* chunk, size_t chunkStride,
                                                        const SampleWeight* w, size_t n,
                                                        double* acc) {
    constexpr size_t L = ActiveCoefficients::kLane;
    constexpr size_t kRun = 64;
    __m256d total[8];
    for (auto& v : total)
        v = _mm256_setzero_pd();
    for (size_t k0 = 0; k0 < n; k0 += kRun) {
        __m256 s[4];
        for (auto& v : s)
            v = _mm256_setzero_ps();
        const size_t k1 = std::min(n, k0 + kRun);
        for (size_t k = k0; k < k1; ++k) {
            const __m256 wv = _mm256_set1_ps(float(w[k].weight));
            const int16_t* x = chunk + size_t(w[k].sample) * L;
#pragma GCC unroll 4
            for (int c = 0; c < 4; ++c) {
                const __m256 v = _mm256_cvtepi32_ps(_mm256_cvtepi16_epi32(_mm_loadu_si128(
                    reinterpret_cast<const __m128i*>(x + size_t(c) * chunkStride))));
                s[c] = _mm256_fmadd_ps(wv, v, s[c]);
            }
        }
        for (int c = 0; c < 4; ++c) {
            total[2 * c] =
                _mm256_add_pd(total[2 * c], _mm256_cvtps_pd(_mm256_castps256_ps128(s[c])));
            total[2 * c + 1] =
                _mm256_add_pd(total[2 * c + 1], _mm256_cvtps_pd(_mm256_extractf128_ps(s[c], 1)));
        }
    }
    for (int i = 0; i < 8; ++i)
        _mm256_storeu_pd(acc + 4 * i, total[i]);
}

// laneSums' four chunks (32 entries, eight accumulators of four doubles), AVX2 without FMA.
template <class T>
RELUME_LANES_AVX2 void laneSumsAvx2(const T* chunk, size_t chunkStride, const SampleWeight* w,
                                    size_t n, double* acc) {
    constexpr size_t L = ActiveCoefficients::kLane;
    __m256d s[8];
    for (auto& v : s)
        v = _mm256_setzero_pd();
    for (size_t k = 0; k < n; ++k) {
        if (w[k].weight == 0)
            continue;
        const __m256d wv = _mm256_set1_pd(w[k].weight);
        const T* x = chunk + size_t(w[k].sample) * L;
#pragma GCC unroll 4
        for (int c = 0; c < 4; ++c) {
            const T* xc = x + size_t(c) * chunkStride;
            s[2 * c] = _mm256_add_pd(s[2 * c], _mm256_mul_pd(wv, lanes4(xc)));
            s[2 * c + 1] = _mm256_add_pd(s[2 * c + 1], _mm256_mul_pd(wv, lanes4(xc + 4)));
        }
    }
    for (int i = 0; i < 8; ++i)
        _mm256_storeu_pd(acc + 4 * i, s[i]);
}
#endif

void addWeighted(double* sum, const float* src, double w, size_t n, bool simd) {
#ifdef RELUME_RELIGHT_AVX2
    if (simd) {
        addWeightedAvx2(sum, src, w, n);
        return;
    }
#endif
    (void)simd;
    addWeightedPlain(sum, src, w, n);
}

// Four chunks of ActiveCoefficients::lanes at once (32 entries), each entry's sum over the
// source's samples in their order, in double: acc[i] = sum of weight * value, the same
// multiplies and adds (no FMA) as the row-by-row sum, each lane on its own.
template <class T>
void laneSums(const T* chunk, size_t chunkStride, int chunks, const SampleWeight* w, size_t n,
              double* acc, bool simd) {
    constexpr size_t L = ActiveCoefficients::kLane;
#ifdef RELUME_RELIGHT_AVX2
    if (simd && chunks == 4) {
        if constexpr (std::is_same_v<T, int16_t>) {
            if (cpuHasAvx2()) { // and FMA
                laneSums16Avx2(chunk, chunkStride, w, n, acc);
                return;
            }
        }
        laneSumsAvx2(chunk, chunkStride, w, n, acc);
        return;
    }
#endif
    (void)simd;
    for (int c = 0; c < chunks; ++c)
        for (size_t l = 0; l < L; ++l) {
            double sum = 0;
            for (size_t k = 0; k < n; ++k)
                if (w[k].weight != 0)
                    sum += w[k].weight *
                           double(chunk[size_t(c) * chunkStride + size_t(w[k].sample) * L + l]);
            acc[size_t(c) * L + l] = sum;
        }
}

void sumSamples(const Model& m, const ActiveCoefficients& active, const WeightedSum& ws,
                int threads) {
    constexpr size_t kStretch = 4096;
    const size_t count = active.count(), full = active.full;
    const int sources = int(ws.weights.size());
    if (sources == 0 || count == 0 || !active.valid)
        return; // (a model without its coefficients relights as its mean)
    if (!active.lanes.empty()) {
        // Kernel weights: per job, 64 chunks of every source (the chunks stream once).
        constexpr size_t L = ActiveCoefficients::kLane;
        constexpr int kJobChunks = 64;
        const size_t chunkStride = size_t(active.samples) * L;
        const int chunks = int((count + L - 1) / L);
        const int jobs = (chunks + kJobChunks - 1) / kJobChunks;
#ifdef RELUME_RELIGHT_AVX2
        const bool simd = gSimdAllowed.load(std::memory_order_relaxed) && cpuHasAvx2();
#else
        const bool simd = false;
#endif
        const bool compact =
            !active.lanes16.empty() && gCompactCoefficientsAllowed.load(std::memory_order_relaxed);
        std::vector<int> nonZero(size_t(sources), 0);
        for (int s = 0; s < sources; ++s)
            for (const SampleWeight& sw : ws.weights[size_t(s)])
                nonZero[size_t(s)] += sw.weight != 0;
        std::vector<std::vector<double>> acc(size_t(std::min(resolveThreads(threads), jobs)));
        parallelFor(jobs, threads, [&](int job, int slot) {
            const int c0 = job * kJobChunks, c1 = std::min(chunks, c0 + kJobChunks);
            const size_t a = size_t(c0) * L, b = std::min(count, size_t(c1) * L);
            std::vector<double>& sum = acc[size_t(slot)];
            sum.assign(size_t(kJobChunks) * L, 0.0);
            for (int s = 0; s < sources; ++s) {
                const auto& w = ws.weights[size_t(s)];
                // A light at (or blending toward) a captured direction weighs few samples: the
                // floats, so that the captured images come back as decoded.
                const bool dense = compact && nonZero[size_t(s)] > ActiveCoefficients::kLaneSamples;
                for (int c = c0; c < c1; c += 4) {
                    double* out = sum.data() + size_t(c - c0) * L;
                    const int n = std::min(4, c1 - c);
                    if (!dense) {
                        laneSums(active.lanes.data() + size_t(c) * chunkStride, chunkStride, n,
                                 w.data(), w.size(), out, simd);
                        continue;
                    }
                    laneSums(active.lanes16.data() + size_t(c) * chunkStride, chunkStride, n,
                             w.data(), w.size(), out, simd);
                    for (size_t i = 0; i < size_t(n) * L; ++i)
                        out[i] *= double(active.laneScale[size_t(c) * L + i]);
                }
                if (ws.scale.empty())
                    active.place(sum.data(), a, b, ws.out + size_t(s) * full);
                else
                    for (size_t c = 0; c < ws.scale.size(); ++c)
                        active.place(sum.data(), a, b, ws.out + c * full, ws.scale[c]);
            }
        });
        return;
    }
    const int stretches = int((count + kStretch - 1) / kStretch);
    size_t work = 0;
    for (const auto& w : ws.weights)
        work += w.size() * count;
    // A few hundred thousand multiply-adds are not worth waking a thread for.
    const int used = work < 200000 ? 1 : resolveThreads(threads);
    std::vector<std::vector<double>> acc(size_t(std::min(used, sources * stretches)));
#ifdef RELUME_RELIGHT_AVX2
    const bool simd = gSimdAllowed.load(std::memory_order_relaxed) && cpuHasAvx2();
#else
    const bool simd = false;
#endif
    parallelFor(sources * stretches, used, [&](int job, int slot) {
        const int s = job / stretches;
        const size_t a = size_t(job % stretches) * kStretch, b = std::min(count, a + kStretch);
        std::vector<double>& sum = acc[size_t(slot)];
        sum.assign(b - a, 0.0);
        for (const SampleWeight& sw : ws.weights[size_t(s)]) {
            if (sw.weight == 0)
                continue;
            addWeighted(sum.data(), active.row(m, sw.sample) + a, sw.weight, b - a, simd);
        }
        if (ws.scale.empty())
            active.place(sum.data(), a, b, ws.out + size_t(s) * full);
        else
            for (size_t c = 0; c < ws.scale.size(); ++c)
                active.place(sum.data(), a, b, ws.out + c * full, ws.scale[c]);
    });
}

} // namespace

LightCombination RelightEngine::combine(std::span<const Light> lights, int threads) const {
    const Model& m = *model_;
    const ActiveCoefficients& active = *active_;
    const size_t full = active.full;
    auto gives = [](const Light& l) { return !(!(l.intensity != 0) || l.dir.norm() < 1e-12); };
    WeightedSum ws;
    if (m.domain != CodedDomain::Linear) {
        // Each light on its own: its interpolated coefficients, in the coded domain.
        LightCombination out;
        for (const Light& l : lights) {
            const Eigen::Vector3d rgb = l.intensity * l.color;
            if (!gives(l) || rgb.isZero(0.0))
                continue;
            ws.weights.push_back(interp_.weights(l.dir.normalized()));
            double meanWeight = 0;
            for (const SampleWeight& sw : ws.weights.back())
                meanWeight += sw.weight;
            ++out.lights;
            out.lightMean.push_back(float(meanWeight));
            for (int c = 0; c < 3; ++c)
                out.lightRgb.push_back(float(rgb[c]));
        }
        out.lightCoeff.assign(size_t(out.lights) * full, 0.0f); // one allocation for all
        ws.out = out.lightCoeff.data();
        sumSamples(m, active, ws, threads);
        return out;
    }
    // First the weight of every sample per RGB channel, then one pass over the coefficients.
    std::vector<double> sampleWeight(size_t(m.count) * 3, 0.0);
    std::vector<double> baseWeight(size_t(m.count), 0.0); // without the colour
    std::vector<int> used;
    for (const Light& l : lights) {
        if (!gives(l))
            continue;
        for (const SampleWeight& sw : interp_.weights(l.dir.normalized())) {
            baseWeight[size_t(sw.sample)] += sw.weight * l.intensity;
            for (int c = 0; c < 3; ++c) {
                double& w = sampleWeight[size_t(sw.sample) * 3 + c];
                if (w == 0 && c == 0)
                    used.push_back(sw.sample);
                w += sw.weight * l.intensity * l.color[c];
            }
        }
    }
    LightCombination out;
    out.coeff.assign(size_t(3) * full, 0.0f);
    std::sort(used.begin(), used.end());
    used.erase(std::unique(used.begin(), used.end()), used.end());
    // Lights of one colour (a single light, or white ones): the channels' weights are that colour
    // times one set (the kernel interpolation weighs every sample): one pass over the
    // coefficients, scaled into the three channels (the same sums to rounding).
    const Light* first = nullptr;
    bool oneColour = true;
    for (const Light& l : lights)
        if (gives(l)) {
            if (!first)
                first = &l;
            oneColour = oneColour && l.color == first->color;
        }
    if (first && oneColour && first->color.minCoeff() > 0) {
        ws.weights.resize(1);
        for (int s : used) {
            for (int c = 0; c < 3; ++c)
                out.meanWeight[c] += float(sampleWeight[size_t(s) * 3 + c]);
            if (baseWeight[size_t(s)] != 0)
                ws.weights[0].push_back({s, baseWeight[size_t(s)]});
        }
        ws.scale = {first->color[0], first->color[1], first->color[2]};
        ws.out = out.coeff.data();
        sumSamples(m, active, ws, threads);
        return out;
    }
    ws.weights.resize(3);
    for (int s : used)
        for (int c = 0; c < 3; ++c) {
            const double w = sampleWeight[size_t(s) * 3 + c];
            out.meanWeight[c] += float(w);
            if (w != 0)
                ws.weights[size_t(c)].push_back({s, w});
        }
    ws.out = out.coeff.data();
    sumSamples(m, active, ws, threads);
    return out;
}

void RelightEngine::render(const LightCombination& comb, ImageF& out, int threads) const {
    const Model& m = *model_;
    const BlockLayout& L = m.layout;
    const int nc = m.components(), blocks = L.count(), pw = L.paddedWidth, B = L.block;
    const size_t ps = m.planeSize();
    if (out.width != L.width || out.height != L.height || out.channels != 3 ||
        out.data.size() != size_t(L.width) * L.height * 3) {
        out.width = L.width;
        out.height = L.height;
        out.channels = 3;
        out.data.resize(size_t(L.width) * L.height * 3); // every value is written below
    }
    if (out.data.empty())
        return;
    // A model without full planes (packed) relights from its 16-bit copy whatever the switch.
    const CompactEigen* ce =
        compact_->valid && (gCompactAllowed.load(std::memory_order_relaxed) || !m.hasPlanes())
            ? compact_.get()
            : nullptr;
    if (m.domain != CodedDomain::Linear) {
        renderPerLight(m, ce, comb, out, threads, *scratch_);
        return;
    }
    // RGB interleaved, 4-wide vectors: a per-channel weight repeats every 12 floats.
    constexpr int kPeriod = 12;
    struct Term {
        const float* eigen;    // the component's RGB plane
        const int16_t* qeigen; // or its 16-bit plane (CompactEigen: the weights times its scale)
        float weight[kPeriod];
    };
    const bool hasCoeff = comb.coeff.size() >= size_t(3) * nc * blocks;
    parallelFor(L.blocksY, threads, [&](int by, int) {
        // This block row's terms: per block, the components its rank keeps (a dropped
        // component has zero coefficients and zero eigenimage there: it costs nothing).
        std::vector<Term> terms;
        std::vector<int> first(size_t(L.blocksX) + 1, 0);
        terms.reserve(size_t(L.blocksX) * nc);
        for (int bx = 0; bx < L.blocksX; ++bx) {
            const int b = by * L.blocksX + bx;
            for (int j = 0; j < nc && hasCoeff; ++j) {
                const int group = m.k > 0 ? j / m.k : 0, order = m.k > 0 ? j % m.k : 0;
                if (order >= m.rankOf(group, b))
                    continue;
                Term t;
                t.eigen = m.hasPlanes() ? m.eigenRgb.data() + size_t(j) * ps * 3 : nullptr;
                t.qeigen = ce ? ce->tile(j, b) : nullptr;
                const float scale = ce ? ce->scaleOf(j, b) : 1.0f;
                bool any = false;
                for (int i = 0; i < kPeriod; ++i) {
                    t.weight[i] = comb.coeff[(size_t(i % 3) * nc + j) * blocks + b];
                    any = any || t.weight[i] != 0.0f;
                    t.weight[i] *= scale;
                }
                if (any) // a component no light weighs costs nothing
                    terms.push_back(t);
            }
            first[size_t(bx) + 1] = int(terms.size());
        }
        float meanWeight[kPeriod];
        for (int i = 0; i < kPeriod; ++i)
            meanWeight[i] = comb.meanWeight[i % 3];
        // Row by row (every plane read as a forward stream), block by block: the mean, then
        // the block's terms in component order.
        const int y0 = by * B, y1 = std::min(L.height, y0 + B);
        for (int y = y0; y < y1; ++y) {
            float* rowOut = &out.data[size_t(y) * L.width * 3];
            const size_t rowIn = size_t(y) * pw * 3;
            for (int bx = 0; bx < L.blocksX; ++bx) {
                const int x0 = bx * B, n = 3 * (std::min(L.width, x0 + B) - x0);
                float* dst = rowOut + size_t(x0) * 3;
                const size_t at = rowIn + size_t(x0) * 3;
                const float* mean = m.meanRgb.data() + at;
                const int whole = n - n % kPeriod;
                for (int i = 0; i < whole; i += kPeriod)
                    for (int t = 0; t < kPeriod; ++t)
                        dst[i + t] = meanWeight[t] * mean[i + t];
                for (int i = whole; i < n; ++i)
                    dst[i] = meanWeight[i % kPeriod] * mean[i];
                for (int e = first[size_t(bx)]; e < first[size_t(bx) + 1]; ++e) {
                    const Term& term = terms[size_t(e)];
                    if (term.qeigen) {
                        const int16_t* eig = term.qeigen + size_t(y - y0) * ce->strideOf(by);
                        for (int i = 0; i < whole; i += kPeriod)
                            for (int t = 0; t < kPeriod; ++t)
                                dst[i + t] += term.weight[t] * float(eig[i + t]);
                        for (int i = whole; i < n; ++i)
                            dst[i] += term.weight[i % kPeriod] * float(eig[i]);
                        continue;
                    }
                    const float* eig = term.eigen + at;
                    for (int i = 0; i < whole; i += kPeriod)
                        for (int t = 0; t < kPeriod; ++t)
                            dst[i + t] += term.weight[t] * eig[i + t];
                    for (int i = whole; i < n; ++i)
                        dst[i] += term.weight[i % kPeriod] * eig[i];
                }
            }
        }
    });
}

ImageF RelightEngine::render(const LightCombination& comb, int threads) const {
    ImageF out;
    render(comb, out, threads);
    return out;
}

ImageF RelightEngine::relight(std::span<const Light> lights, int threads) const {
    return render(combine(lights, threads), threads);
}

void RelightEngine::relight(std::span<const Light> lights, ImageF& out, int threads) const {
    render(combine(lights, threads), out, threads);
}

bool parseLight(const std::string& text, Light& out, std::string& error) {
    std::vector<double> v;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        try {
            size_t used = 0;
            v.push_back(std::stod(item, &used));
            if (used != item.size())
                throw std::invalid_argument(item);
        } catch (...) {
            error = "bad number '" + item + "' in light '" + text + "'";
            return false;
        }
    }
    if (v.size() != 3 && v.size() != 4 && v.size() != 7) {
        error = "a light is X,Y,Z[,INTENSITY[,R,G,B]]; got '" + text + "'";
        return false;
    }
    for (double d : v)
        if (!std::isfinite(d)) {
            error = "non-finite value in light '" + text + "'";
            return false;
        }
    Light l;
    l.dir = Eigen::Vector3d(v[0], v[1], v[2]);
    if (l.dir.norm() < 1e-12) {
        error = "light direction is the zero vector: '" + text + "'";
        return false;
    }
    l.dir.normalize();
    if (v.size() >= 4)
        l.intensity = v[3];
    if (v.size() == 7)
        l.color = Eigen::Vector3d(v[4], v[5], v[6]);
    out = l;
    return true;
}

} // namespace relume
