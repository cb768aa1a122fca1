// The encoder: data set -> bundle. EncoderSession::encode runs the pipeline's named stages in
// order: checkInput, the PCA (Impl::decompose), the profile's streams (encodeRdStreamsStage or
// encodePaperStreams: balanceRates, chooseRanksStage, codeAll, paperChunks, tileBytes),
// assembleBundle, decodeCheck and the evaluation.
#include "relume/encoder.h"

#include "bundle/bundle_meta.h"
#include "codec/bit_allocation.h"
#include "codec/masked_layout.h"
#include "encode/encoder_rd.h"
#include "encode/paper_stages.h"
#include "encode/rate_split.h"
#include "pca/block_decomposition.h"
#include "pca/rank_allocation.h"
#include "relume/bundle_format.h"
#include "relume/color.h"
#include "relume/parallel.h"
#include "relume/stream_rates.h"
#include "util/serial_progress.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <optional>

namespace relume {

namespace {

// The balanced split's second probe lies this many bits above the given rates; its rates stay
// within these bounds.
constexpr double kSplitProbeStep = 0.5;
constexpr double kMinSplitRate = 0.25, kMaxSplitRate = 12.0;

class Clock {
public:
    double lap() {
        const auto now = std::chrono::steady_clock::now();
        const double s = std::chrono::duration<double>(now - last_).count();
        last_ = now;
        return s;
    }

private:
    std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

using Reporter = detail::SerialProgress;

// The light grid's row length when samples are stored in grid order (sample i*q + j at
// theta_i, phi_j), which lets the coefficient coder predict from both grid neighbours.
int identityRowLength(const LightGrid& g) {
    for (size_t i = 0; i < g.sampleAt.size(); ++i)
        if (g.sampleAt[i] != int(i))
            return 0;
    return g.q();
}

Status cancelledStatus() {
    return Status::error(ErrorCode::Cancelled, "encoding cancelled");
}

} // namespace

namespace detail {

std::vector<double> planeRates(double streamRate, int planes) {
    std::vector<double> rates(size_t(std::max(0, planes)), 0.0);
    for (size_t i = 0; i < rates.size(); ++i)
        rates[i] = channelRate(streamRate, int(i % 3));
    return rates;
}

std::vector<PackedPlane> wholePlanes(const BlockLayout& L, int count) {
    std::vector<int> all(size_t(L.count()));
    for (int b = 0; b < L.count(); ++b)
        all[size_t(b)] = b;
    return std::vector<PackedPlane>(size_t(std::max(0, count)), packLayout(L, all));
}

Result<CodedPlanes> codePlanes(const BlockLayout& L, const std::vector<float>& planes, int count,
                               const std::vector<PackedPlane>& layouts,
                               const std::vector<double>& rates, bool keepReconstruction,
                               int threads, SerialProgress& rep, const char* stage, double f0,
                               double f1) {
    const size_t ps = size_t(L.paddedWidth) * L.paddedHeight;
    CodedPlanes out;
    out.payloads.resize(size_t(count));
    out.stats.resize(size_t(count));
    out.bits.resize(size_t(count));
    if (keepReconstruction)
        out.reconstructed.assign(ps * size_t(count), 0.0f);
    std::mutex m;
    Status first;
    std::atomic<int> done{0};
    parallelFor(count, threads, [&](int i, int) {
        if (rep.cancelled())
            return;
        const PackedPlane& pk = layouts[size_t(i)];
        out.bits[size_t(i)].assign(ps / 64, 0.0);
        if (pk.width == 0) { // nothing kept: an empty part
            rep.report(stage, f0 + (f1 - f0) * (++done) / count);
            return;
        }
        const std::vector<float> packed = gather(pk, L, planes.data() + size_t(i) * ps);
        ByteWriter w;
        std::vector<float> recon;
        std::vector<double> bits(packed.size() / 64, 0.0);
        Status s = encodePlane(packed.data(), pk.width, pk.height, rates[size_t(i)], w,
                               keepReconstruction ? &recon : nullptr, &out.stats[size_t(i)], &bits);
        if (!s) {
            std::lock_guard lock(m);
            if (first)
                first = s;
            return;
        }
        if (keepReconstruction && recon.size() == packed.size())
            scatter(pk, L, recon.data(), out.reconstructed.data() + size_t(i) * ps);
        // Packed block b came from full-plane DCT block dctBlocks[b]; padding blocks map nowhere.
        for (size_t b = 0; b < bits.size(); ++b) {
            if (pk.identity)
                out.bits[size_t(i)][b] += bits[b];
            else if (b < pk.dctBlocks.size())
                out.bits[size_t(i)][size_t(pk.dctBlocks[b])] += bits[b];
        }
        out.payloads[size_t(i)] = w.take();
        rep.report(stage, f0 + (f1 - f0) * (++done) / count);
    });
    if (rep.cancelled())
        return cancelledStatus();
    if (!first)
        return first;
    return out;
}

Result<CodedCoefficients> codeCoefficients(const Model& h, const std::vector<uint8_t>& ranks,
                                           const std::vector<float>& coeff, double rate,
                                           int threads, bool keepReconstruction) {
    const int nc = h.components(), blocks = h.layout.count(), m = h.count;
    std::vector<std::vector<int>> tiles(static_cast<size_t>(nc));
    std::vector<double> variance(size_t(nc), 0.0), alpha(size_t(nc), kAlphaLaplacian);
    for (int c = 0; c < nc; ++c) {
        tiles[size_t(c)] = activeTiles(h, ranks, c);
        double sum = 0;
        for (int i = 0; i < m; ++i)
            for (int b : tiles[size_t(c)]) {
                const double v = coeff[(size_t(i) * nc + c) * blocks + b];
                sum += v * v;
            }
        const size_t n = size_t(m) * tiles[size_t(c)].size();
        variance[size_t(c)] = n ? sum / double(n) : 0.0;
    }
    const std::vector<double> rates = allocateBits(variance, alpha, rate);
    const int rowLength = h.grid.isGrid ? identityRowLength(h.grid) : 0;
    std::vector<std::vector<uint8_t>> payloads(static_cast<size_t>(nc));
    std::vector<Status> status(static_cast<size_t>(nc));
    CodedCoefficients out;
    out.stats.rates = rates;
    out.stats.bytes.assign(size_t(nc), 0);
    std::vector<double> sse(size_t(nc), 0.0);
    if (keepReconstruction)
        out.reconstructed.assign(coeff.size(), 0.0f);
    parallelFor(nc, threads, [&](int c, int) {
        const auto& t = tiles[size_t(c)];
        if (t.empty())
            return;
        std::vector<float> table(size_t(m) * t.size());
        for (int i = 0; i < m; ++i)
            for (size_t j = 0; j < t.size(); ++j)
                table[size_t(i) * t.size() + j] = coeff[(size_t(i) * nc + c) * blocks + t[j]];
        ByteWriter w;
        std::vector<float> recon;
        status[size_t(c)] = encodeCoefficients(table, m, 1, int(t.size()), rates[size_t(c)], 1, w,
                                               &recon, nullptr, rowLength);
        if (!status[size_t(c)])
            return;
        for (size_t j = 0; j < table.size(); ++j)
            sse[size_t(c)] += (double(recon[j]) - table[j]) * (double(recon[j]) - table[j]);
        if (keepReconstruction)
            for (int i = 0; i < m; ++i)
                for (size_t j = 0; j < t.size(); ++j)
                    out.reconstructed[(size_t(i) * nc + c) * blocks + t[j]] =
                        recon[size_t(i) * t.size() + j];
        payloads[size_t(c)] = w.take();
        out.stats.bytes[size_t(c)] = payloads[size_t(c)].size();
    });
    for (const Status& st : status)
        RELUME_TRY(st);
    double total = 0;
    for (double v : sse)
        total += v;
    out.stats.mse = coeff.empty() ? 0 : total / double(coeff.size());
    out.payload = writeParts(payloads);
    return out;
}

} // namespace detail

namespace {

struct CodedParts {
    detail::CodedPlanes mean, eigen;
    detail::CodedCoefficients coeff;
};

// Profile Paper's three streams at `rates` over the rank map: the mean image (every tile), the
// eigenimages (plane i of component i / 3 over the tiles that keep it; every plane of a channel
// at that channel's rate whatever its order, in bits per coded pixel: weighting planes by their
// components' energy was tried and measured worse in PSNR per byte on the sample scene) and the
// coefficients.
Result<CodedParts> codeAll(const Model& h, const std::vector<uint8_t>& ranks,
                           const std::vector<float>& meanYcc, const std::vector<float>& eigenYcc,
                           const std::vector<float>& coeff, const StreamRates& rates, int threads,
                           bool keepReconstruction, Reporter& rep, double f0, double f1) {
    const BlockLayout& L = h.layout;
    const int nc = h.components();
    const double span = f1 - f0;
    CodedParts parts;
    auto mean = detail::codePlanes(L, meanYcc, 3, detail::wholePlanes(L, 3),
                                   detail::planeRates(rates.mean, 3), false, threads, rep, "mean",
                                   f0, f0 + 0.1 * span);
    if (!mean)
        return mean.status();
    parts.mean = std::move(*mean);
    std::vector<detail::PackedPlane> layouts;
    for (int c = 0; c < nc; ++c) {
        const detail::PackedPlane p = detail::packLayout(L, detail::activeTiles(h, ranks, c));
        layouts.insert(layouts.end(), 3, p);
    }
    auto eigen = detail::codePlanes(L, eigenYcc, nc * 3, layouts,
                                    detail::planeRates(rates.eigen, nc * 3), keepReconstruction,
                                    threads, rep, "eigenimages", f0 + 0.1 * span, f0 + 0.8 * span);
    if (!eigen)
        return eigen.status();
    parts.eigen = std::move(*eigen);
    auto coded =
        detail::codeCoefficients(h, ranks, coeff, rates.coeff, threads, keepReconstruction);
    if (!coded)
        return coded.status();
    parts.coeff = std::move(*coded);
    if (!rep.report("coefficients", f1))
        return cancelledStatus();
    return parts;
}

double meanMse(const std::vector<PlaneStats>& stats) {
    double s = 0;
    for (const auto& p : stats)
        s += p.mse;
    return stats.empty() ? 0 : s / double(stats.size());
}

// Calls fn(planeIndex, pixelIndex) for every pixel of block b's tile in one plane.
template <class Fn> void forTilePixels(const BlockLayout& L, int b, Fn fn) {
    const int bx = b % L.blocksX, by = b / L.blocksX;
    for (int y = 0; y < L.block; ++y)
        for (int x = 0; x < L.block; ++x)
            fn(size_t(by * L.block + y) * L.paddedWidth + size_t(bx * L.block + x));
}

// What a coding pass at full rank tells: for every component of every unit the error it removes
// and the bits it costs (the adaptive-rank problem), and for each stream the squared error its
// quantisation leaves in the images and the bits it takes (the rate split's probe). Errors are
// summed over all images, pixels and channels (linear YCrCb).
struct PassMeasure {
    detail::RankProblem problem;
    double slope = 0; // the quantisers' dD/dbit at this pass's rates
    double meanError = 0, eigenError = 0, coeffError = 0;
    double meanBits = 0, eigenBits = 0, coeffBits = 0;
};

PassMeasure measurePass(const Model& h, const detail::Decomposition& dec, const CodedParts& pass) {
    const BlockLayout& L = h.layout;
    const int blocks = L.count(), nc = h.components(), k = h.k, m = h.count;
    const size_t ps = h.planeSize();
    const int per = L.block / 8, dctW = L.paddedWidth / 8;
    PassMeasure out;
    detail::RankProblem& p = out.problem;
    p.units = h.groups() * blocks;
    p.k = k;
    p.gain.assign(size_t(p.units) * k, 0.0);
    p.bits.assign(size_t(p.units) * k, 0.0);
    for (int c = 0; c < nc; ++c) {
        const int g = c / k, j = c % k;
        const double coeffBitsPerBlock =
            8.0 * double(pass.coeff.stats.bytes.empty() ? 0 : pass.coeff.stats.bytes[size_t(c)]) /
            blocks;
        for (int b = 0; b < blocks; ++b) {
            const double s = dec.singular[(size_t(g) * blocks + b) * k + j];
            double dB = 0, bits = coeffBitsPerBlock;
            for (int ch = 0; ch < 3; ++ch) {
                const size_t plane = size_t(c) * 3 + ch;
                const float* orig = dec.eigenYcc.data() + plane * ps;
                const float* rec = pass.eigen.reconstructed.data() + plane * ps;
                forTilePixels(L, b, [&](size_t at) {
                    const double d = double(rec[at]) - orig[at];
                    dB += d * d;
                });
                const auto& pb = pass.eigen.bits[plane];
                const int bx = b % L.blocksX, by = b / L.blocksX;
                for (int dy = 0; dy < per; ++dy)
                    for (int dx = 0; dx < per; ++dx)
                        bits += pb[size_t(by * per + dy) * dctW + size_t(bx * per + dx)];
            }
            double dA = 0;
            for (int i = 0; i < m; ++i) {
                const size_t at = (size_t(i) * nc + c) * blocks + b;
                const double d = double(pass.coeff.reconstructed[at]) - dec.coeff[at];
                dA += d * d;
            }
            // ||a|| ^ 2 = ||b|| ^ 2 = s: the error of a_hat b_hat^T about a b^T.
            const size_t at = (size_t(g) * blocks + b) * k + j;
            p.gain[at] = s * s - s * (dA + dB);
            p.bits[at] = bits;
            out.eigenError += s * dB;
            out.coeffError += s * dA;
        }
    }
    // Every image carries the mean's error.
    for (const PlaneStats& st : pass.mean.stats)
        out.meanError += st.mse * double(ps) * m;
    for (const auto& payload : pass.mean.payloads)
        out.meanBits += 8.0 * double(payload.size());
    for (const auto& payload : pass.eigen.payloads)
        out.eigenBits += 8.0 * double(payload.size());
    for (size_t bytes : pass.coeff.stats.bytes)
        out.coeffBits += 8.0 * double(bytes);
    const double coded = double(m) * blocks * nc + 3.0 * nc * double(ps);
    out.slope = detail::quantiserSlope(out.eigenError + out.coeffError, coded);
    return out;
}

// Numerical rank capped at k: what a fixed-rank encode keeps.
std::vector<uint8_t> fixedRanks(const Model& h, const detail::Decomposition& dec) {
    const int units = h.groups() * h.layout.count();
    std::vector<uint8_t> r(size_t(units), 0);
    for (int u = 0; u < units; ++u)
        for (int j = 0; j < h.k; ++j)
            if (dec.singular[size_t(u) * h.k + j] > 0)
                r[size_t(u)] = uint8_t(j + 1);
    return r;
}

// Zeroes every component at or beyond its block's rank, in the planes and the coefficients.
void applyRanks(const Model& h, const std::vector<uint8_t>& ranks, std::vector<float>& eigenYcc,
                std::vector<float>& coeff) {
    const int blocks = h.layout.count(), nc = h.components();
    const size_t ps = h.planeSize();
    for (int c = 0; c < nc; ++c) {
        const int g = c / h.k, j = c % h.k;
        for (int b = 0; b < blocks; ++b) {
            if (j < ranks[size_t(g) * blocks + b])
                continue;
            for (int i = 0; i < h.count; ++i)
                coeff[(size_t(i) * nc + c) * blocks + b] = 0.0f;
            for (int ch = 0; ch < 3; ++ch) {
                float* plane = eigenYcc.data() + (size_t(c) * 3 + ch) * ps;
                forTilePixels(h.layout, b, [&](size_t at) { plane[at] = 0.0f; });
            }
        }
    }
}

struct DecompositionKey {
    int block = 0, k = -1;
    ColorMode color = ColorMode::Mixed;
    CodedDomain domain = CodedDomain::Linear;
    PcaOptions pca;
    bool operator==(const DecompositionKey& o) const {
        return block == o.block && k == o.k && color == o.color && domain == o.domain &&
               pca.solver == o.pca.solver && pca.oversampling == o.pca.oversampling &&
               pca.powerIterations == o.pca.powerIterations && pca.seed == o.pca.seed;
    }
};

// A stack filled in memory skips loadDataSet's check; a NaN would become 0 through the sRGB
// curve, or poison a block's PCA. Same message as loadDataSet's (file, pixel, channel).
Status checkFiniteSamples(const DataSet& data) {
    const ImageStack& st = data.stack;
    if (st.format != SampleFormat::Float)
        return Status::ok();
    const size_t perImage = size_t(st.width) * st.height * 3;
    for (size_t k = 0; k < st.f32.size(); ++k) {
        const float v = st.f32[k];
        if (std::isfinite(v))
            continue;
        const size_t i = k / perImage, p = (k % perImage) / 3;
        const std::string name = i < data.names.size() ? data.names[i] : std::to_string(i);
        return Status::error(ErrorCode::BadInput,
                             "image " + std::to_string(i) + " (" + name + "): pixel (" +
                                 std::to_string(p % size_t(st.width)) + ", " +
                                 std::to_string(p / size_t(st.width)) + ") channel " +
                                 std::to_string(k % 3) + " is " +
                                 (std::isnan(v) ? "NaN" : "infinite"));
    }
    return Status::ok();
}

// Stage 0: what encode refuses before any work.
Status checkInput(const DataSet& data) {
    const ImageStack& st = data.stack;
    if (st.count <= 0 || st.width <= 0 || st.height <= 0)
        return Status::error(ErrorCode::BadInput, "the data set holds no images");
    if (data.names.size() != size_t(st.count) || data.directions.size() != size_t(st.count))
        return Status::error(ErrorCode::BadInput, "the data set's lights and images disagree");
    return checkFiniteSamples(data);
}

// The model header of the bundle: the PCA's header with the data set's names, lights and grid.
Model modelHeader(const DataSet& data, const EncodeSettings& settings) {
    Model h = detail::pcaHeader(settings, data.stack);
    h.names = data.names;
    h.directions = data.directions;
    h.grid = data.grid;
    return h;
}

// Stage 1: the PCA of every block, unless `cached` holds it for this key already (then
// stats.pcaReused). Progress runs from 0 to pcaEnd.
Status decomposeStage(const DataSet& data, const Model& h, const EncodeSettings& settings,
                      const DecompositionKey& key, std::optional<DecompositionKey>& cachedKey,
                      detail::Decomposition& cached, Reporter& rep, double pcaEnd,
                      EncodeStats& stats) {
    if (pcaEnd > 0) {
        cachedKey.reset();
        std::atomic<int> blocksDone{0};
        bool cancelled = false;
        const int blocks = h.layout.count();
        cached = detail::decomposeBlocks(
            data, h, settings, [&] { return rep.report("pca", pcaEnd * (++blocksDone) / blocks); },
            cancelled);
        if (cancelled || rep.cancelled())
            return cancelledStatus();
        cachedKey = key;
    } else {
        stats.pcaReused = true;
    }
    stats.tiles = cached.tiles;
    stats.pcaMse = cached.discardedEnergy /
                   (double(h.count) * h.layout.paddedWidth * h.layout.paddedHeight * 3);
    return Status::ok();
}

// Stage 2-3, profile Rd: one quality sets ranks and streams (encoder_rd.h). h.k becomes the
// streams' k (sample blocks keep m components); returns the bundle's chunks.
Result<std::vector<Chunk>> encodeRdStreamsStage(const DataSet& data, Model& h,
                                                const detail::Decomposition& dec,
                                                const EncodeSettings& settings, Reporter& rep,
                                                double pcaEnd, EncodeStats& stats) {
    const int blocks = h.layout.count();
    const int pw = h.layout.paddedWidth, ph = h.layout.paddedHeight;
    BundleSettings bs;
    bs.rates = {0, 0, 0};
    bs.solver = uint8_t(settings.pca.solver);
    bs.rankMode = uint8_t(settings.rank);
    bs.method = detail::kMethodRdSets3;
    bs.quality = settings.quality;
    std::vector<uint8_t> meta = detail::writeMeta(h, bs);
    Model readBack;
    BundleSettings readSettings;
    RELUME_TRY(detail::readMeta(meta, readBack, readSettings));
    const detail::SamplePlanes samples(data, h);
    auto rd =
        detail::encodeRdStreams(h, dec, settings, readBack.directions, &samples, [&](double f) {
            return rep.report("coding", pcaEnd + (0.92 - pcaEnd) * f);
        });
    if (!rd)
        return rd.status();
    // Sample blocks keep m components: the model written has k = max(k, m).
    const int pcaK = h.k;
    if (rd->k != h.k || !rd->modes.empty() || !rd->lightBasis.empty() ||
        rd->coefficientCoder != 1) {
        h.k = rd->k;
        // 8: with the MODE chunk; 9: with the LBAS chunk (and MODE where any block needs it);
        // 10-11: 7-8 with the coefficients' coder 2.
        bs.method = uint8_t(detail::rdMethod(*rd));
        meta = detail::writeMeta(h, bs);
    }
    stats.codingPasses = rd->passes;
    stats.split = RateSplit::Manual;
    stats.meanPlaneMse = rd->meanPlaneMse;
    stats.eigenPlaneMse = rd->eigenPlaneMse;
    stats.coeffMse = rd->coeffMse;
    double rankSum = 0, discarded = 0;
    for (int b = 0; b < blocks; ++b) {
        TileStats& tile = stats.tiles[size_t(b)];
        const int kept = rd->ranks[size_t(b)];
        if (!rd->modes.empty() && rd->modes[size_t(b)] == detail::kBlockSamples)
            tile.discarded = 0; // the samples themselves: nothing left out
        for (int j = kept; j < pcaK; ++j) {
            const double sv = dec.singular[size_t(b) * pcaK + j];
            tile.discarded += sv * sv;
        }
        tile.rank = kept;
        tile.bytes = rd->tileBytes[size_t(b)];
        rankSum += kept;
        discarded += tile.discarded;
    }
    stats.pcaMse = discarded / (double(h.count) * pw * ph * 3);
    stats.meanRank = blocks ? rankSum / double(blocks) : 0;
    std::vector<Chunk> chunks{{bundle::kTagMeta, std::move(meta)},
                              {bundle::kTagRank, rd->ranks},
                              {bundle::kTagMean, std::move(rd->mean)},
                              {bundle::kTagEigen, std::move(rd->eigen)},
                              {bundle::kTagCoeff, std::move(rd->coeff)}};
    if (!rd->modes.empty())
        chunks.push_back({bundle::kTagMode, std::move(rd->modes)});
    if (!rd->lightBasis.empty())
        chunks.push_back({bundle::kTagLightBasis, std::move(rd->lightBasis)});
    return chunks;
}

// Profile Paper's coding passes at full rank, which the rate split and the adaptive rank
// measure: pass i of `passes` reports progress over its share of [f0, f1].
struct FullPasses {
    const Model& h;
    const detail::Decomposition& dec;
    int threads;
    Reporter& rep;
    double f0, f1;
    int passes;
    EncodeStats& stats;
    int index = 0;

