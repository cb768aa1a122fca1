// Plane coding: 8x8 DCT, one source per frequency, bit allocation, Lloyd-Max per source, one
// adaptive model per source in one range-coded stream. Layout: CODED_STREAMS.md, "Plane".
#include "codec/plane_codec.h"

#include "codec/plane_codebook.h"

#include "codec/bit_allocation.h"
#include "codec/dct.h"
#include "codec/quantizers.h"
#include "codec/range_coder.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <string>

namespace relume {

namespace {

constexpr int kSources = 64;
// Pixels beyond this are rejected: their DCT coefficients stay far inside the decoder's bound.
constexpr float kMaxPixelMagnitude = 1e30f;

// Index models count from 1 with an increment of 1 (a Laplace estimator): Lloyd-Max indices are
// close to equiprobable and a source has few samples per level, so a fast-adapting model
// (larger increment) only adds noise. Measured on smooth, noisy and edge planes.
constexpr uint32_t kIndexIncrement = 1;

// Dequantises blocks and writes their inverse DCT into a plane. The encoder's reconstruction
// goes through here too, so it matches the decoder.
class BlockSynthesizer {
public:
    explicit BlockSynthesizer(const std::array<PlaneCodebook, kSources>& books) {
        for (int mu = 0; mu < kSources; ++mu) {
            const PlaneCodebook& b = books[size_t(mu)];
            base_[mu] = b.count == 0 ? 0.0f : b.levels[0]; // the constant (or a placeholder)
            if (b.count >= 2) {
                coded_[size_t(codedCount_)] = mu;
                levels_[size_t(codedCount_)] = b.levels.data();
                ++codedCount_;
            }
        }
    }
    int codedCount() const { return codedCount_; }
    // Coded source i (in mu order) takes level `index`.
    void set(int i, int index) { coef_[coded_[size_t(i)]] = levels_[size_t(i)][size_t(index)]; }
    // Starts a block: every source at its constant (0 when not sent).
    void begin() { std::copy_n(base_, kSources, coef_); }
    // The block's pixels at dst (rows `stride` floats apart).
    void write(float* dst, size_t stride) const {
        float pixels[64];
        inverseDct8x8(coef_, pixels);
        for (int y = 0; y < 8; ++y)
            std::copy_n(pixels + y * 8, 8, dst + size_t(y) * stride);
    }

private:
    float base_[kSources] = {};
    float coef_[kSources] = {};
    std::array<int, kSources> coded_{};
    std::array<const float*, kSources> levels_{};
    int codedCount_ = 0;
};

// Squared error of the samples with the designed levels (own) and what the rounded levels add.
void roundingError(std::span<const float> samples, const std::vector<float>& designed,
                   const std::vector<float>& rounded, double& own, double& extra) {
    const LloydMaxQuantizer q{designed};
    own = extra = 0;
    for (float x : samples) {
        const int i = q.quantize(x);
        const double e = double(x) - designed[size_t(i)];
        const double r = double(x) - rounded[size_t(i)];
        own += e * e;
        extra += r * r - e * e;
    }
}

Status checkSize(int w, int h) {
    if (w <= 0 || h <= 0 || w % 8 != 0 || h % 8 != 0 || w > (1 << 16) || h > (1 << 16))
        return Status::error(ErrorCode::InvalidArgument,
                             "plane: size " + std::to_string(w) + "x" + std::to_string(h) +
                                 " is not a positive multiple of 8 (at most 65536)");
    return Status::ok();
}

int levelsForRate(double rate) {
    if (rate >= 12)
        return kMaxCodebookLevels;
    return std::clamp(int(std::lround(std::exp2(rate))), 2, kMaxCodebookLevels);
}

// Source-major DCT coefficients: coef[mu * blocks + block], blocks in raster order.
std::vector<float> blockDct(const float* plane, int w, int h) {
    const int bw = w / 8, bh = h / 8;
    const size_t blocks = size_t(bw) * size_t(bh);
    std::vector<float> coef(size_t(kSources) * blocks);
    for (int by = 0; by < bh; ++by)
        for (int bx = 0; bx < bw; ++bx) {
            float in[64], freq[64];
            for (int y = 0; y < 8; ++y)
                std::copy_n(plane + size_t(by * 8 + y) * size_t(w) + size_t(bx) * 8, 8, in + y * 8);
            forwardDct8x8(in, freq);
            const size_t b = size_t(by) * size_t(bw) + size_t(bx);
            for (int mu = 0; mu < kSources; ++mu)
                coef[size_t(mu) * blocks + b] = freq[mu];
        }
    return coef;
}

// Mean and variance (about the mean) of every source. Below 1e-12 of the plane's energy a
// variance or squared mean is float rounding noise of the DCT (e.g. the AC of a constant
// plane) and is taken as 0.
void sourceStatistics(const std::vector<float>& coef, size_t blocks, const float* plane,
                      size_t pixels, std::array<double, kSources>& mean,
                      std::array<double, kSources>& variance) {
    double energy = 0;
    for (size_t i = 0; i < pixels; ++i)
        energy += double(plane[i]) * plane[i];
    const double negligible = 1e-12 * energy / double(pixels);
    for (int mu = 0; mu < kSources; ++mu) {
        const float* s = coef.data() + size_t(mu) * blocks;
        double sum = 0;
        for (size_t b = 0; b < blocks; ++b)
            sum += s[b];
        const double m = sum / double(blocks);
        double var = 0;
        for (size_t b = 0; b < blocks; ++b)
            var += (s[b] - m) * (s[b] - m);
        var /= double(blocks);
        mean[size_t(mu)] = m * m <= negligible ? 0 : m;
        variance[size_t(mu)] = var <= negligible ? 0 : var;
    }
}

} // namespace

Status encodePlane(const float* plane, int w, int h, double rate, ByteWriter& out,
                   std::vector<float>* reconstructed, PlaneStats* stats,
                   std::vector<double>* bitsPer8x8) {
    RELUME_TRY(checkSize(w, h));
    if (!plane)
        return Status::error(ErrorCode::InvalidArgument, "plane: no pixels given");
    if (!std::isfinite(rate) || rate < 0)
        return Status::error(ErrorCode::InvalidArgument,
                             "plane: rate " + std::to_string(rate) + " is not a finite rate >= 0");
    const size_t pixels = size_t(w) * size_t(h);
    for (size_t i = 0; i < pixels; ++i)
        if (!(std::abs(plane[i]) <= kMaxPixelMagnitude))
            return Status::error(ErrorCode::InvalidArgument,
                                 "plane: pixel " + std::to_string(i) +
                                     " is NaN, infinite or beyond 1e30 in magnitude");
    const int bw = w / 8, bh = h / 8;
    const size_t blocks = size_t(bw) * size_t(bh);
    const size_t startBytes = out.size();

    const std::vector<float> coef = blockDct(plane, w, h);
    std::array<double, kSources> mean{}, variance{}, alpha{};
    sourceStatistics(coef, blocks, plane, pixels, mean, variance);
    for (int mu = 0; mu < kSources; ++mu)
        alpha[size_t(mu)] = mu == 0 ? kAlphaGaussian : kAlphaLaplacian;
    const std::vector<double> rates = allocateBits(variance, alpha, rate);
    // The distortion every coded source is allotted (alpha sigma^2 2^-2R, equal for all of
    // them); a source not coded keeps its mean when that error exceeds a quarter of it.
    double allotted = 0;
    for (int mu = 0; mu < kSources; ++mu)
        if (rates[size_t(mu)] > 0) {
            allotted = alpha[size_t(mu)] * variance[size_t(mu)] * std::exp2(-2 * rates[size_t(mu)]);
            break;
        }

    std::array<PlaneCodebook, kSources> books;
    std::array<LloydMaxQuantizer, kSources> quantizers;
    std::array<std::vector<float>, kSources> designedLevels;
    std::array<double, kSources> own{}, extra{};
    double ownTotal = 0;
    int codedCount = 0;
    for (int mu = 0; mu < kSources; ++mu) {
        const double m = mean[size_t(mu)];
        std::vector<float>& designed = designedLevels[size_t(mu)];
        if (rates[size_t(mu)] > 0) {
            designed = designLloydMax({coef.data() + size_t(mu) * blocks, blocks},
                                      levelsForRate(rates[size_t(mu)]))
                           .levels;
        } else if (rate > 0 && m != 0 && m * m > 0.25 * allotted) {
            designed = {float(m)};
        }
        // Quantise with the stored (rounded) codebook, so the encoder sees what the decoder will.
        books[size_t(mu)] = makePlaneCodebook(designed);
        if (books[size_t(mu)].count >= 2) {
            roundingError({coef.data() + size_t(mu) * blocks, blocks}, designed,
                          books[size_t(mu)].levels, own[size_t(mu)], extra[size_t(mu)]);
            ownTotal += own[size_t(mu)];
            ++codedCount;
        }
    }
    // Levels are rounded to ~2.2% of each gap: harmless where gaps are even, but a level after
    // a wide gap (dark values beside a highlight, or 0 beside one bright pixel) moves by 2% of
    // that gap, with every sample it codes. A source whose rounding adds more error than the
    // plane's mean quantisation error per source sends its levels exactly instead.
    const double limit = ownTotal / std::max(codedCount, 1);
    for (int mu = 0; mu < kSources; ++mu) {
        if (books[size_t(mu)].count >= 2 && extra[size_t(mu)] > limit)
            books[size_t(mu)] = makeExactPlaneCodebook(designedLevels[size_t(mu)]);
        quantizers[size_t(mu)].levels = books[size_t(mu)].levels;
        writeCodebookHeader(out, books[size_t(mu)]);
    }

    RangeEncoder enc;
    ExpGolombModel stepModel = makeCodebookStepModel();
    std::vector<AdaptiveModel> models;
    std::vector<int> codedSources;
    for (int mu = 0; mu < kSources; ++mu)
        if (books[size_t(mu)].count >= 2) {
            encodeCodebookSteps(enc, stepModel, books[size_t(mu)]);
            models.emplace_back(books[size_t(mu)].count, kIndexIncrement);
            codedSources.push_back(mu);
        }
    const int coded = int(codedSources.size());
    // Indices, block-major; each coded source has its own adaptive model.
    if (bitsPer8x8 && bitsPer8x8->size() != blocks)
        bitsPer8x8->assign(blocks, 0.0);
    std::vector<float> recon(pixels);
    BlockSynthesizer synth(books);
    for (int by = 0; by < bh; ++by)
        for (int bx = 0; bx < bw; ++bx) {
            const size_t b = size_t(by) * size_t(bw) + size_t(bx);
            double bits = 0;
            synth.begin();
            for (size_t i = 0; i < codedSources.size(); ++i) {
                const int mu = codedSources[i];
                const int index = quantizers[size_t(mu)].quantize(coef[size_t(mu) * blocks + b]);
                if (bitsPer8x8)
                    bits += std::log2(double(models[i].total()) / models[i].frequency(index));
                models[i].encode(enc, index);
                synth.set(int(i), index);
            }
            if (bitsPer8x8)
                (*bitsPer8x8)[b] += bits;
            synth.write(recon.data() + size_t(by * 8) * size_t(w) + size_t(bx) * 8, size_t(w));
        }
    out.blob(enc.finish());

    if (stats) {
        double err = 0, energy = 0;
        for (size_t i = 0; i < pixels; ++i) {
            const double d = double(plane[i]) - recon[i];
            err += d * d;
            energy += double(plane[i]) * plane[i];
        }
        stats->rate = rate;
        stats->sourcesSent = coded;
        stats->bytes = out.size() - startBytes;
        stats->mse = err / double(pixels);
        stats->variance = energy / double(pixels);
    }
    if (reconstructed)
        *reconstructed = std::move(recon);
    return Status::ok();
}

namespace {

// Decodes a plane; block i (raster order) goes to destination(i): a pointer to its top-left
// pixel, rows `stride` floats apart, or nullptr to drop it (its indices are still read).
template <class Destination>
Status decodePlaneTo(ByteReader& in, int w, int h, size_t stride, Destination destination) {
    RELUME_TRY(checkSize(w, h));
    std::array<PlaneCodebook, kSources> books;
    for (int mu = 0; mu < kSources; ++mu)
        RELUME_TRY(readCodebookHeader(in, mu, books[size_t(mu)]));
    const std::span<const uint8_t> stream = in.blob();
    if (in.failed())
        return Status::error(ErrorCode::FormatError,
                             "plane: coded stream length exceeds the remaining data");

    RangeDecoder dec(stream.data(), stream.size());
    ExpGolombModel stepModel = makeCodebookStepModel();
    std::vector<AdaptiveModel> models;
    for (int mu = 0; mu < kSources; ++mu)
        if (books[size_t(mu)].count >= 2) {
            if (!decodeCodebookSteps(dec, stepModel, books[size_t(mu)]))
                return Status::error(ErrorCode::FormatError,
                                     "plane: source " + std::to_string(mu) +
                                         ": codebook is corrupt or truncated");
            models.emplace_back(books[size_t(mu)].count, kIndexIncrement);
        }
    BlockSynthesizer synth(books);
    const int coded = synth.codedCount();
    const int blocks = (w / 8) * (h / 8);
    for (int b = 0; b < blocks; ++b) {
        synth.begin();
        for (int i = 0; i < coded; ++i) {
            const int symbol = models[size_t(i)].decode(dec);
            if (symbol < 0)
                return Status::error(ErrorCode::FormatError,
                                     "plane: index stream is corrupt or truncated");
            synth.set(i, symbol);
        }
        if (float* dst = destination(b))
            synth.write(dst, stride);
    }
    return Status::ok();
}

} // namespace

Status decodePlane(ByteReader& in, int w, int h, float* out) {
    RELUME_TRY(checkSize(w, h));
    if (!out)
        return Status::error(ErrorCode::InvalidArgument, "plane: no output buffer given");
    const int bw = std::max(w / 8, 1);
    return decodePlaneTo(in, w, h, size_t(w), [&](int b) {
        return out + size_t(b / bw) * 8 * size_t(w) + size_t(b % bw) * 8;
    });
}

Status decodePlaneBlocks(ByteReader& in, int w, int h, std::span<const ptrdiff_t> offsets,
                         size_t stride, float* out) {
    RELUME_TRY(checkSize(w, h));
    if (!out)
        return Status::error(ErrorCode::InvalidArgument, "plane: no output buffer given");
    return decodePlaneTo(in, w, h, stride, [&](int b) -> float* {
        return size_t(b) < offsets.size() && offsets[size_t(b)] >= 0 ? out + offsets[size_t(b)]
                                                                     : nullptr;
    });
}

} // namespace relume
