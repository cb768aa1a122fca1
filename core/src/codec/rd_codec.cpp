// Entropy-coded uniform dead-zone quantisers with context modelling (profile Rd). One range-coded
// stream per plane or per coefficient component; magnitudes through adaptive multi-symbol models
// chosen by context, signs and escapes as bypass bits. Layout: CODED_STREAMS.md, "Rd plane" and
// "Rd coefficients".
#include "codec/rd_codec.h"

#include "codec/dct.h"
#include "codec/range_coder.h"
#include "codec/rd_block.h"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <string>

namespace relume::detail {
namespace {

constexpr int kDirect = 15; // magnitudes 0..14 are symbols; 15 escapes to Exp-Golomb bits
constexpr int kMagSymbols = kDirect + 1;
constexpr int kMaxEscapeBits = 30;
constexpr uint32_t kIncrement = 24;
constexpr double kMaxIndex = kRdMaxIndex;

// log2(x) for x >= 1 from the position of its leading one and a table over the next 10 bits
// (exact to 0.0015 bit; below 2^11 to the table's rounding): the encoder's cost estimates call
// it for every candidate index, where std::log2 was a sixth of the coding time.
struct Log2Table {
    float t[1024];
    Log2Table() {
        for (int i = 0; i < 1024; ++i)
            t[i] = float(std::log2(1.0 + double(i) / 1024.0));
    }
};
const Log2Table kLog2;
[[gnu::always_inline]] inline double fastLog2(uint32_t x) {
    const int n = std::bit_width(x) - 1;
    return double(n) + double(kLog2.t[((x << (31 - n)) >> 21) & 1023u]);
}

[[gnu::always_inline]] inline double modelCost(const AdaptiveModel& m, int s) {
    return fastLog2(m.total()) - fastLog2(m.frequency(s));
}

// E: RangeEncoder, or NoStream for the trial passes (the models adapt, nothing is written).
template <class E> void encodeBypass(E& e, uint32_t bit) {
    e.encode(bit, 1, 2);
}

bool decodeBypass(RangeDecoder& d, uint32_t& bit) {
    bit = d.decodeHalf();
    return !d.failed();
}

// The n - 1 bits of u (n = bit_width(u)) below its leading one, as bypass bits, high first.
template <class E> void encodeBelowLeadingOne(E& e, uint32_t u, int n) {
    for (int i = n - 2; i >= 0; --i)
        encodeBypass(e, (u >> i) & 1);
}
// u from those bits, given n.
bool decodeBelowLeadingOne(RangeDecoder& d, int n, uint32_t& u) {
    u = 1;
    for (int i = 0; i < n - 1; ++i) {
        uint32_t bit = 0;
        if (!decodeBypass(d, bit))
            return false;
        u = (u << 1) | bit;
    }
    return true;
}

// Order-0 Exp-Golomb of v: the length of v + 1 in unary, then its bits below the leading one.
template <class E> double encodeEscape(E& e, uint32_t v) {
    const uint32_t u = v + 1;
    const int n = std::bit_width(u);
    for (int i = 1; i < n; ++i)
        encodeBypass(e, 1);
    encodeBypass(e, 0);
    encodeBelowLeadingOne(e, u, n);
    return 2.0 * n - 1;
}

bool decodeEscape(RangeDecoder& d, uint32_t& v) {
    int n = 1;
    for (uint32_t bit = 1;; ++n) {
        if (!decodeBypass(d, bit))
            return false;
        if (!bit)
            break;
        if (n >= kMaxEscapeBits)
            return false;
    }
    uint32_t u = 1;
    if (!decodeBelowLeadingOne(d, n, u))
        return false;
    v = u - 1;
    return true;
}

// Magnitudes in adaptive models, one per context. An escape's Exp-Golomb length is bypass-coded
// in unary, or (adaptiveEscapes) a symbol of an adaptive model of its own; its bits below the
// leading one are bypass bits either way.
class MagnitudeCoder {
public:
    explicit MagnitudeCoder(int contexts, bool adaptiveEscapes = false)
        : models_(size_t(contexts), AdaptiveModel(kMagSymbols, kIncrement)),
          lengths_(adaptiveEscapes ? kMaxEscapeBits + 1 : 1, kIncrement),
          adaptiveEscapes_(adaptiveEscapes) {}
    // Returns the bits spent (estimated from the model before the update).
    template <class E> [[gnu::always_inline]] double encode(E& e, int ctx, uint32_t mag) {
        AdaptiveModel& m = models_[size_t(ctx)];
        if (mag < uint32_t(kDirect)) {
            const double b = modelCost(m, int(mag));
            m.encode(e, int(mag));
            return b;
        }
        const double b = modelCost(m, kDirect);
        m.encode(e, kDirect);
        if (!adaptiveEscapes_)
            return b + encodeEscape(e, mag - kDirect);
        const uint32_t u = mag - uint32_t(kDirect) + 1;
        const int n = std::bit_width(u);
        const double bl = modelCost(lengths_, n);
        lengths_.encode(e, n);
        encodeBelowLeadingOne(e, u, n);
        return b + bl + double(n - 1);
    }
    // What encode would spend now (the model is not updated).
    double cost(int ctx, uint32_t mag) const { return cost(ctx, mag, logTotal(ctx)); }
    // log2 of the model's total, for cost(ctx, mag, logTotal) over several candidates.
    double logTotal(int ctx) const { return fastLog2(models_[size_t(ctx)].total()); }
    double cost(int ctx, uint32_t mag, double logTotal) const {
        const AdaptiveModel& m = models_[size_t(ctx)];
        if (mag < uint32_t(kDirect))
            return logTotal - fastLog2(m.frequency(int(mag)));
        const int n = std::bit_width(mag - uint32_t(kDirect) + 1u);
        return logTotal - fastLog2(m.frequency(kDirect)) +
               (adaptiveEscapes_ ? modelCost(lengths_, n) + double(n - 1) : 2.0 * n - 1.0);
    }
    bool decode(RangeDecoder& d, int ctx, uint32_t& mag) {
        const int s = models_[size_t(ctx)].decode(d);
        if (s < 0)
            return false;
        if (s < kDirect) {
            mag = uint32_t(s);
            return true;
        }
        uint32_t v = 0;
        if (!adaptiveEscapes_) {
            if (!decodeEscape(d, v))
                return false;
            mag = v + kDirect;
            return true;
        }
        const int n = lengths_.decode(d);
        if (n < 1) // 0 is never coded; -1 is corrupt input
            return false;
        uint32_t u = 1;
        if (!decodeBelowLeadingOne(d, n, u))
            return false;
        mag = u - 1 + uint32_t(kDirect);
        return true;
    }

private:
    std::vector<AdaptiveModel> models_;
    AdaptiveModel lengths_;
    bool adaptiveEscapes_;
};

// Reconstruction points: nonzero indices of Laplacian sources sit a little toward zero (the
// centroid of their cell), DC residuals at the cell centre.
// Reconstruction points sit at the cell's index (a shrink toward zero measured worse with the
// dead zone): no shrink for planes or coefficients.
constexpr double kPlaneShrink = 0.0;
constexpr double kCoeffShrink = 0.0;
double dequantise(int index, double shrink) {
    if (index == 0)
        return 0.0;
    return index > 0 ? index - shrink : index + shrink;
}

// Dead-zone rounding of |x| / step (codec/rd_block.h).
inline uint32_t quantiseMagnitude(double a, double offset) {
    return rdQuantiseMagnitude(a, offset);
}

// The JPEG zigzag scan: zigzag position -> row-major index.
std::array<int, 64> makeZigzag() {
    std::array<int, 64> z{};
    int i = 0;
    for (int s = 0; s < 15; ++s)
        for (int t = 0; t <= s; ++t) {
            const int r = s % 2 == 0 ? s - t : t, c = s - r;
            if (r < 8 && c < 8)
                z[size_t(i++)] = r * 8 + c;
        }
    return z;
}
const std::array<int, 64> kZigzag = makeZigzag();

constexpr int bandOf(int z) {
    return z == 0 ? 0 : z < 3 ? 1 : z < 6 ? 2 : z < 10 ? 3 : z < 15 ? 4 : z < 28 ? 5 : 6;
}
// bandOf as a table (the coders look it up for every coefficient).
constexpr std::array<uint8_t, 64> kBandTable = [] {
    std::array<uint8_t, 64> t{};
    for (int z = 0; z < 64; ++z)
        t[size_t(z)] = uint8_t(bandOf(z));
    return t;
}();
inline int band(int z) {
    return kBandTable[size_t(z)];
}
constexpr int kBands = 7;
constexpr int kLastContexts = 3;
constexpr int kLastSymbols = 65; // 0: nothing coded, else 1 + the zigzag position of the last

// The context models of a plane stream. Plane coder 1 (one plane per stream) has one class of
// everything; plane coder 2 (a channel's planes in one stream) also tells the models apart by
// the component (6 classes) and by what the previous component coded in the same 8x8 block (3
// classes for magnitudes, 5 for the last position). Plane coder 3 (fine) is plane coder 2 with
// the magnitudes' contexts in more classes (5 for the two magnitudes before in the block, 4 for
// the left and upper blocks' and 4 for the previous component's, from magnitudes capped at 15
// instead of 2 and 3), `last` by the sum of the left and upper blocks' last positions (6
// classes), signs in adaptive models, escapes' lengths in adaptive models, and the DC predicted
// across group borders between blocks that dcShared marks.
struct PlaneModels {
    bool fine;
    const std::vector<uint8_t>* dcShared = nullptr; // plane coder 3: per 8x8 block, or null
    int components, references, lastReferences, locals, neighbours, lastNeighbours;
    std::vector<AdaptiveModel> last;
    MagnitudeCoder mag;
    MagnitudeCoder lastMag; // the last coefficient (magnitude - 1)
    // Plane coder 3: signs in adaptive models by the sign the previous component coded at the
    // same position (none or 0, +, -) and the position (0, 1-5, 6-14, 15-63).
    std::vector<AdaptiveModel> signs;
    static int signIndex(int refSign, int z) {
        return (refSign + 1) * 4 + (z == 0 ? 0 : z < 6 ? 1 : z < 15 ? 2 : 3);
    }
    PlaneModels(bool joint, bool fineContexts)
        : fine(fineContexts), components(joint ? 6 : 1), references(joint ? (fine ? 4 : 3) : 1),
          lastReferences(joint ? 5 : 1), locals(fine ? 5 : 3), neighbours(fine ? 4 : 3),
          lastNeighbours(fine ? 6 : kLastContexts),
          last(size_t(lastNeighbours * components * lastReferences),
               AdaptiveModel(kLastSymbols, kIncrement)),
          mag(kBands * locals * neighbours * references * components, fine),
          lastMag(kBands * components, fine), signs(fine ? 12 : 0, AdaptiveModel(2, kIncrement)) {
        // The classes below as tables: data-dependent branches mispredict.
        for (int v = 0; v < 8; ++v)
            localClass_[size_t(v)] = uint8_t(fine ? (v <= 2 ? v : v <= 4 ? 3 : 4) : std::min(2, v));
        for (int v = 0; v < 64; ++v)
            sumClass_[size_t(v)] = uint8_t(fine ? (v == 0   ? 0
                                                   : v <= 2 ? 1
                                                   : v <= 6 ? 2
                                                            : 3)
                                                : (v == 0   ? 0
                                                   : v <= 2 ? 1
                                                            : 2));
    }
    // Band, the two magnitudes coded before in the block, and the neighbours' class at this
    // position.
    int magContext(int z, const int* idx, int nb) const {
        const int a = z >= 1 ? std::abs(idx[z - 1]) : 0, b = z >= 2 ? std::abs(idx[z - 2]) : 0;
        // Coder 3: s <= 2: s, s <= 4: 3, else 4; coders 1 and 2: min(2, s).
        const int l = localClass_[size_t(std::min(a + b, 7))];
        return (band(z) * locals + l) * neighbours + nb;
    }
    // A sum of magnitudes (each capped at magnitudeCap()) as a neighbour or reference class:
    // coder 3: 0, 1-2, 3-6, 7+; coders 1 and 2: 0, 1-2, 3+.
    int sumClass(int s) const { return sumClass_[size_t(std::min(s, 63))]; }
    int magIndex(int context, int reference, int component) const {
        return (context * references + reference) * components + component;
    }
    int lastIndex(int neighbours, int reference, int component) const {
        return (component * lastReferences + reference) * lastNeighbours + neighbours;
    }
    int lastMagIndex(int z, int component) const { return component * kBands + band(z); }

private:
    std::array<uint8_t, 8> localClass_{};
    std::array<uint8_t, 64> sumClass_{};
};

int componentClass(int c) {
    return c == 0 ? 0 : c == 1 ? 1 : c <= 3 ? 2 : c <= 7 ? 3 : c <= 15 ? 4 : 5;
}

// What a coded plane leaves for the next component's contexts: per 8x8 block its last position
// (-1: not coded) and its magnitudes capped at 3, in zigzag order.
struct PlaneTrace {
    std::vector<int8_t> last;
    std::vector<uint8_t> mags;
    std::vector<int8_t> signs; // plane coder 3: -1, 0 or 1 per zigzag position
    int cap = 3;
    void reset(size_t blocks) {
        last.assign(blocks, -1);
        mags.assign(blocks * 64, 0);
        signs.assign(blocks * 64, 0);
    }
    int sign(size_t b, int z) const { return signs[b * 64 + size_t(z)]; }
    // The sum of the magnitudes at z - 1, z and z + 1 of block b.
    int magSum(size_t b, int z) const {
        const uint8_t* m = mags.data() + b * 64;
        return m[z] + (z >= 1 ? m[z - 1] : 0) + (z < 63 ? m[z + 1] : 0);
    }
    int lastClass(size_t b) const {
        const int l = last[b];
        return l <= 0 ? 0 : l <= 3 ? 1 : l <= 10 ? 2 : l <= 27 ? 3 : 4;
    }
    void set(size_t b, const int* idx, int lastPos) {
        last[b] = int8_t(lastPos);
        uint8_t* m = mags.data() + b * 64;
        int8_t* sg = signs.data() + b * 64;
        for (int z = 0; z < lastPos; ++z) {
            m[z] = uint8_t(std::min(std::abs(idx[z]), cap));
            sg[z] = int8_t((idx[z] > 0) - (idx[z] < 0));
        }
        std::fill(m + lastPos, m + 64, uint8_t(0));
        std::fill(sg + lastPos, sg + 64, int8_t(0));
    }
};

Status checkPlane(int w, int h, const std::vector<float>& steps) {
    if (w <= 0 || h <= 0 || w % 8 || h % 8 || w > (1 << 16) || h > (1 << 16))
        return Status::error(ErrorCode::InvalidArgument,
                             "rd plane: size " + std::to_string(w) + "x" + std::to_string(h) +
                                 " is not a positive multiple of 8 (at most 65536)");
    if (steps.size() != size_t(w / 8) * size_t(h / 8))
        return Status::error(ErrorCode::InvalidArgument, "rd plane: one step per 8x8 block needed");
    return Status::ok();
}

Status checkCoding(int w, int h, const PlaneSetCoding& coding) {
    if (coding.coder != 2 && coding.coder != 3)
        return Status::error(ErrorCode::InvalidArgument,
                             "rd plane set: unknown plane coder " + std::to_string(coding.coder));
    if (!coding.dcShared.empty() && coding.dcShared.size() != size_t(w / 8) * size_t(h / 8))
        return Status::error(ErrorCode::InvalidArgument,
                             "rd plane set: one DC sharing flag per 8x8 block needed");
    return Status::ok();
}

// The DC prediction of block (bx, by) from its coded left and upper neighbours in its group.
class DcPredictor {
public:
    // shared (optional, per block): blocks whose DCs predict each other across group borders.
    DcPredictor(int bw, int bh, int group, int cap, const std::vector<uint8_t>* shared)
        : bw_(bw), group_(group), cap_(cap), shared_(shared), dc_(size_t(bw) * bh, 0.0f),
          coded_(size_t(bw) * bh, 0), nonzero_(size_t(bw) * bh, 0), mags_(size_t(bw) * bh * 64, 0) {
    }
    float predict(int bx, int by) const {
        float sum = 0;
        int n = 0;
        if (bx > 0 && (same(bx - 1, bx) || shares(at(bx - 1, by), at(bx, by))) &&
            coded_[at(bx - 1, by)]) {
            sum += dc_[at(bx - 1, by)];
            ++n;
        }
        if (by > 0 && (same(by - 1, by) || shares(at(bx, by - 1), at(bx, by))) &&
            coded_[at(bx, by - 1)]) {
            sum += dc_[at(bx, by - 1)];
            ++n;
        }
        return n ? sum / float(n) : 0.0f;
    }
    void set(int bx, int by, float dc, int last) {
        dc_[at(bx, by)] = dc;
        coded_[at(bx, by)] = 1;
        nonzero_[at(bx, by)] = uint8_t(last);
    }
    // The magnitudes a block coded (capped at 2), per zigzag position, for its neighbours'
    // contexts.
    void setMagnitudes(int bx, int by, const int* idx, int last) {
        uint8_t* m = mags_.data() + at(bx, by) * 64;
        std::fill_n(m, 64, uint8_t(0));
        for (int z = 0; z < last; ++z)
            m[z] = uint8_t(std::min(std::abs(idx[z]), cap_));
    }
    // How large the coefficient at zigzag position z was in the left and upper blocks (the sum
    // of their capped magnitudes).
    int neighbourSum(int bx, int by, int z) const {
        int n = 0;
        if (bx > 0)
            n += mags_[at(bx - 1, by) * 64 + size_t(z)];
        if (by > 0)
            n += mags_[at(bx, by - 1) * 64 + size_t(z)];
        return n;
    }
    // Neighbours with coefficients: the context of the block's "last" symbol.
    int lastContext(int bx, int by, bool fine) const {
        if (fine) { // plane coder 3: the sum of their last positions, in 6 classes
            const int s =
                (bx > 0 ? nonzero_[at(bx - 1, by)] : 0) + (by > 0 ? nonzero_[at(bx, by - 1)] : 0);
            return s == 0 ? 0 : s <= 4 ? 1 : s <= 12 ? 2 : s <= 30 ? 3 : s <= 60 ? 4 : 5;
        }
        return (bx > 0 && nonzero_[at(bx - 1, by)]) + (by > 0 && nonzero_[at(bx, by - 1)]);
    }

private:
    int bw_, group_, cap_;
    const std::vector<uint8_t>* shared_;
    std::vector<float> dc_;
    std::vector<uint8_t> coded_, nonzero_, mags_;
    size_t at(int x, int y) const { return size_t(y) * size_t(bw_) + size_t(x); }
    bool same(int a, int b) const { return group_ <= 0 || a / group_ == b / group_; }
    bool shares(size_t a, size_t b) const { return shared_ && (*shared_)[a] && (*shared_)[b]; }
};

// The model indices of one 8x8 block: its last symbol's, and per zigzag position the
// magnitude's from the indices before it, the neighbours and the reference (the previous
// component's trace, or none).
struct BlockContexts {
    const PlaneModels& models;
    const DcPredictor& dcp;
    const PlaneTrace* ref; // null, or unused by these models
    int bx, by, component;
    size_t b;
    int last;
    BlockContexts(const PlaneModels& m, const DcPredictor& d, int x, int y, size_t block, int comp,
                  const PlaneTrace* reference)
        : models(m), dcp(d), ref(m.references > 1 ? reference : nullptr), bx(x), by(y),
          component(comp), b(block),
          last(m.lastIndex(d.lastContext(x, y, m.fine), ref ? ref->lastClass(block) : 0, comp)) {}
    // Plane coder 3: the model of the sign at z.
    AdaptiveModel& sign(PlaneModels& m, int z) const {
        return m.signs[size_t(PlaneModels::signIndex(ref ? ref->sign(b, z) : 0, z))];
    }
    int magnitude(int z, const int* idx) const {
        return models.magIndex(
            models.magContext(z, idx, models.sumClass(dcp.neighbourSum(bx, by, z))),
            ref ? models.sumClass(ref->magSum(b, z)) : 0, component);
    }
};

// The decoder's block from its indices (both sides): the DC and magnitudes its neighbours and
// the next component see, and (px, optional) its 8x8 values.
void reconstructBlock(const int* idx, int last, double step, float pred, DcPredictor& dcp, int bx,
                      int by, PlaneTrace* trace, size_t b, float* px) {
    float g[64] = {};
    for (int z = 0; z < last; ++z)
        g[kZigzag[size_t(z)]] = float(dequantise(idx[z], z > 0 ? kPlaneShrink : 0.0) * step);
    g[0] += pred;
    dcp.set(bx, by, g[0], last);
    dcp.setMagnitudes(bx, by, idx, last);
    if (trace)
        trace->set(b, idx, last);
    if (px)
        inverseDct8x8(g, px);
}

// Rate-distortion optimised quantisation of one 8x8 block (zigzag order; a: |value| / step,
// neg: its sign). Every index is chosen among round(a), round(a) - 1 and 0 (from 2) by the
// squared error in steps^2 plus lambda times its bits in the models as they stand (the contexts
// from the indices chosen before it), then the last position (0: nothing coded, the whole block
// zero) by the same cost over every position that ends in a nonzero index. Returns the last
// position; idx holds the indices, zero from there on.
int rdoQuantise(const double* a, const bool* neg, const PlaneModels& models,
                const BlockContexts& ctx, int component, double lambda, int* idx, int* contexts) {
    std::fill_n(idx, 64, 0);
    int last0 = 0;
    int rounded[64]; // round(a): a >= 0 (no sign), no dead zone
    rdDeadZoneIndices(a, a, 0.0, 0.0, rounded);
    uint32_t q0[64];
    for (int z = 0; z < 64; ++z) {
        q0[z] = uint32_t(rounded[z]);
        if (q0[z])
            last0 = z + 1;
    }
    if (last0 == 0)
        return 0;
    double dSel[64], rSel[64], rEnd[64], zeroAfter[65]; // rEnd: the magnitude chosen
    for (int z = 0; z < last0; ++z) {
        const int cx = ctx.magnitude(z, idx);
        contexts[z] = cx;
        const double lt = models.mag.logTotal(cx);
        const uint32_t hi = q0[z];
        uint32_t best = 0;
        double bestJ = 1e300, bestD = 0, bestR = 0;
        const uint32_t cand[3] = {hi, hi - 1, 0};
        const int n = hi == 0 ? 1 : hi == 2 ? 3 : 2;
        for (int t = 0; t < n; ++t) {
            const uint32_t c = cand[t];
            const double e = a[z] - double(c);
            const double r = models.mag.cost(cx, c, lt) + (c ? 1.0 : 0.0);
            const double j = e * e + lambda * r;
            if (j < bestJ) {
                bestJ = j;
                best = c;
                bestD = e * e;
                bestR = r;
            }
        }
        idx[z] = neg[z] ? -int(best) : int(best);
        dSel[z] = bestD;
        rSel[z] = bestR;
        rEnd[z] = best;
    }
    zeroAfter[last0] = 0;
    for (int z = last0 - 1; z >= 0; --z)
        zeroAfter[z] = zeroAfter[z + 1] + a[z] * a[z];
    const AdaptiveModel& lm = models.last[size_t(ctx.last)];
    const double lmTotal = fastLog2(lm.total());
    int bestL = 0;
    double bestJ = zeroAfter[0] + lambda * (lmTotal - fastLog2(lm.frequency(0)));
    double pd = 0, pr = 0; // error and bits of positions < L - 1 as chosen
    for (int L = 1; L <= last0; ++L) {
        const int z = L - 1;
        if (idx[z] != 0) {
            // Ending here: the last symbol and this magnitude - 1 in the last-magnitude model.
            const double end =
                models.lastMag.cost(models.lastMagIndex(z, component), uint32_t(rEnd[z]) - 1) +
                1.0 + lmTotal - fastLog2(lm.frequency(L));
            const double j = pd + dSel[z] + zeroAfter[L] + lambda * (pr + end);
            if (j < bestJ) {
                bestJ = j;
                bestL = L;
            }
        }
        pd += dSel[z];
        pr += rSel[z];
    }
    for (int z = bestL; z < 64; ++z)
        idx[z] = 0;
    return bestL;
}

// Codes one plane into `enc` with `models` (component: its class; ref: the previous
// component's trace, or null; trace: filled for the next component, when given).
template <class E>
Status encodePlaneInto(E& enc, PlaneModels& models, const float* plane, int w, int h,
                       const std::vector<float>& steps, int dcGroup, const RdQuantiser& q,
                       int component, const PlaneTrace* ref, PlaneTrace* trace,
                       std::vector<float>* recon, std::vector<double>* bitsPerBlock) {
    const int bw = w / 8, bh = h / 8;
    if (recon)
        recon->assign(size_t(w) * h, 0.0f);
    if (bitsPerBlock)
        bitsPerBlock->assign(steps.size(), 0.0);
    if (trace) {
        trace->reset(steps.size());
        trace->cap = models.fine ? 15 : 3;
    }
    DcPredictor dcp(bw, bh, dcGroup, models.fine ? 15 : 2, models.dcShared);
    for (int by = 0; by < bh; ++by)
        for (int bx = 0; bx < bw; ++bx) {
            const size_t b = size_t(by) * bw + bx;
            const double step = steps[b];
            if (!(step > 0))
                continue;
            float in[64], f[64];
            for (int y = 0; y < 8; ++y)
                std::copy_n(plane + size_t(by * 8 + y) * w + size_t(bx) * 8, 8, in + y * 8);
            forwardDct8x8(in, f);
            const float pred = dcp.predict(bx, by);
            const BlockContexts ctx(models, dcp, bx, by, b, component, ref);
            int idx[64];
            double a[64];
            bool neg[64];
            double v[64];
            v[0] = double(f[0]) - pred;
            for (int z = 1; z < 64; ++z)
                v[z] = double(f[kZigzag[size_t(z)]]);
            if (!rdScaleBlock(v, step, a, neg))
                return Status::error(ErrorCode::InvalidArgument,
                                     "rd plane: a value is NaN or infinite");
            int last = 0;
            int contexts[64]; // the magnitudes' models, as rdoQuantise found them
            bool haveContexts = false;
            if (q.rdoq) {
                last = rdoQuantise(a, neg, models, ctx, component, q.rdoLambda, idx, contexts);
                haveContexts = true;
            } else {
                rdDeadZoneIndices(v, a, q.dcOffset, q.acOffset, idx);
                last = 64;
                while (last > 0 && idx[last - 1] == 0)
                    --last;
                // Trailing +-1s that cost more (lambda * bits) than the error they remove.
                while (last > 1 && std::abs(idx[last - 1]) == 1) {
                    int prev = last - 2;
                    while (prev >= 0 && idx[prev] == 0)
                        --prev;
                    const double gain = 2.0 * a[last - 1] - 1.0; // error added by zeroing it
                    const double bits = 3.0 + 0.5 * double(last - 2 - prev);
                    if (gain >= q.lambda * bits)
                        break;
                    idx[last - 1] = 0;
                    last = prev + 1;
                }
            }
            double bits = 0;
            AdaptiveModel& lm = models.last[size_t(ctx.last)];
            bits += modelCost(lm, last);
            lm.encode(enc, last);
            for (int z = 0; z < last; ++z) {
                const uint32_t m = uint32_t(std::abs(idx[z]));
                if (z == last - 1)
                    bits += models.lastMag.encode(enc, models.lastMagIndex(z, component), m - 1);
                else
                    bits += models.mag.encode(
                        enc, haveContexts ? contexts[z] : ctx.magnitude(z, idx), m);
                if (m && models.fine) {
                    AdaptiveModel& sm = ctx.sign(models, z);
                    bits += modelCost(sm, idx[z] < 0);
                    sm.encode(enc, idx[z] < 0);
                } else if (m) {
                    encodeBypass(enc, idx[z] < 0);
                    bits += 1;
                }
            }
            float px[64];
            reconstructBlock(idx, last, step, pred, dcp, bx, by, trace, b, recon ? px : nullptr);
            if (bitsPerBlock)
                (*bitsPerBlock)[b] = bits;
            if (recon) {
                for (int y = 0; y < 8; ++y)
                    std::copy_n(px + y * 8, 8,
                                recon->data() + size_t(by * 8 + y) * w + size_t(bx) * 8);
            }
        }
    return Status::ok();
}

Status decodePlaneFrom(RangeDecoder& dec, PlaneModels& models, int w, int h,
                       const std::vector<float>& steps, int dcGroup, int component,
                       const PlaneTrace* ref, PlaneTrace* trace, float* out, size_t stride) {
    const int bw = w / 8, bh = h / 8;
    DcPredictor dcp(bw, bh, dcGroup, models.fine ? 15 : 2, models.dcShared);
    if (trace) {
        trace->reset(steps.size());
        trace->cap = models.fine ? 15 : 3;
    }
    auto corrupt = [] {
        return Status::error(ErrorCode::FormatError, "rd plane: stream is corrupt or truncated");
    };
    for (int by = 0; by < bh; ++by)
        for (int bx = 0; bx < bw; ++bx) {
            const size_t b = size_t(by) * bw + bx;
            float* dst = out + size_t(by * 8) * stride + size_t(bx) * 8;
            const double step = steps[b];
            if (!(step > 0)) {
                for (int y = 0; y < 8; ++y)
                    std::fill_n(dst + size_t(y) * stride, 8, 0.0f);
                continue;
            }
            const float pred = dcp.predict(bx, by);
            const BlockContexts ctx(models, dcp, bx, by, b, component, ref);
            const int last = models.last[size_t(ctx.last)].decode(dec);
            if (last < 0)
                return corrupt();
            int idx[64] = {};
            for (int z = 0; z < last; ++z) {
                uint32_t m = 0;
                if (z == last - 1) {
                    if (!models.lastMag.decode(dec, models.lastMagIndex(z, component), m) ||
                        m >= uint32_t(kMaxIndex))
                        return corrupt();
                    ++m;
                } else if (!models.mag.decode(dec, ctx.magnitude(z, idx), m) ||
                           m > uint32_t(kMaxIndex)) {
                    return corrupt();
                }
                int v = int(m);
                if (m && models.fine) {
                    const int sign = ctx.sign(models, z).decode(dec);
                    if (sign < 0)
                        return corrupt();
                    if (sign)
                        v = -v;
                } else if (m) {
                    uint32_t sign = 0;
                    if (!decodeBypass(dec, sign))
                        return corrupt();
                    if (sign)
                        v = -v;
                }
                idx[z] = v;
            }
            float px[64];
            reconstructBlock(idx, last, step, pred, dcp, bx, by, trace, b, px);
            for (int y = 0; y < 8; ++y)
                std::copy_n(px + y * 8, 8, dst + size_t(y) * stride);
        }
    if (dec.failed())
        return corrupt();
    return Status::ok();
}

} // namespace

bool anyCoded(const std::vector<float>& steps) {
    for (float s : steps)
        if (s > 0)
            return true;
    return false;
}

Status encodeRdPlane(const float* plane, int w, int h, const std::vector<float>& steps, int dcGroup,
                     const RdQuantiser& q, ByteWriter& out, std::vector<float>* recon,
                     std::vector<double>* bitsPerBlock) {
    RELUME_TRY(checkPlane(w, h, steps));
    RangeEncoder enc;
    PlaneModels models(false, false);
    RELUME_TRY(encodePlaneInto(enc, models, plane, w, h, steps, dcGroup, q, 0, nullptr, nullptr,
                               recon, bitsPerBlock));
    out.blob(enc.finish());
    return Status::ok();
}

Status estimateRdPlane(const float* plane, int w, int h, const std::vector<float>& steps,
                       int dcGroup, const RdQuantiser& q, std::vector<float>* recon,
                       std::vector<double>* bitsPerBlock) {
    RELUME_TRY(checkPlane(w, h, steps));
    NoStream enc;
    PlaneModels models(false, false);
    return encodePlaneInto(enc, models, plane, w, h, steps, dcGroup, q, 0, nullptr, nullptr, recon,
                           bitsPerBlock);
}

Status decodeRdPlane(ByteReader& in, int w, int h, const std::vector<float>& steps, int dcGroup,
                     float* out, size_t stride) {
    RELUME_TRY(checkPlane(w, h, steps));
    const std::span<const uint8_t> stream = in.blob();
    if (in.failed())
        return Status::error(ErrorCode::FormatError,
                             "rd plane: coded stream length exceeds the remaining data");
    RangeDecoder dec(stream.data(), stream.size());
    PlaneModels models(false, false);
    return decodePlaneFrom(dec, models, w, h, steps, dcGroup, 0, nullptr, nullptr, out, stride);
}

Status encodeRdPlaneSet(const std::vector<const float*>& planes, int w, int h,
                        const std::vector<std::vector<float>>& steps, int dcGroup,
                        const RdQuantiser& q, ByteWriter& out,
                        std::vector<std::vector<float>>* recon,
                        std::vector<std::vector<double>>* bitsPerBlock,
                        const PlaneSetCoding& coding) {
    if (planes.size() != steps.size())
        return Status::error(ErrorCode::InvalidArgument, "rd plane set: one step list per plane");
    RELUME_TRY(checkCoding(w, h, coding));
    if (recon)
        recon->assign(planes.size(), {});
    if (bitsPerBlock)
        bitsPerBlock->assign(planes.size(), {});
    RangeEncoder enc;
    PlaneModels models(true, coding.coder == 3);
    if (coding.coder == 3 && !coding.dcShared.empty())
        models.dcShared = &coding.dcShared;
    PlaneTrace traces[2];
    const PlaneTrace* ref = nullptr;
    for (size_t i = 0; i < planes.size(); ++i) {
        RELUME_TRY(checkPlane(w, h, steps[i]));
        if (!anyCoded(steps[i])) {
            ref = nullptr;
            if (bitsPerBlock)
                (*bitsPerBlock)[i].assign(steps[i].size(), 0.0);
            continue;
        }
        if (!planes[i])
            return Status::error(ErrorCode::InvalidArgument, "rd plane set: plane " +
                                                                 std::to_string(i) +
                                                                 " has steps but no values");
        PlaneTrace& trace = traces[i % 2];
        RELUME_TRY(encodePlaneInto(
            enc, models, planes[i], w, h, steps[i], dcGroup, q, componentClass(int(i)), ref, &trace,
            recon ? &(*recon)[i] : nullptr, bitsPerBlock ? &(*bitsPerBlock)[i] : nullptr));
        ref = &trace;
    }
    out.blob(enc.finish());
    return Status::ok();
}

Status decodeRdPlaneSet(ByteReader& in, int w, int h, const std::vector<std::vector<float>>& steps,
                        int dcGroup, const std::vector<float*>& out, size_t stride,
                        const PlaneSetCoding& coding,
                        const std::function<void(size_t)>& planeDone) {
    if (out.size() != steps.size())
        return Status::error(ErrorCode::InvalidArgument, "rd plane set: one step list per plane");
    RELUME_TRY(checkCoding(w, h, coding));
    const std::span<const uint8_t> stream = in.blob();
    if (in.failed())
        return Status::error(ErrorCode::FormatError,
                             "rd plane set: coded stream length exceeds the remaining data");
    RangeDecoder dec(stream.data(), stream.size());
    PlaneModels models(true, coding.coder == 3);
    if (coding.coder == 3 && !coding.dcShared.empty())
        models.dcShared = &coding.dcShared;
    PlaneTrace traces[2];
    const PlaneTrace* ref = nullptr;
    for (size_t i = 0; i < steps.size(); ++i) {
        RELUME_TRY(checkPlane(w, h, steps[i]));
        if (!anyCoded(steps[i])) {
            ref = nullptr;
            for (int y = 0; y < h; ++y)
                std::fill_n(out[i] + size_t(y) * stride, w, 0.0f);
            if (planeDone)
                planeDone(i);
            continue;
        }
        PlaneTrace& trace = traces[i % 2];
        const Status s = decodePlaneFrom(dec, models, w, h, steps[i], dcGroup,
                                         componentClass(int(i)), ref, &trace, out[i], stride);
        if (!s)
            return Status::error(s.code(), "plane " + std::to_string(i) + ": " + s.message());
        if (planeDone)
            planeDone(i);
        ref = &trace;
    }
    return Status::ok();
}

namespace {

// Coder 2's weights for the sample at direction d0 from its coded neighbours nb[0..n) (nearest
// first, at distances dist = 1 - cos): the weighted least-squares fit of a + b u + c v, (u, v)
// the neighbours' coordinates in the tangent plane at d0, evaluated at d0; each neighbour
// weighted 1 / (dist + 1e-4)^3. False where the fit is ill-posed (fewer than 3 neighbours,
// nearly collinear ones: the determinant of the normalised normal matrix <= kMinFitDet) or its
// gain sum |w| exceeds kMaxFitGain (an extrapolation that would amplify the neighbours'
// quantisation error).
constexpr int kFitUsed = LightPath::kFitNeighbours;
constexpr double kMaxFitGain = 3.0;
constexpr double kMinFitDet = 1e-3;

bool fitWeights(const Eigen::Vector3d& d0, const std::vector<Eigen::Vector3d>& directions,
                const int* nb, const double* dist, int n, double* w) {
    n = std::min(n, kFitUsed);
    if (n < 3)
        return false;
    // A tangent basis at d0: e1 normal to d0 and to the axis least aligned with it.
    Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
    if (std::abs(d0.y()) < std::abs(d0.x()) && std::abs(d0.y()) <= std::abs(d0.z()))
        axis = Eigen::Vector3d::UnitY();
    else if (std::abs(d0.z()) < std::abs(d0.x()) && std::abs(d0.z()) < std::abs(d0.y()))
        axis = Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d e1 = d0.cross(axis).normalized(), e2 = d0.cross(e1);
    double u[LightPath::kFitNeighbours], v[LightPath::kFitNeighbours],
        om[LightPath::kFitNeighbours];
    double sw = 0, r2 = 0;
    for (int s = 0; s < n; ++s) {
        const Eigen::Vector3d& d = directions[size_t(nb[s])];
        u[s] = d.dot(e1);
        v[s] = d.dot(e2);
        const double e = dist[s] + 1e-4;
        om[s] = 1.0 / (e * e * e);
        sw += om[s];
        r2 += om[s] * (u[s] * u[s] + v[s] * v[s]);
    }
    if (!(r2 > 0))
        return false;
    const double scale = 1.0 / std::sqrt(r2 / sw);
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    for (int s = 0; s < n; ++s) {
        om[s] /= sw;
        u[s] *= scale;
        v[s] *= scale;
        const Eigen::Vector3d x(1.0, u[s], v[s]);
        M += om[s] * x * x.transpose();
    }
    if (!(M.determinant() > kMinFitDet))
        return false;
    const Eigen::Vector3d g = M.inverse().col(0);
    double gain = 0;
    for (int s = 0; s < n; ++s) {
        w[s] = om[s] * (g[0] + g[1] * u[s] + g[2] * v[s]);
        gain += std::abs(w[s]);
    }
    return gain <= kMaxFitGain;
}

} // namespace

LightPath makeLightPath(const std::vector<Eigen::Vector3d>& directions, int coder) {
    const int n = int(directions.size());
    constexpr int K = LightPath::kNeighbours;
    constexpr int KF = LightPath::kFitNeighbours;
    const bool fit = coder == 2;
    LightPath p;
    p.coder = coder;
    std::array<int, K> none;
    none.fill(-1);
    std::array<int, KF> noneF;
    noneF.fill(-1);
    p.from.assign(size_t(n), none);
    p.weight.assign(size_t(n), std::array<double, K>{});
    if (fit) {
        p.fitFrom.assign(size_t(n), noneF);
        p.fitWeight.assign(size_t(n), std::array<double, KF>{});
    }
    if (n == 0)
        return p;
    // Past a few thousand samples the quadratic search is not worth it: file order, each sample
    // predicted from the one before.
    if (n > 4096) {
        for (int i = 0; i < n; ++i) {
            p.order.push_back(i);
            if (i > 0) {
                p.from[size_t(i)][0] = i - 1;
                p.weight[size_t(i)][0] = 1.0;
                if (fit) {
                    p.fitFrom[size_t(i)][0] = i - 1;
                    p.fitWeight[size_t(i)][0] = 1.0;
                }
            }
        }
        return p;
    }
    auto dist = [&](int a, int b) {
        return 1.0 - directions[size_t(a)].dot(directions[size_t(b)]);
    };
    int cur = 0;
    for (int i = 1; i < n; ++i)
        if (directions[size_t(i)].z() > directions[size_t(cur)].z())
            cur = i;
    std::vector<double> nearest(size_t(n), 1e300); // distance to the nearest coded sample
    std::vector<uint8_t> done(size_t(n), 0);
    const int keep = fit ? KF : K;
    for (int t = 0; t < n; ++t) {
        // The `keep` nearest coded samples, nearest first (ties to the one coded first); the
        // first K of them are coder 1's.
        std::array<int, KF> best = noneF;
        std::array<double, KF> bd;
        bd.fill(1e300);
        for (int j : p.order) {
            const double d = dist(j, cur);
            for (int s = 0; s < keep; ++s)
                if (d < bd[size_t(s)]) {
                    for (int u = keep - 1; u > s; --u) {
                        bd[size_t(u)] = bd[size_t(u - 1)];
                        best[size_t(u)] = best[size_t(u - 1)];
                    }
                    bd[size_t(s)] = d;
                    best[size_t(s)] = j;
                    break;
                }
        }
        double sum = 0;
        std::array<double, K> w{};
        for (int s = 0; s < K; ++s)
            if (best[size_t(s)] >= 0) {
                w[size_t(s)] = 1.0 / (bd[size_t(s)] + 1e-4);
                sum += w[size_t(s)];
            }
        for (int s = 0; s < K; ++s)
            w[size_t(s)] = sum > 0 ? w[size_t(s)] / sum : 0.0;
        for (int s = 0; s < K; ++s)
            p.from[size_t(cur)][size_t(s)] = best[size_t(s)];
        p.weight[size_t(cur)] = w;
        if (fit) {
            int count = 0;
            while (count < KF && best[size_t(count)] >= 0)
                ++count;
            std::array<double, KF> fw{};
            if (fitWeights(directions[size_t(cur)], directions, best.data(), bd.data(), count,
                           fw.data())) {
                p.fitFrom[size_t(cur)] = best;
                p.fitWeight[size_t(cur)] = fw;
            } else {
                for (int s = 0; s < K; ++s) {
                    p.fitFrom[size_t(cur)][size_t(s)] = best[size_t(s)];
                    p.fitWeight[size_t(cur)][size_t(s)] = w[size_t(s)];
                }
            }
        }
        p.order.push_back(cur);
        done[size_t(cur)] = 1;
        int next = -1;
        double far = -1;
        for (int j = 0; j < n; ++j) {
            if (done[size_t(j)])
                continue;
            nearest[size_t(j)] = std::min(nearest[size_t(j)], dist(j, cur));
            if (nearest[size_t(j)] > far) {
                far = nearest[size_t(j)];
                next = j;
            }
        }
        if (next < 0)
            break;
        cur = next;
    }
    return p;
}

namespace {

constexpr int kCoeffClasses = 4;
constexpr int kCoeffContexts = 4; // first sample; then the previous residual's magnitude 0, 1, 2+

int coeffContext(int contextClass, int t, uint32_t prev) {
    const int c = std::clamp(contextClass, 0, kCoeffClasses - 1);
    return c * kCoeffContexts + (t == 0 ? 0 : 1 + int(std::min<uint32_t>(prev, 2)));
}

// The coders walk one block's column of samples at a time and keep it in a column of their own
// (sample f at col[f]): every neighbour a prediction or a context reads lies in it, in a few
// cache lines, where the table's row-major layout (sample i of block j at i * blocks + j) would
// put each in a line of its own.

// Sample i's prediction from the reconstructed samples of its block it is predicted from.
double predict(const LightPath& path, int i, const float* col) {
    double p = 0;
    for (int s = 0; s < LightPath::kNeighbours; ++s) {
        const int f = path.from[size_t(i)][size_t(s)];
        if (f >= 0)
            p += path.weight[size_t(i)][size_t(s)] * col[f];
    }
    return p;
}

// The context of a residual: the largest residual magnitude among the samples it is predicted
// from (in the same block).
uint32_t residualContext(const LightPath& path, int i, const uint8_t* resid) {
    uint32_t m = 0;
    for (int s = 0; s < LightPath::kNeighbours; ++s) {
        const int f = path.from[size_t(i)][size_t(s)];
        if (f >= 0)
            m = std::max<uint32_t>(m, resid[f]);
    }
    return m;
}

Status checkTable(int samples, int blocks, const LightPath& path, double step) {
    if (samples <= 0 || blocks < 0 || path.order.size() != size_t(samples) ||
        path.from.size() != size_t(samples) || path.weight.size() != size_t(samples))
        return Status::error(ErrorCode::InvalidArgument, "rd coefficients: bad table or path");
    if (!(step > 0) || !std::isfinite(step))
        return Status::error(ErrorCode::InvalidArgument, "rd coefficients: step must be > 0");
    return Status::ok();
}

// Transform-coded columns (method 3): each block's column of m values over the lights, taken
// to the light basis (modes strongest first) and quantised with the same step. A magnitude's
// context: its mode's band (0, 1, 2-3, 4-7, ...), the magnitude of the mode before it in the
// column and of the same mode in the previous block's column.
constexpr int kTBands = 8;
int tBand(int u) {
    return std::min(int(std::bit_width(unsigned(u))), kTBands - 1);
}
int tContext(int contextClass, int u, uint32_t prev, uint32_t above) {
    const int c = std::clamp(contextClass, 0, kCoeffClasses - 1);
    return ((c * kTBands + tBand(u)) * 3 + int(std::min<uint32_t>(prev, 2))) * 3 +
           int(std::min<uint32_t>(above, 2));
}
constexpr int kTContexts = kCoeffClasses * kTBands * 9;

Status encodeTransformed(const float* table, int samples, int blocks, const Eigen::MatrixXd& W,
                         double step, int contextClass, const RdQuantiser& q, ByteWriter& out,
                         std::vector<float>* recon, std::vector<double>* bitsPerBlock) {
    const int m = samples;
    std::vector<float> rec(size_t(samples) * blocks, 0.0f);
    if (bitsPerBlock)
        bitsPerBlock->assign(size_t(blocks), 0.0);
    RangeEncoder enc;
    MagnitudeCoder coder(kTContexts);
    std::vector<uint8_t> above(size_t(m), 0);
    Eigen::VectorXd x(m), yq(m);
    for (int j = 0; j < blocks; ++j) {
        for (int i = 0; i < m; ++i) {
            x[i] = table[size_t(i) * blocks + j];
            if (!std::isfinite(x[i]))
                return Status::error(ErrorCode::InvalidArgument,
                                     "rd coefficients: a value is NaN or infinite");
        }
        const Eigen::VectorXd y = W.transpose() * x;
        uint32_t prev = 0;
        double bits = 0;
        for (int u = 0; u < m; ++u) {
            const int cx = tContext(contextClass, u, prev, above[size_t(u)]);
            const double a = std::abs(y[u]) / step;
            uint32_t mag = quantiseMagnitude(a, q.rdoq ? 0.0 : q.acOffset);
            if (q.rdoq && mag > 0) { // round(a) or one less (0 from 2), by error + lambda bits
                double bestJ = 1e300;
                uint32_t best = mag;
                const uint32_t cand[3] = {mag, mag - 1, 0};
                for (int t = 0; t < (mag == 2 ? 3 : 2); ++t) {
                    const double e = a - double(cand[t]);
                    const double jc =
                        e * e + q.rdoLambda * (coder.cost(cx, cand[t]) + (cand[t] ? 1.0 : 0.0));
                    if (jc < bestJ) {
                        bestJ = jc;
                        best = cand[t];
                    }
                }
                mag = best;
            }
            bits += coder.encode(enc, cx, mag);
            if (mag) {
                encodeBypass(enc, y[u] < 0);
                bits += 1;
            }
            yq[u] = dequantise(y[u] < 0 ? -int(mag) : int(mag), kCoeffShrink) * step;
            prev = mag;
            above[size_t(u)] = uint8_t(std::min<uint32_t>(mag, 255));
        }
        const Eigen::VectorXd xr = W * yq;
        for (int i = 0; i < m; ++i)
            rec[size_t(i) * blocks + j] = float(xr[i]);
        if (bitsPerBlock)
            (*bitsPerBlock)[size_t(j)] = bits;
    }
    out.blob(enc.finish());
    if (recon)
        *recon = std::move(rec);
    return Status::ok();
}

Status decodeTransformed(ByteReader& in, int samples, int blocks, const Eigen::MatrixXd& W,
                         double step, int contextClass, float* table) {
    const int m = samples;
    const std::span<const uint8_t> stream = in.blob();
    if (in.failed())
        return Status::error(ErrorCode::FormatError,
                             "rd coefficients: coded stream length exceeds the remaining data");
    RangeDecoder dec(stream.data(), stream.size());
    MagnitudeCoder coder(kTContexts);
    std::vector<uint8_t> above(size_t(m), 0);
    Eigen::VectorXd yq(m);
    for (int j = 0; j < blocks; ++j) {
        uint32_t prev = 0;
        for (int u = 0; u < m; ++u) {
            uint32_t mag = 0, sign = 0;
            if (!coder.decode(dec, tContext(contextClass, u, prev, above[size_t(u)]), mag) ||
                mag > uint32_t(kMaxIndex) || (mag && !decodeBypass(dec, sign)))
                return Status::error(ErrorCode::FormatError,
                                     "rd coefficients: stream is corrupt or truncated");
            yq[u] = dequantise(sign ? -int(mag) : int(mag), kCoeffShrink) * step;
            prev = mag;
            above[size_t(u)] = uint8_t(std::min<uint32_t>(mag, 255));
        }
        const Eigen::VectorXd xr = W * yq;
        for (int i = 0; i < m; ++i)
            table[size_t(i) * blocks + j] = float(xr[i]);
    }
    if (dec.failed())
        return Status::error(ErrorCode::FormatError,
                             "rd coefficients: stream is corrupt or truncated");
    return Status::ok();
}

// Coefficient coder 2: sample i's prediction in block j from coder 2's neighbours.
// col: the block's samples, sample f at col[f * stride].
double predictFit(const LightPath& path, int i, const float* col, size_t stride = 1) {
    double p = 0;
    const auto& from = path.fitFrom[size_t(i)];
    const auto& w = path.fitWeight[size_t(i)];
    for (int s = 0; s < LightPath::kFitNeighbours; ++s) {
        const int f = from[size_t(s)];
        if (f < 0)
            break;
        p += w[size_t(s)] * col[size_t(f) * stride];
    }
    return p;
}

// Coder 2's magnitude contexts (each component's stream has its own models), in one of two sets
// the stream's first bit names: fine (1), the level class min(bit_width(t), 11) / 2 (6 classes)
// times the sum of the residual magnitudes (each capped at 15) of the (up to) 6 nearest samples
// coded before in 8 classes (0, 1, 2, 3, 4-5, 6-8, 9-13, 14+); coarse (0), for short streams
// whose models would not learn so many contexts, that sum alone in 4 classes (0, 1-2, 3-6,
// 7+). The encoder writes the set that costs fewer bits (the reconstruction is the same). Signs:
// the fine set's in adaptive models (fitSignBase), the coarse set's bypass bits.
constexpr int kFitLevels = 12;
constexpr int kFitContexts = 6 * 8;
int fitLevel(int t) {
    return std::min(int(std::bit_width(unsigned(t))), kFitLevels - 1);
}
int fitContext(bool fine, int t, int nbSum) {
    if (!fine)
        return nbSum == 0 ? 0 : nbSum <= 2 ? 1 : nbSum <= 6 ? 2 : 3;
    const int nb = nbSum <= 3 ? nbSum : nbSum <= 5 ? 4 : nbSum <= 8 ? 5 : nbSum <= 13 ? 6 : 7;
    return fitLevel(t) / 2 * 8 + nb;
}
int fitNeighbourSum(const LightPath& path, int i, const uint8_t* resid) {
    int sum = 0;
    const auto& from = path.fitFrom[size_t(i)];
    for (int s = 0; s < kFitUsed; ++s) {
        const int f = from[size_t(s)];
        if (f < 0)
            break;
        sum += std::min<int>(resid[f], 15);
    }
    return sum;
}

// The predictions of level l are scaled by scale_l / kScaleOne (scale_l in 0..kScaleOne): a
// level whose samples the neighbours predict poorly (the mid levels of the weak components,
// nearly noise over the lights) is predicted less. In the stream after the context set's bit,
// for each level 1 .. fitLevel(samples - 1) the order reaches (level 0, the first sample, has no
// prediction): a bit 1 for scale kScaleOne, else a bit 0 and 4 bits of the scale, high first.
constexpr int kScaleOne = 16;
double encodeScales(RangeEncoder& enc, const std::array<int, kFitLevels>& scale, int samples) {
    double bits = 0;
    for (int l = 1; l <= fitLevel(samples - 1); ++l) {
        const int v = scale[size_t(l)];
        encodeBypass(enc, v == kScaleOne);
        bits += 1;
        if (v == kScaleOne)
            continue;
        for (int b = 3; b >= 0; --b)
            encodeBypass(enc, uint32_t(v >> b) & 1u);
        bits += 4;
    }
    return bits;
}
bool decodeScales(RangeDecoder& dec, std::array<int, kFitLevels>& scale, int samples) {
    scale.fill(kScaleOne);
    for (int l = 1; l <= fitLevel(samples - 1); ++l) {
        uint32_t one = 0;
        if (!decodeBypass(dec, one))
            return false;
        if (one)
            continue;
        uint32_t v = 0;
        for (int b = 0; b < 4; ++b) {
            uint32_t bit = 0;
            if (!decodeBypass(dec, bit))
                return false;
            v = (v << 1) | bit;
        }
        scale[size_t(l)] = int(v);
    }
    return true;
}

// The fine set's sign contexts: the sign of the sum of the signed residual indices (each clamped
// to -3..3) of the 3 nearest neighbours (-, 0, +), times whether the magnitude is 1 or more.
int fitSignBase(const LightPath& path, int i, const int8_t* signedResid) {
    int sum = 0;
    const auto& from = path.fitFrom[size_t(i)];
    for (int s = 0; s < LightPath::kNeighbours; ++s) {
        const int f = from[size_t(s)];
        if (f < 0)
            break;
        sum += signedResid[f];
    }
    return sum > 0 ? 4 : sum < 0 ? 0 : 2;
}
constexpr int kFitSignContexts = 6;
int8_t clampedIndex(int index) {
    return int8_t(std::clamp(index, -3, 3));
}

Status checkFitPath(int samples, const LightPath& path) {
    if (path.fitFrom.size() != size_t(samples) || path.fitWeight.size() != size_t(samples))
        return Status::error(ErrorCode::InvalidArgument, "rd coefficients: bad coder 2 path");
    return Status::ok();
}

Status encodeFit(const float* table, int samples, int blocks, const LightPath& path, double step,
                 const RdQuantiser& q, ByteWriter& out, std::vector<float>* recon,
                 std::vector<double>* bitsPerBlock) {
    RELUME_TRY(checkFitPath(samples, path));
    // The predictions' scale per level: the least-squares gain of the open-loop predictions
    // (from the values themselves), at most 1 (a larger gain, right for the values, amplifies
    // the quantisation error of the reconstructions the decoder predicts from).
    std::array<int, kFitLevels> scale;
    scale.fill(kScaleOne);
    {
        std::array<double, kFitLevels> num{}, den{};
        for (int t = 1; t < samples; ++t) {
            const int i = path.order[size_t(t)], l = fitLevel(t);
            for (int j = 0; j < blocks; ++j) {
                const double p = predictFit(path, i, table + j, size_t(blocks));
                num[size_t(l)] += double(table[size_t(i) * blocks + j]) * p;
                den[size_t(l)] += p * p;
            }
        }
        for (int l = 1; l < kFitLevels; ++l) {
            const double g = num[size_t(l)] / den[size_t(l)];
            if (den[size_t(l)] > 0 && std::isfinite(g))
                scale[size_t(l)] = int(std::clamp(std::lround(g * kScaleOne), 0L, long(kScaleOne)));
        }
    }
    // The closed loop once: the signed indices and each one's neighbour sum, in coding order.
    const size_t n = size_t(samples) * blocks;
    std::vector<float> rec(n, 0.0f);
    std::vector<int32_t> index(n);
    std::vector<uint8_t> nbSum(n);
    std::vector<uint8_t> signBase(n);
    std::vector<float> recCol(size_t(samples), 0.0f);
    std::vector<uint8_t> resid(size_t(samples), 0);
    std::vector<int8_t> signedResid(size_t(samples), 0);
    for (int j = 0; j < blocks; ++j) {
        std::fill(recCol.begin(), recCol.end(), 0.0f);
        std::fill(resid.begin(), resid.end(), uint8_t(0));
        std::fill(signedResid.begin(), signedResid.end(), int8_t(0));
        for (int t = 0; t < samples; ++t) {
            const int i = path.order[size_t(t)];
            const double p =
                scale[size_t(fitLevel(t))] * (1.0 / kScaleOne) * predictFit(path, i, recCol.data());
            const double r = double(table[size_t(i) * blocks + j]) - p;
            if (!std::isfinite(r))
                return Status::error(ErrorCode::InvalidArgument,
                                     "rd coefficients: a value is NaN or infinite");
            const uint32_t m = quantiseMagnitude(std::abs(r) / step, q.acOffset);
            const size_t at = size_t(j) * samples + size_t(t);
            nbSum[at] = uint8_t(fitNeighbourSum(path, i, resid.data()));
            signBase[at] = uint8_t(fitSignBase(path, i, signedResid.data()));
            index[at] = r < 0 ? -int32_t(m) : int32_t(m);
            recCol[size_t(i)] = float(p + dequantise(index[at], kCoeffShrink) * step);
            rec[size_t(i) * blocks + j] = recCol[size_t(i)];
            resid[size_t(i)] = uint8_t(std::min<uint32_t>(m, 255));
            signedResid[size_t(i)] = clampedIndex(index[at]);
        }
    }
    // Both context sets; the smaller stream is written.
    std::vector<uint8_t> best;
    std::vector<double> bestBits;
    for (const bool fine : {false, true}) { // coarse on a tie
        RangeEncoder enc;
        MagnitudeCoder coder(kFitContexts, true);
        std::vector<AdaptiveModel> signs(kFitSignContexts, AdaptiveModel(2, kIncrement));
        encodeBypass(enc, fine);
        std::vector<double> bits(size_t(blocks), 0.0);
        bits[0] = 1 + encodeScales(enc, scale, samples);
        for (int j = 0; j < blocks; ++j)
            for (int t = 0; t < samples; ++t) {
                const size_t at = size_t(j) * samples + size_t(t);
                const uint32_t m = uint32_t(std::abs(index[at]));
                bits[size_t(j)] += coder.encode(enc, fitContext(fine, t, nbSum[at]), m);
                if (m) {
                    if (fine) {
                        AdaptiveModel& sm = signs[size_t(signBase[at] + (m > 1))];
                        bits[size_t(j)] += modelCost(sm, index[at] < 0);
                        sm.encode(enc, index[at] < 0);
                    } else {
                        encodeBypass(enc, index[at] < 0);
                        bits[size_t(j)] += 1;
                    }
                }
            }
        std::vector<uint8_t> stream = enc.finish();
        if (best.empty() || stream.size() < best.size()) {
            best = std::move(stream);
            bestBits = std::move(bits);
        }
    }
    out.blob(best);
    if (bitsPerBlock)
        *bitsPerBlock = std::move(bestBits);
    if (recon)
        *recon = std::move(rec);
    return Status::ok();
}

Status decodeFit(ByteReader& in, int samples, int blocks, const LightPath& path, double step,
                 float* table) {
    RELUME_TRY(checkFitPath(samples, path));
    const std::span<const uint8_t> stream = in.blob();
    if (in.failed())
        return Status::error(ErrorCode::FormatError,
                             "rd coefficients: coded stream length exceeds the remaining data");
    RangeDecoder dec(stream.data(), stream.size());
    MagnitudeCoder coder(kFitContexts, true);
    std::vector<float> col(size_t(samples), 0.0f);
    std::vector<uint8_t> resid(size_t(samples), 0);
    std::array<int, kFitLevels> scale;
    std::vector<int8_t> signedResid(size_t(samples), 0);
    std::vector<AdaptiveModel> signs(kFitSignContexts, AdaptiveModel(2, kIncrement));
    uint32_t fine = 0;
    if (!decodeBypass(dec, fine) || !decodeScales(dec, scale, samples))
        return Status::error(ErrorCode::FormatError,
                             "rd coefficients: stream is corrupt or truncated");
    for (int j = 0; j < blocks; ++j) {
        std::fill(col.begin(), col.end(), 0.0f);
        std::fill(resid.begin(), resid.end(), uint8_t(0));
        std::fill(signedResid.begin(), signedResid.end(), int8_t(0));
        for (int t = 0; t < samples; ++t) {
            const int i = path.order[size_t(t)];
            const double p =
                scale[size_t(fitLevel(t))] * (1.0 / kScaleOne) * predictFit(path, i, col.data());
            uint32_t m = 0, sign = 0;
            const int cx = fitContext(fine != 0, t, fitNeighbourSum(path, i, resid.data()));
            bool ok = coder.decode(dec, cx, m) && m <= uint32_t(kMaxIndex);
            if (ok && m && fine) {
                const int v =
                    signs[size_t(fitSignBase(path, i, signedResid.data()) + (m > 1))].decode(dec);
                ok = v >= 0;
                sign = uint32_t(std::max(v, 0));
            } else if (ok && m) {
                ok = decodeBypass(dec, sign);
            }
            if (!ok)
                return Status::error(ErrorCode::FormatError,
                                     "rd coefficients: stream is corrupt or truncated");
            const int index = sign ? -int(m) : int(m);
            col[size_t(i)] = float(p + dequantise(index, kCoeffShrink) * step);
            resid[size_t(i)] = uint8_t(std::min<uint32_t>(m, 255));
            signedResid[size_t(i)] = clampedIndex(index);
        }
        for (int i = 0; i < samples; ++i)
            table[size_t(i) * blocks + j] = col[size_t(i)];
    }
    if (dec.failed())
        return Status::error(ErrorCode::FormatError,
                             "rd coefficients: stream is corrupt or truncated");
    return Status::ok();
}

} // namespace

Status encodeRdCoefficients(const float* table, int samples, int blocks, const LightPath& path,
                            double step, int contextClass, const RdQuantiser& q, ByteWriter& out,
                            std::vector<float>* recon, std::vector<double>* bitsPerBlock) {
    RELUME_TRY(checkTable(samples, blocks, path, step));
    if (path.transform)
        return encodeTransformed(table, samples, blocks, *path.transform, step, contextClass, q,
                                 out, recon, bitsPerBlock);
    if (path.coder == 2)
        return encodeFit(table, samples, blocks, path, step, q, out, recon, bitsPerBlock);
    std::vector<float> rec(size_t(samples) * blocks, 0.0f);
    if (bitsPerBlock)
        bitsPerBlock->assign(size_t(blocks), 0.0);
    RangeEncoder enc;
    MagnitudeCoder coder(kCoeffClasses * kCoeffContexts);
    std::vector<float> recCol(size_t(samples), 0.0f);
    std::vector<uint8_t> resid(size_t(samples), 0);
    for (int j = 0; j < blocks; ++j) {
        std::fill(recCol.begin(), recCol.end(), 0.0f);
        std::fill(resid.begin(), resid.end(), uint8_t(0));
        uint32_t prev = 0;
        double bits = 0;
        for (int t = 0; t < samples; ++t) {
            const int i = path.order[size_t(t)];
            const double p = predict(path, i, recCol.data());
            const double r = double(table[size_t(i) * blocks + j]) - p;
            if (!std::isfinite(r))
                return Status::error(ErrorCode::InvalidArgument,
                                     "rd coefficients: a value is NaN or infinite");
            const uint32_t m = quantiseMagnitude(std::abs(r) / step, q.acOffset);
            prev = residualContext(path, i, resid.data());
            bits += coder.encode(enc, coeffContext(contextClass, t, prev), m);
            if (m) {
                encodeBypass(enc, r < 0);
                bits += 1;
            }
            recCol[size_t(i)] =
                float(p + dequantise(r < 0 ? -int(m) : int(m), kCoeffShrink) * step);
            rec[size_t(i) * blocks + j] = recCol[size_t(i)];
            prev = m;
            resid[size_t(i)] = uint8_t(std::min<uint32_t>(m, 255));
        }
        if (bitsPerBlock)
            (*bitsPerBlock)[size_t(j)] = bits;
    }
    out.blob(enc.finish());
    if (recon)
        *recon = std::move(rec);
    return Status::ok();
}

Status decodeRdCoefficients(ByteReader& in, int samples, int blocks, const LightPath& path,
                            double step, int contextClass, float* table) {
    RELUME_TRY(checkTable(samples, blocks, path, step));
    if (path.transform)
        return decodeTransformed(in, samples, blocks, *path.transform, step, contextClass, table);
    if (path.coder == 2)
        return decodeFit(in, samples, blocks, path, step, table);
    const std::span<const uint8_t> stream = in.blob();
    if (in.failed())
        return Status::error(ErrorCode::FormatError,
                             "rd coefficients: coded stream length exceeds the remaining data");
    RangeDecoder dec(stream.data(), stream.size());
    MagnitudeCoder coder(kCoeffClasses * kCoeffContexts);
    std::vector<float> col(size_t(samples), 0.0f);
    std::vector<uint8_t> resid(size_t(samples), 0);
    for (int j = 0; j < blocks; ++j) {
        std::fill(col.begin(), col.end(), 0.0f);
        std::fill(resid.begin(), resid.end(), uint8_t(0));
        uint32_t prev = 0;
        for (int t = 0; t < samples; ++t) {
            const int i = path.order[size_t(t)];
            const double p = predict(path, i, col.data());
            uint32_t m = 0, sign = 0;
            prev = residualContext(path, i, resid.data());
            if (!coder.decode(dec, coeffContext(contextClass, t, prev), m) ||
                m > uint32_t(kMaxIndex) || (m && !decodeBypass(dec, sign)))
                return Status::error(ErrorCode::FormatError,
                                     "rd coefficients: stream is corrupt or truncated");
            col[size_t(i)] = float(p + dequantise(sign ? -int(m) : int(m), kCoeffShrink) * step);
            prev = m;
            resid[size_t(i)] = uint8_t(std::min<uint32_t>(m, 255));
        }
        for (int i = 0; i < samples; ++i)
            table[size_t(i) * blocks + j] = col[size_t(i)];
    }
    if (dec.failed())
        return Status::error(ErrorCode::FormatError,
                             "rd coefficients: stream is corrupt or truncated");
    return Status::ok();
}

} // namespace relume::detail
