#include "relume/encoder.h"

#include "block_decomposition.h"
#include "bundle_meta.h"
#include "relume/bundle_format.h"
#include "relume/coefficient_codec.h"
#include "relume/parallel.h"
#include "relume/plane_codec.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>

namespace relume {

namespace {

// R_Y : R_Cr : R_Cb = 2 : 1 : 1 with the mean over the three channels equal to the given rate.
constexpr double kChannelRateFactor[3] = {1.5, 0.75, 0.75};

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

// Serialises progress calls from worker threads and remembers a cancel.
class Reporter {
public:
    explicit Reporter(const ProgressFn& fn) : fn_(fn) {}
    bool report(std::string_view stage, double fraction) {
        if (cancelled_)
            return false;
        if (!fn_)
            return true;
        std::lock_guard lock(mutex_);
        if (!fn_(stage, std::clamp(fraction, 0.0, 1.0)))
            cancelled_ = true;
        return !cancelled_;
    }
    bool cancelled() const { return cancelled_; }

private:
    const ProgressFn& fn_;
    std::mutex mutex_;
    std::atomic<bool> cancelled_{false};
};

Status cancelledStatus() { return Status::error(ErrorCode::Cancelled, "encoding cancelled"); }

struct CodedPlanes {
    std::vector<std::vector<uint8_t>> payloads;
    std::vector<PlaneStats> stats;
    std::vector<std::vector<double>> bits; // per plane, per 8x8 block
};

Result<CodedPlanes> codePlanes(const std::vector<float>& planes, int count, int pw, int ph,
                               double rate, int threads, Reporter& rep, const char* stage,
                               double f0, double f1) {
    const size_t ps = size_t(pw) * ph;
    CodedPlanes out;
    out.payloads.resize(size_t(count));
    out.stats.resize(size_t(count));
    out.bits.resize(size_t(count));
    std::mutex m;
    Status first;
    std::atomic<int> done{0};
    parallelFor(count, threads, [&](int i, int) {
        if (rep.cancelled())
            return;
        ByteWriter w;
        out.bits[size_t(i)].assign(ps / 64, 0.0);
        Status s = encodePlane(planes.data() + size_t(i) * ps, pw, ph,
                               rate * kChannelRateFactor[i % 3], w, nullptr,
                               &out.stats[size_t(i)], &out.bits[size_t(i)]);
        if (!s) {
            std::lock_guard lock(m);
            if (first)
                first = s;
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

double meanMse(const std::vector<PlaneStats>& stats) {
    double s = 0;
    for (const auto& p : stats)
        s += p.mse;
    return stats.empty() ? 0 : s / double(stats.size());
}

} // namespace

Status validateSettings(const EncodeSettings& s) {
    auto bad = [](const std::string& m) { return Status::error(ErrorCode::InvalidArgument, m); };
    if (s.k < 0 || s.k > bundle::kMaxK)
        return bad("k must be between 0 and " + std::to_string(bundle::kMaxK));
    if (s.block != 8 && s.block != 16 && s.block != 32)
        return bad("block size must be 8, 16 or 32");
    for (double r : {s.rateEigen, s.rateCoeff, s.rateMean})
        if (!std::isfinite(r) || r < 0 || r > 16)
            return bad("rates must be between 0 and 16 bits");
    return Status::ok();
}

Result<EncodeResult> encodeDataSet(const DataSet& data, const EncodeSettings& settings,
                                   const ProgressFn& progress) {
    RELUME_TRY(validateSettings(settings));
    const ImageStack& st = data.stack;
    if (st.count <= 0 || st.width <= 0 || st.height <= 0)
        return Status::error(ErrorCode::BadInput, "the data set holds no images");
    if (data.names.size() != size_t(st.count) || data.directions.size() != size_t(st.count))
        return Status::error(ErrorCode::BadInput, "the data set's lights and images disagree");

    Reporter rep(progress);
    Clock clock, total;
    EncodeResult result;
    EncodeStats& stats = result.stats;

    Model h;
    h.layout = BlockLayout(st.width, st.height, settings.block);
    h.count = st.count;
    h.k = settings.k;
    h.color = settings.color;
    h.transfer = st.transfer;
    h.sourceFormat = st.format;
    h.names = data.names;
    h.directions = data.directions;
    const int nc = h.components(), blocks = h.layout.count();
    const int pw = h.layout.paddedWidth, ph = h.layout.paddedHeight;

    // 1. PCA per block.
    std::atomic<int> blocksDone{0};
    bool cancelled = false;
    detail::Decomposition dec = detail::decomposeBlocks(
        data, h, settings,
        [&] { return rep.report("pca", 0.75 * (++blocksDone) / blocks); }, cancelled);
    if (cancelled || rep.cancelled())
        return cancelledStatus();
    stats.tiles = std::move(dec.tiles);
    stats.pcaMse = dec.discardedEnergy / (double(h.count) * pw * ph * 3);
    stats.phases.push_back({"pca", clock.lap()});

    // 2. Mean and eigenimage planes.
    auto mean = codePlanes(dec.meanYcc, 3, pw, ph, settings.rateMean, settings.threads, rep,
                           "mean", 0.75, 0.77);
    if (!mean)
        return mean.status();
    stats.phases.push_back({"mean", clock.lap()});
    auto eigen = codePlanes(dec.eigenYcc, nc * 3, pw, ph, settings.rateEigen, settings.threads,
                            rep, "eigenimages", 0.77, 0.88);
    if (!eigen)
        return eigen.status();
    stats.phases.push_back({"eigenimages", clock.lap()});
    stats.meanPlaneMse = meanMse(mean->stats);
    stats.eigenPlaneMse = meanMse(eigen->stats);
    for (const auto& p : eigen->stats)
        stats.eigenPlaneRates.push_back(p.rate);

    // 3. Relighting coefficients.
    ByteWriter coeffOut;
    CoefficientStats cstats;
    RELUME_TRY(encodeCoefficients(dec.coeff, h.count, nc, blocks, settings.rateCoeff,
                                  settings.threads, coeffOut, nullptr, &cstats));
    stats.coeffMse = cstats.mse;
    if (!rep.report("coefficients", 0.92))
        return cancelledStatus();
    stats.phases.push_back({"coefficients", clock.lap()});

    // 4. The bundle.
    BundleSettings bs;
    bs.rateEigen = settings.rateEigen;
    bs.rateCoeff = settings.rateCoeff;
    bs.rateMean = settings.rateMean;
    bs.solver = uint8_t(settings.pca.solver);
    std::vector<Chunk> chunks(4);
    chunks[0] = {bundle::kTagMeta, detail::writeMeta(h, bs)};
    chunks[1] = {bundle::kTagMean, detail::writeParts(mean->payloads)};
    chunks[2] = {bundle::kTagEigen, detail::writeParts(eigen->payloads)};
    chunks[3] = {bundle::kTagCoeff, coeffOut.take()};
    stats.metaBytes = chunks[0].payload.size() + bundle::kHeaderSize + bundle::kChunkOverhead;
    stats.meanBytes = chunks[1].payload.size() + bundle::kChunkOverhead;
    stats.eigenBytes = chunks[2].payload.size() + bundle::kChunkOverhead;
    stats.coeffBytes = chunks[3].payload.size() + bundle::kChunkOverhead;
    result.bundle = writeChunks(chunks);
    stats.bundleBytes = result.bundle.size();
    stats.inputBytes = uint64_t(h.count) * st.width * st.height * 3;
    stats.ratio = double(stats.inputBytes) / double(stats.bundleBytes);

    // Bytes per tile: the coded bits of each 8x8 DCT block of every plane, plus an equal share
    // of the coefficient bytes.
    const int per = h.layout.block / 8, dctW = pw / 8;
    auto addPlaneBits = [&](const CodedPlanes& cp) {
        for (const auto& bits : cp.bits)
            for (size_t i = 0; i < bits.size(); ++i) {
                const int dx = int(i) % dctW, dy = int(i) / dctW;
                stats.tiles[size_t((dy / per) * h.layout.blocksX + dx / per)].bytes +=
                    bits[i] / 8.0;
            }
    };
    addPlaneBits(*mean);
    addPlaneBits(*eigen);
    for (auto& t : stats.tiles)
        t.bytes += double(stats.coeffBytes) / blocks;
    stats.phases.push_back({"bundle", clock.lap()});

    // 5. Decode what was written: the model a reader gets, and the check that it mirrors.
    auto model = decodeBundle(result.bundle, settings.threads);
    if (!model)
        return Status::error(ErrorCode::Internal,
                             "the encoder's bundle does not decode: " + model.status().message());
    result.model = std::move(*model);
    stats.phases.push_back({"decode", clock.lap()});
    if (!rep.report("decode", 0.95))
        return cancelledStatus();

    if (settings.evaluate) {
        auto metrics = evaluateModel(data, result.model, settings.threads,
                                     [&](std::string_view, double f) {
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

} // namespace relume
