// Relighting coefficients: one source per component (all samples, all blocks), bit allocation,
// a uniform quantiser per source, one range-coded stream per source so that sources code and
// decode in parallel. Each stream predicts a value from the same block's values at earlier
// samples (the coefficients vary smoothly with the light direction) and codes the residual
// under a context of the local activity; the encoder keeps, per source, the predictor that
// codes smallest. Layout: CODED_STREAMS.md, "Coefficients".
#include "codec/coefficient_codec.h"

#include "bundle/format_error.h"
#include "codec/signed_index_coder.h"

#include "codec/bit_allocation.h"
#include "codec/quantizers.h"
#include "codec/range_coder.h"
#include "relume/parallel.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <new>
#include <span>
#include <string>

namespace relume {

namespace {

constexpr int kContexts = 10;
constexpr uint64_t kMaxValues = uint64_t(1) << 31;
// Inputs beyond kMaxValueMagnitude are rejected; a decoder accepts steps whose largest value
// stays below kMaxReconstruction (so every value decoded is a finite float).
constexpr float kMaxValueMagnitude = 1e30f;
constexpr double kMaxReconstruction = 1e32;

enum Predictor : uint8_t {
    kNone = 0,     // the value itself; context: the same block's value at the previous sample
    kPrevious = 1, // the same block at the previous sample
    kPlanar = 2,   // left + up - up-left on the light grid (rows of rowLength samples)
    kPredictorCount = 3,
};

int activityClass(int v) {
    return v == 0 ? 0 : std::min(kContexts - 1, int(std::bit_width(unsigned(v))));
}

struct Prediction {
    int value;
    int context;
};

// The already decoded rows a prediction reads: the same source at samples s-1, s-2, s-row and
// s-row-1 (each `blocks` indices; only those that exist for s and the predictor are read).
struct History {
    const int16_t* left = nullptr;
    const int16_t* leftLeft = nullptr;
    const int16_t* up = nullptr;
    const int16_t* upLeft = nullptr;
};

inline Prediction predict(Predictor p, const History& h, int s, size_t b, int row, int maxIndex) {
    const int left = s >= 1 ? int(h.left[b]) : 0;
    if (p == kNone)
        return {0, activityClass(std::abs(left))};
    if (p == kPlanar && s > row) {
        const int up = h.up[b], upLeft = h.upLeft[b];
        const int value = std::clamp(left + up - upLeft, -maxIndex, maxIndex);
        return {value, activityClass((std::abs(left - upLeft) + std::abs(up - upLeft) + 1) / 2)};
    }
    const int leftLeft = s >= 2 ? int(h.leftLeft[b]) : left;
    return {left, activityClass(std::abs(left - leftLeft))};
}

// rowAt(sample) points at that sample's `blocks` indices (for samples before s).
template <class RowAt> History historyAt(RowAt rowAt, int s, int row, Predictor p) {
    History h;
    if (s >= 1)
        h.left = rowAt(s - 1);
    if (s >= 2)
        h.leftLeft = rowAt(s - 2);
    if (p == kPlanar && s > row) {
        h.up = rowAt(s - row);
        h.upLeft = rowAt(s - row - 1);
    }
    return h;
}

int residualRange(Predictor p, int maxIndex) {
    return p == kNone ? maxIndex : 2 * maxIndex;
}

std::vector<uint8_t> encodeSource(const std::vector<int16_t>& q, int samples, size_t blocks,
                                  int maxIndex, Predictor p, int row) {
    SignedIndexCoder coder(residualRange(p, maxIndex), kContexts);
    RangeEncoder enc;
    const auto rowAt = [&](int sample) { return q.data() + size_t(sample) * blocks; };
    for (int s = 0; s < samples; ++s) {
        const History h = historyAt(rowAt, s, row, p);
        for (size_t b = 0; b < blocks; ++b) {
            const Prediction pr = predict(p, h, s, b, row, maxIndex);
            coder.encode(enc, q[size_t(s) * blocks + b] - pr.value, pr.context);
        }
    }
    return enc.finish();
}

// Decodes one source's stream; sink(s, indices) receives each sample's `blocks` indices in
// sample order. Only the rows predictions still need are kept (a ring of row + 2 samples for
// the planar predictor, 3 otherwise), so memory does not grow with the number of samples.
template <class Sink>
bool decodeSource(std::span<const uint8_t> stream, int samples, size_t blocks, int maxIndex,
                  Predictor p, int row, Sink sink) {
    SignedIndexCoder coder(residualRange(p, maxIndex), kContexts);
    RangeDecoder dec(stream.data(), stream.size());
    const int depth = p == kPlanar ? row + 2 : 3;
    std::vector<int16_t> ring(size_t(depth) * blocks);
    const auto rowAt = [&](int sample) { return ring.data() + size_t(sample % depth) * blocks; };
    for (int s = 0; s < samples; ++s) {
        const History h = historyAt(rowAt, s, row, p);
        int16_t* q = ring.data() + size_t(s % depth) * blocks;
        for (size_t b = 0; b < blocks; ++b) {
            const Prediction pr = predict(p, h, s, b, row, maxIndex);
            int residual = 0;
            if (!coder.decode(dec, pr.context, residual))
                return false;
            const int v = pr.value + residual;
            if (v < -maxIndex || v > maxIndex)
                return false;
            q[b] = int16_t(v);
        }
        sink(s, static_cast<const int16_t*>(q));
    }
    return !dec.failed();
}

// The one dequantisation both sides use.
inline float dequantize(int index, double step) {
    return float(index * step);
}

size_t valueIndex(int s, int sources, int j, size_t blocks, size_t b) {
    return (size_t(s) * size_t(sources) + size_t(j)) * blocks + b;
}

Status checkSizes(int samples, int sources, int blocks, size_t* total) {
    if (samples < 0 || sources < 0 || blocks < 0)
        return Status::error(ErrorCode::InvalidArgument,
                             "coefficients: negative table size " + std::to_string(samples) +
                                 " x " + std::to_string(sources) + " x " + std::to_string(blocks));
    const uint64_t n = uint64_t(samples) * uint64_t(sources) * uint64_t(blocks);
    if (samples > (1 << 24) || sources > (1 << 16) || blocks > (1 << 24) || n > kMaxValues)
        return Status::error(ErrorCode::InvalidArgument,
                             "coefficients: table of " + std::to_string(samples) + " x " +
                                 std::to_string(sources) + " x " + std::to_string(blocks) +
                                 " values is too large");
    *total = size_t(n);
    return Status::ok();
}

constexpr size_t kSentHeaderBytes = 2 + 8 + 1 + 4, kUnsentHeaderBytes = 2;

} // namespace

Status encodeCoefficients(const std::vector<float>& coeff, int samples, int sources, int blocks,
                          double rate, int threads, ByteWriter& out,
                          std::vector<float>* reconstructed, CoefficientStats* stats,
                          int rowLength) {
    size_t total = 0;
    RELUME_TRY(checkSizes(samples, sources, blocks, &total));
    if (coeff.size() != total)
        return Status::error(ErrorCode::InvalidArgument,
                             "coefficients: table holds " + std::to_string(coeff.size()) +
                                 " values, expected " + std::to_string(total));
    if (!std::isfinite(rate) || rate < 0)
        return Status::error(ErrorCode::InvalidArgument,
                             "coefficients: rate " + std::to_string(rate) + " is not finite >= 0");
    for (size_t i = 0; i < total; ++i)
        if (!(std::abs(coeff[i]) <= kMaxValueMagnitude))
            return Status::error(ErrorCode::InvalidArgument,
                                 "coefficients: value " + std::to_string(i) +
                                     " is NaN, infinite or beyond 1e30 in magnitude");
    if (rowLength < 0 || rowLength > (1 << 24))
        return Status::error(ErrorCode::InvalidArgument, "coefficients: row length " +
                                                             std::to_string(rowLength) +
                                                             " out of range");
    const bool planar = rowLength >= 2 && rowLength < samples;
    const size_t nb = size_t(blocks);

    // Variance about 0 and maximum magnitude per source.
    std::vector<double> variance(size_t(sources), 0.0), maxAbs(size_t(sources), 0.0);
    for (int s = 0; s < samples; ++s)
        for (int j = 0; j < sources; ++j) {
            const float* v = coeff.data() + valueIndex(s, sources, j, nb, 0);
            double sum = 0, mx = maxAbs[size_t(j)];
            for (size_t b = 0; b < nb; ++b) {
                sum += double(v[b]) * v[b];
                mx = std::max(mx, double(std::abs(v[b])));
            }
            variance[size_t(j)] += sum;
            maxAbs[size_t(j)] = mx;
        }
    const double perSource = double(samples) * double(blocks);
    for (double& v : variance)
        v = perSource > 0 ? v / perSource : 0;
    const std::vector<double> alphas{kAlphaLaplacian};
    const std::vector<double> rates = allocateBits(variance, alphas, rate);

    std::vector<UniformQuantizer> quantizers(static_cast<size_t>(sources));
    std::vector<std::vector<int16_t>> indices(static_cast<size_t>(sources));
    for (int j = 0; j < sources; ++j) {
        UniformQuantizer& u = quantizers[size_t(j)];
        u = UniformQuantizer::forRate(maxAbs[size_t(j)], rates[size_t(j)]);
        if (u.maxIndex == 0 || samples == 0 || blocks == 0)
            u = UniformQuantizer{};
    }
    parallelFor(sources, threads, [&](int j, int) {
        const UniformQuantizer& u = quantizers[size_t(j)];
        if (u.maxIndex == 0)
            return;
        std::vector<int16_t>& q = indices[size_t(j)];
        q.resize(size_t(samples) * nb);
        for (int s = 0; s < samples; ++s) {
            const float* v = coeff.data() + valueIndex(s, sources, j, nb, 0);
            for (size_t b = 0; b < nb; ++b)
                q[size_t(s) * nb + b] = int16_t(u.quantize(v[b]));
        }
    });

    // Every predictor of every source is one job; the smallest stream per source is kept.
    std::vector<std::vector<uint8_t>> trial(size_t(sources) * kPredictorCount);
    parallelFor(sources * kPredictorCount, threads, [&](int job, int) {
        const int j = job / kPredictorCount;
        const auto p = Predictor(job % kPredictorCount);
        const int maxIndex = quantizers[size_t(j)].maxIndex;
        if (maxIndex == 0 || (p == kPlanar && !planar))
            return;
        trial[size_t(job)] = encodeSource(indices[size_t(j)], samples, nb, maxIndex, p, rowLength);
    });
    std::vector<Predictor> chosen(size_t(sources), kNone);
    for (int j = 0; j < sources; ++j)
        for (int p = 1; p < kPredictorCount; ++p) {
            const auto& candidate = trial[size_t(j) * kPredictorCount + size_t(p)];
            const auto& best = trial[size_t(j) * kPredictorCount + chosen[size_t(j)]];
            if (!candidate.empty() && candidate.size() < best.size())
                chosen[size_t(j)] = Predictor(p);
        }

    out.u32(uint32_t(rowLength));
    for (int j = 0; j < sources; ++j) {
        const UniformQuantizer& u = quantizers[size_t(j)];
        out.u16(uint16_t(u.maxIndex));
        if (u.maxIndex == 0)
            continue;
        out.f64(u.step);
        out.u8(chosen[size_t(j)]);
    }
    for (int j = 0; j < sources; ++j)
        if (quantizers[size_t(j)].maxIndex > 0)
            out.blob(trial[size_t(j) * kPredictorCount + chosen[size_t(j)]]);

    if (reconstructed || stats) {
        std::vector<float> local;
        std::vector<float>& recon = reconstructed ? *reconstructed : local;
        recon.assign(total, 0.0f);
        double err = 0;
        for (int s = 0; s < samples; ++s)
            for (int j = 0; j < sources; ++j) {
                const UniformQuantizer& u = quantizers[size_t(j)];
                const size_t base = valueIndex(s, sources, j, nb, 0);
                for (size_t b = 0; b < nb; ++b) {
                    const float r =
                        u.maxIndex == 0
                            ? 0.0f
                            : dequantize(indices[size_t(j)][size_t(s) * nb + b], u.step);
                    recon[base + b] = r;
                    err += (double(coeff[base + b]) - r) * (double(coeff[base + b]) - r);
                }
            }
        if (stats) {
            stats->rates.assign(size_t(sources), 0.0);
            stats->bytes.assign(size_t(sources), kUnsentHeaderBytes);
            for (int j = 0; j < sources; ++j)
                if (quantizers[size_t(j)].maxIndex > 0) {
                    stats->rates[size_t(j)] = rates[size_t(j)];
                    stats->bytes[size_t(j)] =
                        kSentHeaderBytes +
                        trial[size_t(j) * kPredictorCount + chosen[size_t(j)]].size();
                }
            stats->mse = total > 0 ? err / double(total) : 0;
        }
    }
    return Status::ok();
}

namespace {

Status coefficientsError(const std::string& what) {
    return formatError("coefficients: " + what);
}

struct SourceHeader {
    int maxIndex = 0;
    double step = 0;
    Predictor predictor = kNone;
    std::span<const uint8_t> stream;
};

// The stream header and each sent source's stream, checked against CODED_STREAMS.md's limits.
Status readSources(ByteReader& in, int samples, int sources, uint32_t& rowLength,
                   std::vector<SourceHeader>& src) {
    rowLength = in.u32();
    if (in.failed())
        return coefficientsError("truncated header");
    src.assign(static_cast<size_t>(sources), SourceHeader{});
    for (int j = 0; j < sources; ++j) {
        SourceHeader& c = src[size_t(j)];
        c.maxIndex = in.u16();
        if (c.maxIndex > 0) {
            c.step = in.f64();
            c.predictor = Predictor(in.u8());
        }
        const std::string name = "source " + std::to_string(j) + ": ";
        if (in.failed())
            return coefficientsError(name + "truncated header");
        if (c.maxIndex > UniformQuantizer::kMaxIndex)
            return coefficientsError(name + "index range " + std::to_string(c.maxIndex) +
                                     " exceeds " + std::to_string(UniformQuantizer::kMaxIndex));
        if (c.maxIndex > 0 && !(c.step > 0 && c.step * c.maxIndex <= kMaxReconstruction))
            return coefficientsError(name +
                                     "quantiser step is not positive with step * range <= 1e32");
        if (c.predictor >= kPredictorCount)
            return coefficientsError(name + "unknown predictor " +
                                     std::to_string(int(c.predictor)));
        if (c.predictor == kPlanar && !(rowLength >= 2 && rowLength < uint32_t(samples)))
            return coefficientsError(name + "grid prediction with row length " +
                                     std::to_string(rowLength) + " for " + std::to_string(samples) +
                                     " samples");
    }
    for (int j = 0; j < sources; ++j)
        if (src[size_t(j)].maxIndex > 0) {
            src[size_t(j)].stream = in.blob();
            if (in.failed())
                return coefficientsError("source " + std::to_string(j) +
                                         ": stream length exceeds the remaining data");
        }
    return Status::ok();
}

} // namespace

Status decodeCoefficients(ByteReader& in, int samples, int sources, int blocks, int threads,
                          std::vector<float>& coeff) {
    size_t total = 0;
    RELUME_TRY(checkSizes(samples, sources, blocks, &total));
    uint32_t rowLength = 0;
    std::vector<SourceHeader> src;
    RELUME_TRY(readSources(in, samples, sources, rowLength, src));

    const size_t nb = size_t(blocks);
    std::atomic<int> firstBad{sources};
    try {
        coeff.assign(total, 0.0f);
        parallelFor(sources, threads, [&](int j, int) {
            const SourceHeader& c = src[size_t(j)];
            if (c.maxIndex == 0 || total == 0)
                return;
            const auto sink = [&](int s, const int16_t* q) {
                float* v = coeff.data() + valueIndex(s, sources, j, nb, 0);
                for (size_t b = 0; b < nb; ++b)
                    v[b] = dequantize(q[b], c.step);
            };
            if (!decodeSource(c.stream, samples, nb, c.maxIndex, c.predictor, int(rowLength),
                              sink)) {
                int expected = firstBad.load();
                while (j < expected && !firstBad.compare_exchange_weak(expected, j)) {
                }
                return;
            }
        });
    } catch (const std::bad_alloc&) {
        coeff.clear();
        return Status::error(ErrorCode::Internal, "coefficients: out of memory decoding " +
                                                      std::to_string(total) + " values");
    }
    if (firstBad.load() < sources) {
        coeff.assign(total, 0.0f);
        return coefficientsError("source " + std::to_string(firstBad.load()) +
                                 ": stream is corrupt or truncated");
    }
    return Status::ok();
}

Status decodeCoefficientsInto(ByteReader& in, int samples, std::span<const size_t> offsets,
                              size_t sampleStride, float* out) {
    size_t total = 0;
    RELUME_TRY(
        checkSizes(samples, 1, int(std::min<size_t>(offsets.size(), size_t(1) << 25)), &total));
    if (!out && total > 0)
        return Status::error(ErrorCode::InvalidArgument, "coefficients: no output buffer given");
    uint32_t rowLength = 0;
    std::vector<SourceHeader> src;
    RELUME_TRY(readSources(in, samples, 1, rowLength, src));
    const SourceHeader& c = src[0];
    const size_t nb = offsets.size();
    if (c.maxIndex == 0 || total == 0) {
        for (int s = 0; s < samples; ++s)
            for (size_t b = 0; b < nb; ++b)
                out[size_t(s) * sampleStride + offsets[b]] = 0.0f;
        return Status::ok();
    }
    const auto sink = [&](int s, const int16_t* q) {
        float* v = out + size_t(s) * sampleStride;
        for (size_t b = 0; b < nb; ++b)
            v[offsets[b]] = dequantize(q[b], c.step);
    };
    try {
        if (!decodeSource(c.stream, samples, nb, c.maxIndex, c.predictor, int(rowLength), sink))
            return coefficientsError("source 0: stream is corrupt or truncated");
    } catch (const std::bad_alloc&) {
        return Status::error(ErrorCode::Internal, "coefficients: out of memory decoding " +
                                                      std::to_string(total) + " values");
    }
    return Status::ok();
}

} // namespace relume