    Result<PassMeasure> run(const StreamRates& rates) {
        const std::vector<uint8_t> full(size_t(h.groups()) * h.layout.count(), uint8_t(h.k));
        const double a = f0 + (f1 - f0) * index / std::max(1, passes);
        const double b = f0 + (f1 - f0) * (index + 1) / std::max(1, passes);
        ++index;
        auto pass =
            codeAll(h, full, dec.meanYcc, dec.eigenYcc, dec.coeff, rates, threads, true, rep, a, b);
        if (!pass)
            return pass.status();
        stats.codingPasses++;
        return measurePass(h, dec, *pass);
    }
};

struct SplitResult {
    StreamRates rates;
    double slope = 0; // 0: no common slope (the rates as given)
};

// Stage 2a, a balanced split: every stream probed at the given rates and half a bit above, the
// budget (the bits of the first probe) shared by equal slopes (rate_split.h).
Result<SplitResult> balanceRates(const StreamRates& given, FullPasses& passes) {
    StreamRates up;
    up.mean = std::min(kMaxSplitRate, given.mean + kSplitProbeStep);
    up.eigen = std::min(kMaxSplitRate, given.eigen + kSplitProbeStep);
    up.coeff = std::min(kMaxSplitRate, given.coeff + kSplitProbeStep);
    auto a = passes.run(given);
    if (!a)
        return a.status();
    auto b = passes.run(up);
    if (!b)
        return b.status();
    const detail::StreamProbes probes{
        {given.mean, a->meanBits, a->meanError, up.mean, b->meanBits, b->meanError},
        {given.eigen, a->eigenBits, a->eigenError, up.eigen, b->eigenBits, b->eigenError},
        {given.coeff, a->coeffBits, a->coeffError, up.coeff, b->coeffBits, b->coeffError}};
    const detail::BalancedStreamRates split = detail::splitStreamRates(
        probes, a->meanBits + a->eigenBits + a->coeffBits, kMinSplitRate, kMaxSplitRate);
    return SplitResult{split.rates, split.slope};
}

// Stage 2b, adaptive rank: one pass at the final rates; a component is kept where it removes
// more error than its bits buy at the split's slope (the quantisers' own without a split).
Result<std::vector<uint8_t>> chooseRanksStage(const StreamRates& rates, double splitSlope,
                                              FullPasses& passes) {
    auto pass = passes.run(rates);
    if (!pass)
        return pass.status();
    return detail::chooseRanks(pass->problem, splitSlope > 0 ? splitSlope : pass->slope);
}

// The ranks' figures: components kept and the energy of those computed but not kept.
void rankStats(const Model& h, const detail::Decomposition& dec, const std::vector<uint8_t>& ranks,
               EncodeStats& stats) {
    const int blocks = h.layout.count();
    double rankSum = 0, discarded = 0;
    for (int b = 0; b < blocks; ++b) {
        int r = 0;
        TileStats& tile = stats.tiles[size_t(b)];
        for (int g = 0; g < h.groups(); ++g) {
            const int kept = ranks[size_t(g) * blocks + b];
            r += kept;
            // Components computed but not kept add their energy (a sum, no cancellation).
            for (int j = kept; j < h.k; ++j) {
                const double s = dec.singular[(size_t(g) * blocks + b) * h.k + j];
                tile.discarded += s * s;
            }
        }
        tile.rank = r;
        rankSum += r;
        discarded += tile.discarded;
    }
    stats.pcaMse = discarded / (double(h.count) * h.layout.paddedWidth * h.layout.paddedHeight * 3);
    stats.meanRank = rankSum / (double(blocks) * h.groups());
}

// Bytes per tile: the coded bits of each 8x8 DCT block of every plane, plus an equal share of
// each coefficient source's bytes among the blocks that keep that component.
void tileBytes(const Model& h, const std::vector<uint8_t>& ranks, const CodedParts& coded,
               EncodeStats& stats) {
    const int blocks = h.layout.count(), nc = h.components();
    const int per = h.layout.block / 8, dctW = h.layout.paddedWidth / 8;
    for (auto& t : stats.tiles)
        t.bytes = 0;
    for (const detail::CodedPlanes* cp : {&coded.mean, &coded.eigen})
        for (const auto& bits : cp->bits)
            for (size_t i = 0; i < bits.size(); ++i) {
                const int dx = int(i) % dctW, dy = int(i) / dctW;
                stats.tiles[size_t((dy / per) * h.layout.blocksX + dx / per)].bytes +=
                    bits[i] / 8.0;
            }
    const std::vector<size_t>& coeffBytes = coded.coeff.stats.bytes;
    for (int c = 0; c < nc && !coeffBytes.empty(); ++c) {
        const int g = c / std::max(1, h.k), j = c % std::max(1, h.k);
        int keeping = 0;
        for (int b = 0; b < blocks; ++b)
            keeping += j < ranks[size_t(g) * blocks + b];
        for (int b = 0; b < blocks && keeping > 0; ++b)
            if (j < ranks[size_t(g) * blocks + b])
                stats.tiles[size_t(b)].bytes += double(coeffBytes[size_t(c)]) / keeping;
    }
}

// Stage 2-3, profile Paper: the rate split and the ranks from coding passes at full rank, then
// the mean image, the eigenimages and the coefficients at the final rates. Returns the chunks.
Result<std::vector<Chunk>> encodePaperStreams(const Model& h, const detail::Decomposition& dec,
                                              const EncodeSettings& settings, Reporter& rep,
                                              double pcaEnd, double passEnd, bool balanced,
                                              Clock& clock, EncodeStats& stats) {
    const bool adaptive = settings.rank == RankMode::Adaptive;
    FullPasses passes{
        h, dec, settings.threads, rep, pcaEnd, passEnd, int(balanced) * 2 + int(adaptive), stats};
    SplitResult split{settings.rates, 0.0};
    if (balanced) {
        auto s = balanceRates(settings.rates, passes);
        if (!s)
            return s.status();
        split = *s;
        stats.phases.push_back({"split", clock.lap()});
    }
    const StreamRates& rates = split.rates;
    stats.rates = rates;
    stats.split = balanced ? RateSplit::Balanced : RateSplit::Manual;
    std::vector<uint8_t> ranks;
    if (adaptive) {
        auto r = chooseRanksStage(rates, split.slope, passes);
        if (!r)
            return r.status();
        ranks = std::move(*r);
        stats.phases.push_back({"rank", clock.lap()});
    } else {
        ranks = fixedRanks(h, dec);
    }
    std::vector<float> eigenYcc = dec.eigenYcc, coeff = dec.coeff;
    applyRanks(h, ranks, eigenYcc, coeff);
    rankStats(h, dec, ranks, stats);

    auto coded = codeAll(h, ranks, dec.meanYcc, eigenYcc, coeff, rates, settings.threads, false,
                         rep, passEnd, 0.92);
    if (!coded)
        return coded.status();
    stats.codingPasses++;
    stats.meanPlaneMse = meanMse(coded->mean.stats);
    stats.eigenPlaneMse = meanMse(coded->eigen.stats);
    for (const auto& p : coded->eigen.stats)
        stats.eigenPlaneRates.push_back(p.rate);
    stats.coeffMse = coded->coeff.stats.mse;
    stats.phases.push_back({"coding", clock.lap()});

    BundleSettings bs;
    bs.rates = rates;
    bs.solver = uint8_t(settings.pca.solver);
    bs.rankMode = uint8_t(settings.rank);
    std::vector<Chunk> chunks(5);
    chunks[0] = {bundle::kTagMeta, detail::writeMeta(h, bs)};
    chunks[1] = {bundle::kTagRank, ranks};
    chunks[2] = {bundle::kTagMean, detail::writeParts(coded->mean.payloads)};
    chunks[3] = {bundle::kTagEigen, detail::writeParts(coded->eigen.payloads)};
    chunks[4] = {bundle::kTagCoeff, std::move(coded->coeff.payload)};
    tileBytes(h, ranks, *coded, stats);
    return chunks;
}

// Stage 4: the bundle's bytes and the byte figures of its parts (META, RANK and the optional
// chunks count as meta).
void assembleBundle(const std::vector<Chunk>& chunks, const Model& h, EncodeResult& result) {
    EncodeStats& stats = result.stats;
    stats.metaBytes = chunks[0].payload.size() + chunks[1].payload.size() + bundle::kHeaderSize +
                      2 * bundle::kChunkOverhead;
    for (size_t i = 5; i < chunks.size(); ++i) // optional chunks (MODE)
        stats.metaBytes += chunks[i].payload.size() + bundle::kChunkOverhead;
    stats.meanBytes = chunks[2].payload.size() + bundle::kChunkOverhead;
    stats.eigenBytes = chunks[3].payload.size() + bundle::kChunkOverhead;
    stats.coeffBytes = chunks[4].payload.size() + bundle::kChunkOverhead;
    result.bundle = writeChunks(chunks);
    stats.bundleBytes = result.bundle.size();
    stats.inputBytes = uint64_t(h.count) * h.layout.width * h.layout.height * 3;
    stats.ratio = double(stats.inputBytes) / double(stats.bundleBytes);
}

// Stage 5: decode what was written (the model a reader gets, and the check that it mirrors),
// then choose the interpolation between the lights on it (leave-one-out over the captured
// lights, direction_interpolator.h), written as the optional INTP chunk.
Status decodeCheck(std::vector<Chunk>& chunks, int threads, ModelPlanes planes,
                   EncodeResult& result) {
    EncodeStats& stats = result.stats;
    auto model = decodeBundle(result.bundle, threads, planes);
    if (!model)
        return Status::error(ErrorCode::Internal,
                             "the encoder's bundle does not decode: " + model.status().message());
    result.model = std::move(*model);
    result.model.interpolation = chooseInterpolation(result.model, threads);
    if (result.model.interpolation.kind != InterpolationParams::Kind::Piecewise) {
        chunks.push_back({bundle::kTagInterp, detail::writeInterp(result.model.interpolation)});
        stats.metaBytes += chunks.back().payload.size() + bundle::kChunkOverhead;
        result.bundle = writeChunks(chunks);
        stats.bundleBytes = result.bundle.size();
        stats.ratio = double(stats.inputBytes) / double(stats.bundleBytes);
    }
    return Status::ok();
}

} // namespace

EncodeSettings resolveSettings(const EncodeSettings& s, int samples) {
    EncodeSettings r = s;
    if (s.profile != Profile::Rd) {
        r.block = fixedBlock(s); // the method's block
        return r;
    }
    // k is a cap (ranks are chosen per block): no more than the samples can carry.
    r.k = std::max(0, std::min(s.k, samples - 1));
    // With few lights the Gram matrix (m x m) is small: exact and cheaper than the sketch.
    if (s.pca.solver == PcaSolver::Randomized && samples <= kGramSamples)
        r.pca.solver = PcaSolver::Gram;
    return r;
}

const char* profileName(Profile p) {
    return p == Profile::Paper ? "paper" : "rd";
}

bool parseProfile(const std::string& name, Profile& out) {
    if (name == "rd")
        out = Profile::Rd;
    else if (name == "paper")
        out = Profile::Paper;
    else
        return false;
    return true;
}

CodedDomain effectiveDomain(const EncodeSettings& s, SampleFormat source) {
    if (s.domain)
        return *s.domain;
    return s.profile == Profile::Rd ? defaultDomain(source) : CodedDomain::Linear;
}

RateSplit usualSplit(RankMode rank) {
    return rank == RankMode::Adaptive ? RateSplit::Balanced : RateSplit::Manual;
}

RateSplit effectiveSplit(const EncodeSettings& s) {
    return s.split.value_or(usualSplit(s.rank));
}

const char* rateSplitName(RateSplit s) {
    return s == RateSplit::Balanced ? "balanced" : "manual";
}

bool parseRateSplit(const std::string& name, RateSplit& out) {
    if (name == "balanced")
        out = RateSplit::Balanced;
    else if (name == "manual")
        out = RateSplit::Manual;
    else
        return false;
    return true;
}

const char* rankModeName(RankMode m) {
    return m == RankMode::Fixed ? "fixed" : "adaptive";
}

bool parseRankMode(const std::string& name, RankMode& out) {
    if (name == "fixed")
        out = RankMode::Fixed;
    else if (name == "adaptive")
        out = RankMode::Adaptive;
    else
        return false;
    return true;
}

Status validateSettings(const EncodeSettings& s) {
    auto bad = [](const std::string& m) { return Status::error(ErrorCode::InvalidArgument, m); };
    if (s.k < 0 || s.k > bundle::kMaxK)
        return bad("k must be between 0 and " + std::to_string(bundle::kMaxK));
    if (s.block != 0 && s.block != 8 && s.block != 16 && s.block != 32)
        return bad("block size must be 8, 16 or 32 (or 0: auto)");
    for (double r : {s.rates.eigen, s.rates.coeff, s.rates.mean})
        if (!std::isfinite(r) || r < 0 || r > 16)
            return bad("rates must be between 0 and 16 bits");
    if (!std::isfinite(s.quality) || s.quality < 0 || s.quality > 100)
        return bad("quality must be between 0 and 100");
    if (s.profile == Profile::Rd && s.color != ColorMode::Mixed)
        return bad("the rd profile codes mixed channels only (use --profile paper for separated)");
    return Status::ok();
}

struct EncoderSession::Impl {
    const DataSet& data;
    std::optional<DecompositionKey> key;
    detail::Decomposition dec;
    explicit Impl(const DataSet& d) : data(d) {}
};

EncoderSession::EncoderSession(const DataSet& data) : impl_(std::make_unique<Impl>(data)) {}
EncoderSession::~EncoderSession() = default;
const DataSet& EncoderSession::data() const {
    return impl_->data;
}

Result<EncodeResult> EncoderSession::encode(const EncodeSettings& requested,
                                            const ProgressFn& progress) {
    RELUME_TRY(validateSettings(requested));
    const DataSet& data = impl_->data;
    EncodeSettings settings = resolveSettings(requested, data.stack.count);
    RELUME_TRY(checkInput(data));

    Clock clock, total;
    EncodeResult result;
    EncodeStats& stats = result.stats;
    // 0. The block size (a trial on a sample of the image when auto: the first tenth).
    constexpr double kTrialShare = 0.1;
    const bool trial = settings.block == 0;
    auto choice = chooseBlockSize(data, settings, [&](std::string_view stage, double f) {
        return !progress || progress(stage, kTrialShare * f);
    });
    if (!choice)
        return choice.status();
    stats.block = *choice;
    settings.block = choice->block;
    if (trial)
        stats.phases.push_back({"block size", clock.lap()});
    const ProgressFn shifted = [&](std::string_view stage, double f) {
        return !progress || progress(stage, kTrialShare + (1 - kTrialShare) * f);
    };
    Reporter rep(trial ? shifted : progress);
    Model h = modelHeader(data, settings);

    // 1. PCA per block (kept for the next call when its key is unchanged).
    const DecompositionKey key{settings.block, settings.k, settings.color, h.domain, settings.pca};
    const bool adaptive = settings.rank == RankMode::Adaptive;
    const double pcaEnd = impl_->key && *impl_->key == key ? 0.0 : 0.7;
    const bool balanced = effectiveSplit(settings) == RateSplit::Balanced && h.components() > 0;
    const double passEnd = adaptive || balanced ? pcaEnd + (0.9 - pcaEnd) / 2 : pcaEnd;
    RELUME_TRY(decomposeStage(data, h, settings, key, impl_->key, impl_->dec, rep, pcaEnd, stats));
    const detail::Decomposition& dec = impl_->dec;
    stats.phases.push_back({"pca", clock.lap()});

    // 2-3. The profile's streams: ranks, rates and the coded mean, eigenimages and coefficients.
    std::vector<Chunk> chunks;
    if (settings.profile == Profile::Rd) {
        auto rd = encodeRdStreamsStage(data, h, dec, settings, rep, pcaEnd, stats);
        if (!rd)
            return rd.status();
        chunks = std::move(*rd);
        stats.phases.push_back({"coding", clock.lap()});
    } else {
        auto paper =
            encodePaperStreams(h, dec, settings, rep, pcaEnd, passEnd, balanced, clock, stats);
        if (!paper)
            return paper.status();
        chunks = std::move(*paper);
    }

    // 4. The bundle.
    assembleBundle(chunks, h, result);
    stats.phases.push_back({"bundle", clock.lap()});

    // 5. Decode what was written.
    const bool packed = settings.packedModel && settings.profile == Profile::Rd;
    RELUME_TRY(decodeCheck(chunks, settings.threads,
                           packed ? ModelPlanes::Packed : ModelPlanes::Full, result));
    stats.phases.push_back({"decode", clock.lap()});
    if (!rep.report("decode", 0.95))
        return cancelledStatus();

    // 6. The error against the input.
    if (settings.evaluate) {
        auto metrics =
            evaluateModel(data, result.model, settings.threads, [&](std::string_view, double f) {
                return rep.report("evaluate", 0.95 + 0.05 * f);
            });
        if (!metrics)
            return metrics.status();
        stats.metrics = std::move(*metrics);
        stats.evaluated = true;
        stats.phases.push_back({"evaluate", clock.lap()});
    }
    stats.totalSeconds = total.lap();
    rep.report("done", 1.0);
    return result;
}

Result<EncodeResult> encodeDataSet(const DataSet& data, const EncodeSettings& settings,
                                   const ProgressFn& progress) {
    EncoderSession session(data);
    return session.encode(settings, progress);
}

} // namespace relume
