// Plane coding: 8x8 DCT, one source per frequency, bit allocation, Lloyd-Max per source, one
// adaptive model per source in one range-coded stream. Layout: CODED_STREAMS.md, "Plane".
#include "relume/plane_codec.h"

#include "relume/bit_allocation.h"
#include "relume/dct.h"
#include "relume/quantizers.h"
#include "relume/range_coder.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace relume {

namespace {

constexpr int kSources = 64;
constexpr int kMaxLevels = 4096;
// Codebook levels are stored on a grid of (max - min) / ((L - 1) * kGridPerGap): a mean gap
// between levels is kGridPerGap grid steps, so deltas mostly fit one varint byte.
constexpr double kGridPerGap = 32;
constexpr uint32_t kMaxLevelDelta = 1u << 21; // three varint bytes

// A source's stored codebook, exactly as the decoder rebuilds it.
struct Codebook {
    int count = 0;             // 0: not sent (all zero); 1: constant; >= 2: coded indices
    std::vector<float> levels; // ascending
};

float gridLevel(float lo, float grid, uint64_t q) { return float(double(lo) + double(grid) * double(q)); }

void putVarint(ByteWriter& out, uint32_t v) {
    while (v >= 0x80) {
        out.u8(uint8_t(v | 0x80));
        v >>= 7;
    }
    out.u8(uint8_t(v));
}

uint32_t getVarint(ByteReader& in) {
    uint32_t v = 0;
    for (int shift = 0; shift < 21; shift += 7) {
        const uint8_t b = in.u8();
        v |= uint32_t(b & 0x7F) << shift;
        if (!(b & 0x80))
            return v;
    }
    in.fail(); // longer than any delta the encoder writes
    return 0;
}

// Rounds a designed codebook to its stored form and writes it.
Codebook storeCodebook(const std::vector<float>& designed, ByteWriter& out) {
    Codebook book;
    book.count = int(designed.size());
    out.u16(uint16_t(book.count));
    if (book.count == 1) {
        out.f32(designed[0]);
        book.levels = designed;
        return book;
    }
    const float lo = designed.front();
    const double span = double(designed.back()) - lo;
    float grid = float(span / ((book.count - 1) * kGridPerGap));
    if (!(grid > 0) || !std::isfinite(grid))
        grid = 0;
    out.f32(lo);
    out.f32(grid);
    uint32_t prev = 0;
    for (float level : designed) {
        uint32_t q = grid > 0 ? uint32_t(std::lround((double(level) - lo) / grid)) : 0;
        q = std::clamp(q, prev, prev + kMaxLevelDelta - 1);
        putVarint(out, q - prev);
        prev = q;
        book.levels.push_back(gridLevel(lo, grid, q));
    }
    return book;
}

Status readCodebook(ByteReader& in, int source, Codebook& book) {
    auto bad = [&](const std::string& what) {
        return Status::error(ErrorCode::FormatError,
                             "plane: source " + std::to_string(source) + ": " + what);
    };
    book.count = in.u16();
    book.levels.clear();
    if (in.failed())
        return bad("truncated codebook");
    if (book.count > kMaxLevels)
        return bad(std::to_string(book.count) + " levels (at most " + std::to_string(kMaxLevels) +
                   ")");
    if (book.count == 1) {
        const float v = in.f32();
        if (in.failed() || !std::isfinite(v))
            return bad("bad constant level");
        book.levels = {v};
    } else if (book.count >= 2) {
        const float lo = in.f32(), grid = in.f32();
        if (in.failed() || !std::isfinite(lo) || !std::isfinite(grid) || grid < 0)
            return bad("bad codebook scale");
        uint64_t q = 0; // at most 4096 deltas below 2^21: no overflow
        book.levels.resize(size_t(book.count));
        for (int i = 0; i < book.count; ++i) {
            q += getVarint(in);
            const float level = gridLevel(lo, grid, q);
            if (!std::isfinite(level))
                return bad("codebook level out of range");
            book.levels[size_t(i)] = level;
        }
        if (in.failed())
            return bad("truncated codebook");
    }
    return Status::ok();
}

// Dequantises one block's indices (idx[mu] for coded sources) and writes the inverse DCT into
// the plane. The encoder's reconstruction goes through here too, so it matches the decoder.
void synthesizeBlock(const std::array<Codebook, kSources>& books, const int* idx, float* plane,
                     int w, int bx, int by) {
    float coef[64], pixels[64];
    for (int mu = 0; mu < kSources; ++mu) {
        const Codebook& b = books[size_t(mu)];
        coef[mu] = b.count == 0 ? 0.0f : b.levels[size_t(b.count == 1 ? 0 : idx[mu])];
    }
    inverseDct8x8(coef, pixels);
    for (int y = 0; y < 8; ++y)
        std::copy_n(pixels + y * 8, 8, plane + size_t(by * 8 + y) * size_t(w) + size_t(bx) * 8);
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
        return kMaxLevels;
    return std::clamp(int(std::lround(std::exp2(rate))), 2, kMaxLevels);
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
        if (!std::isfinite(plane[i]))
            return Status::error(ErrorCode::InvalidArgument,
                                 "plane: pixel " + std::to_string(i) + " is NaN or infinite");
    const int bw = w / 8, bh = h / 8;
    const size_t blocks = size_t(bw) * size_t(bh);
    const size_t startBytes = out.size();

    // Source-major DCT coefficients: coef[mu * blocks + block].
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

    std::array<double, kSources> mean{}, variance{}, alpha{};
    for (int mu = 0; mu < kSources; ++mu) {
        const float* s = coef.data() + size_t(mu) * blocks;
        double sum = 0;
        for (size_t b = 0; b < blocks; ++b)
            sum += s[b];
        mean[size_t(mu)] = sum / double(blocks);
        double var = 0;
        for (size_t b = 0; b < blocks; ++b)
            var += (s[b] - mean[size_t(mu)]) * (s[b] - mean[size_t(mu)]);
        variance[size_t(mu)] = var / double(blocks);
        alpha[size_t(mu)] = mu == 0 ? kAlphaGaussian : kAlphaLaplacian;
    }
    const std::vector<double> rates = allocateBits(variance, alpha, rate);
    // The distortion every coded source is allotted (alpha sigma^2 2^-2R, equal for all of
    // them); a source not coded keeps its mean when that error exceeds a quarter of it.
    double allotted = 0;
    for (int mu = 0; mu < kSources; ++mu)
        if (rates[size_t(mu)] > 0) {
            allotted = alpha[size_t(mu)] * variance[size_t(mu)] * std::exp2(-2 * rates[size_t(mu)]);
            break;
        }

    std::array<Codebook, kSources> books;
    std::array<LloydMaxQuantizer, kSources> quantizers;
    int coded = 0;
    for (int mu = 0; mu < kSources; ++mu) {
        const double m = mean[size_t(mu)];
        std::vector<float> designed;
        if (rates[size_t(mu)] > 0) {
            designed = designLloydMax({coef.data() + size_t(mu) * blocks, blocks},
                                      levelsForRate(rates[size_t(mu)]))
                           .levels;
            ++coded;
        } else if (rate > 0 && m != 0 && m * m > 0.25 * allotted) {
            designed = {float(m)};
        }
        books[size_t(mu)] = storeCodebook(designed, out);
        quantizers[size_t(mu)].levels = books[size_t(mu)].levels;
    }

    // Indices, block-major; each coded source has its own adaptive model.
    std::vector<AdaptiveModel> models;
    std::vector<int> codedSources;
    for (int mu = 0; mu < kSources; ++mu)
        if (books[size_t(mu)].count >= 2) {
            models.emplace_back(books[size_t(mu)].count);
            codedSources.push_back(mu);
        }
    if (bitsPer8x8 && bitsPer8x8->size() != blocks)
        bitsPer8x8->assign(blocks, 0.0);
    std::vector<float> recon(pixels);
    RangeEncoder enc;
    int idx[64] = {};
    for (int by = 0; by < bh; ++by)
        for (int bx = 0; bx < bw; ++bx) {
            const size_t b = size_t(by) * size_t(bw) + size_t(bx);
            double bits = 0;
            for (size_t i = 0; i < codedSources.size(); ++i) {
                const int mu = codedSources[i];
                idx[mu] = quantizers[size_t(mu)].quantize(coef[size_t(mu) * blocks + b]);
                if (bitsPer8x8)
                    bits += std::log2(double(models[i].total()) / models[i].frequency(idx[mu]));
                models[i].encode(enc, idx[mu]);
            }
            if (bitsPer8x8)
                (*bitsPer8x8)[b] += bits;
            synthesizeBlock(books, idx, recon.data(), w, bx, by);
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

Status decodePlane(ByteReader& in, int w, int h, float* out) {
    RELUME_TRY(checkSize(w, h));
    if (!out)
        return Status::error(ErrorCode::InvalidArgument, "plane: no output buffer given");
    std::array<Codebook, kSources> books;
    for (int mu = 0; mu < kSources; ++mu)
        RELUME_TRY(readCodebook(in, mu, books[size_t(mu)]));
    const std::span<const uint8_t> stream = in.blob();
    if (in.failed())
        return Status::error(ErrorCode::FormatError,
                             "plane: index stream length exceeds the remaining data");

    std::vector<AdaptiveModel> models;
    std::vector<int> codedSources;
    for (int mu = 0; mu < kSources; ++mu)
        if (books[size_t(mu)].count >= 2) {
            models.emplace_back(books[size_t(mu)].count);
            codedSources.push_back(mu);
        }
    RangeDecoder dec(stream.data(), stream.size());
    const int bw = w / 8, bh = h / 8;
    int idx[64] = {};
    for (int by = 0; by < bh; ++by)
        for (int bx = 0; bx < bw; ++bx) {
            for (size_t i = 0; i < codedSources.size(); ++i) {
                const int symbol = models[i].decode(dec);
                if (symbol < 0)
                    return Status::error(ErrorCode::FormatError,
                                         "plane: index stream is corrupt or truncated");
                idx[codedSources[i]] = symbol;
            }
            synthesizeBlock(books, idx, out, w, bx, by);
        }
    return Status::ok();
}

} // namespace relume
