// The benchmark's sweeps over the codec's stages. Stages are coded by the encoder's own stage
// functions (encode/paper_stages.h: the plane and coefficient streams, the 2:1:1 channel split),
// so a sweep point is the stream encodeDataSet would write for the same settings.
#include "relume/bench_sweeps.h"

#include "encode/paper_stages.h"
#include "pca/block_decomposition.h"
#include "relume/color.h"
#include "relume/light_grid.h"
#include "relume/metrics.h"
#include "relume/parallel.h"
#include "relume/stream_rates.h"
#include "util/serial_progress.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <numbers>

namespace relume {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Status cancelled() {
    return Status::error(ErrorCode::Cancelled, "benchmark cancelled");
}

uint64_t splitmix(uint64_t& s) {
    uint64_t z = (s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}
double uniform01(uint64_t& s) {
    return double(splitmix(s) >> 11) * (1.0 / 9007199254740992.0);
}

// A plane stream of an unquantised model, every tile coded: the encoder's own plane coder
// (paper_stages.h) at the stream's rate split over Y, Cr, Cb as the encoder splits it.
Result<CodedStage> codePlaneStage(const Model& exact, const std::vector<float>& planes, int count,
                                  double rate, int threads) {
    const ProgressFn none;
    detail::SerialProgress rep(none);
    auto coded =
        detail::codePlanes(exact.layout, planes, count, detail::wholePlanes(exact.layout, count),
                           detail::planeRates(rate, count), true, threads, rep, "", 0, 0);
    if (!coded)
        return coded.status();
    CodedStage out;
    out.values = std::move(coded->reconstructed);
    out.payloads = std::move(coded->payloads);
    double sum = 0;
    for (int i = 0; i < count; ++i) {
        out.bytes += out.payloads[size_t(i)].size();
        sum += coded->stats[size_t(i)].mse;
    }
    out.mse = count > 0 ? sum / count : 0;
    return out;
}

// Per-image sums reduced in index order: figures do not depend on the thread count.
StackError errorFromSse(const std::vector<double>& sse, const DataSet& data) {
    double total = 0;
    for (double v : sse)
        total += v;
    const double n = double(data.stack.width) * data.stack.height * 3 * data.count();
    StackError e;
    e.mse8 = n > 0 ? total / n : 0;
    e.psnr = psnrFromMse(e.mse8);
    return e;
}

Status checkMatch(const DataSet& data, const Model& model) {
    if (data.count() != model.count || data.stack.width != model.layout.width ||
        data.stack.height != model.layout.height)
        return Status::error(ErrorCode::InvalidArgument,
                             "the model does not match the data set (size or image count)");
    return Status::ok();
}

} // namespace

uint8_t DisplayQuantizer::operator()(float v) const {
    return srgb_ ? linearToSrgb8(v) : linearTo8(v);
}

double displaySse(const DataSet& data, int image, const ImageF& img, const DisplayQuantizer& q) {
    const std::vector<uint8_t> ref = data.stack.display8(image);
    const size_t n = std::min(ref.size(), img.data.size());
    double s = 0;
    for (size_t i = 0; i < n; ++i) {
        const double d = double(ref[i]) - double(q(img.data[i]));
        s += d * d;
    }
    return s;
}

Result<StackError> stackError(const DataSet& data, const Model& model, int threads) {
    RELUME_TRY(checkMatch(data, model));
    const DisplayQuantizer q(model.transfer);
    std::vector<double> sse(size_t(data.count()), 0.0);
    parallelFor(data.count(), threads,
                [&](int i, int) { sse[size_t(i)] = displaySse(data, i, model.reconstruct(i), q); });
    return errorFromSse(sse, data);
}

Result<Model> unquantizedModel(const DataSet& data, const EncodeSettings& settings,
                               const ProgressFn& progress) {
    RELUME_TRY(validateSettings(settings));
    const ImageStack& st = data.stack;
    if (st.count <= 0 || st.width <= 0 || st.height <= 0 ||
        data.directions.size() != size_t(st.count))
        return Status::error(ErrorCode::BadInput, "the data set holds no images or no lights");
    Model h;
    h.layout = BlockLayout(st.width, st.height, fixedBlock(settings));
    h.count = st.count;
    h.k = settings.k;
    h.color = settings.color;
    h.transfer = st.transfer;
    h.sourceFormat = st.format;
    h.names = data.names;
    h.names.resize(size_t(st.count));
    h.directions = data.directions;
    h.grid = detectGrid(h.directions);
    detail::SerialProgress rep(progress);
    std::atomic<int> done{0};
    const int blocks = h.layout.count();
    bool stop = false;
    detail::Decomposition d = detail::decomposeBlocks(
        data, h, settings, [&] { return rep("pca", double(++done) / blocks); }, stop);
    if (stop || rep.cancelled())
        return cancelled();
    h.meanYcc = std::move(d.meanYcc);
    h.eigenYcc = std::move(d.eigenYcc);
    h.coeff = std::move(d.coeff);
    h.buildRgb();
    return h;
}

Model truncateComponents(const Model& model, int k) {
    k = std::clamp(k, 0, model.k);
    Model t = model;
    t.k = k;
    const int K = model.k, groups = model.color == ColorMode::Mixed ? 1 : 3;
    const int ncOld = model.components(), ncNew = t.components(), blocks = model.layout.count();
    const size_t ps = model.planeSize();
    t.eigenYcc.assign(size_t(ncNew) * 3 * ps, 0.0f);
    t.coeff.assign(size_t(model.count) * ncNew * blocks, 0.0f);
    for (int g = 0; g < groups; ++g)
        for (int j = 0; j < k; ++j) {
            const int from = g * K + j, to = g * k + j;
            std::copy_n(model.eigenYcc.begin() + ptrdiff_t(size_t(from) * 3 * ps), 3 * ps,
                        t.eigenYcc.begin() + ptrdiff_t(size_t(to) * 3 * ps));
            for (int s = 0; s < model.count; ++s)
                std::copy_n(model.coeff.begin() + ptrdiff_t((size_t(s) * ncOld + from) * blocks),
                            blocks, t.coeff.begin() + ptrdiff_t((size_t(s) * ncNew + to) * blocks));
        }
    t.buildRgb();
    return t;
}

Result<std::vector<ComponentRow>> sweepComponents(const DataSet& data, ColorMode color, int kMax,
                                                  const PcaOptions& pca, int threads,
                                                  const ProgressFn& progress) {
    if (kMax < 1)
        return Status::error(ErrorCode::InvalidArgument, "kMax must be at least 1");
    EncodeSettings s;
    s.profile = Profile::Paper; // the PCA of the method in linear radiance, either colour mode
    s.k = kMax;
    s.color = color;
    s.pca = pca;
    s.threads = threads;
    detail::SerialProgress rep(progress);
    auto exact =
        unquantizedModel(data, s, [&](std::string_view st, double f) { return rep(st, 0.6 * f); });
    if (!exact)
        return exact.status();
    const Model& M = *exact;
    const int K = M.k, m = M.count, W = M.layout.width, H = M.layout.height;
    const int pw = M.layout.paddedWidth, nc = M.components(), blocks = M.layout.count();
    const size_t ps = M.planeSize();
    const int groups = color == ColorMode::Mixed ? 1 : 3;
    const DisplayQuantizer q(M.transfer);
    std::vector<double> sse8(size_t(m) * K, 0.0), sseLin(size_t(m) * K, 0.0);
    std::atomic<int> done{0};
    parallelFor(m, threads, [&](int i, int) {
        if (rep.cancelled())
            return;
        const std::vector<uint8_t> ref = data.stack.display8(i);
        const ImageF truth = data.stack.linearImage(i);
        std::vector<float> acc(size_t(W) * H * 3);
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x)
                for (int c = 0; c < 3; ++c)
                    acc[(size_t(y) * W + x) * 3 + c] = M.meanRgb[(size_t(y) * pw + x) * 3 + c];
        for (int kk = 0; kk < K; ++kk) {
            for (int g = 0; g < groups; ++g) {
                const int comp = g * K + kk;
                const float* a = M.coeff.data() + (size_t(i) * nc + comp) * blocks;
                const float* e = M.eigenRgb.data() + size_t(comp) * ps * 3;
                for (int y = 0; y < H; ++y) {
                    const float* ar = a + (y / M.layout.block) * M.layout.blocksX;
                    const float* er = e + size_t(y) * pw * 3;
                    float* dst = &acc[size_t(y) * W * 3];
                    for (int x = 0; x < W; ++x) {
                        const float w = ar[x / M.layout.block];
                        dst[x * 3 + 0] += w * er[x * 3 + 0];
                        dst[x * 3 + 1] += w * er[x * 3 + 1];
                        dst[x * 3 + 2] += w * er[x * 3 + 2];
                    }
                }
            }
            double s8 = 0, sl = 0;
            for (size_t p = 0; p < size_t(W) * H; ++p) {
                float yr[3], yt[3];
                const float* v = &acc[p * 3];
                const float* t = &truth.data[p * 3];
                for (int c = 0; c < 3; ++c) {
                    const double d = double(ref[p * 3 + c]) - double(q(v[c]));
                    s8 += d * d;
                }
                rgbToYcc(v[0], v[1], v[2], yr[0], yr[1], yr[2]);
                rgbToYcc(t[0], t[1], t[2], yt[0], yt[1], yt[2]);
                for (int c = 0; c < 3; ++c)
                    sl += double(yr[c] - yt[c]) * double(yr[c] - yt[c]);
            }
            sse8[size_t(i) * K + kk] = s8;
            sseLin[size_t(i) * K + kk] = sl;
        }
        rep("evaluate", 0.6 + 0.4 * double(++done) / m);
    });
    if (rep.cancelled())
        return cancelled();
    const double n = double(W) * H * 3 * m;
    std::vector<ComponentRow> rows;
    for (int kk = 0; kk < K; ++kk) {
        double a = 0, b = 0;
        for (int i = 0; i < m; ++i) {
            a += sse8[size_t(i) * K + kk];
            b += sseLin[size_t(i) * K + kk];
        }
        ComponentRow r;
        r.k = kk + 1;
        r.mse8 = a / n;
        r.psnr = psnrFromMse(r.mse8);
        r.mseLinear = b / n;
        rows.push_back(r);
    }
    return rows;
}

Result<CodedStage> codeMeanStage(const Model& exact, double rate, int threads) {
    return codePlaneStage(exact, exact.meanYcc, 3, rate, threads);
}

Result<CodedStage> codeEigenStage(const Model& exact, double rate, int threads) {
    return codePlaneStage(exact, exact.eigenYcc, exact.components() * 3, rate, threads);
}

// The encoder's coefficient coder (paper_stages.h), every block keeping every component.
Result<CodedStage> codeCoefficientStage(const Model& exact, double rate, int threads) {
    const std::vector<uint8_t> full(size_t(exact.groups()) * exact.layout.count(),
                                    uint8_t(exact.k));
    auto coded = detail::codeCoefficients(exact, full, exact.coeff, rate, threads, true);
    if (!coded)
        return coded.status();
    CodedStage out;
    out.values = std::move(coded->reconstructed);
    out.payloads.push_back(std::move(coded->payload));
    out.bytes = out.payloads[0].size();
    out.mse = coded->stats.mse;
    if (out.values.size() != exact.coeff.size())
        return Status::error(ErrorCode::Internal, "coefficient coder returned no reconstruction");
    return out;
}

Model withStages(const Model& exact, const CodedStage* mean, const CodedStage* eigen,
                 const CodedStage* coeff) {
    Model m = exact;
    if (mean)
        m.meanYcc = mean->values;
    if (eigen)
        m.eigenYcc = eigen->values;
    if (coeff)
        m.coeff = coeff->values;
    m.buildRgb();
    return m;
}

namespace {

Result<std::vector<StageRow>> sweepStage(const DataSet& data, const Model& exact,
                                         const std::vector<double>& rates, int threads,
                                         bool eigenStage) {
    RELUME_TRY(checkMatch(data, exact));
    std::vector<StageRow> rows;
    for (double r : rates) {
        auto st = eigenStage ? codeEigenStage(exact, r, threads)
                             : codeCoefficientStage(exact, r, threads);
        if (!st)
            return st.status();
        const Model m = eigenStage ? withStages(exact, nullptr, &*st, nullptr)
                                   : withStages(exact, nullptr, nullptr, &*st);
        auto err = stackError(data, m, threads);
        if (!err)
            return err.status();
        StageRow row;
        row.rate = r;
        row.bytes = st->bytes;
        row.stageMse = st->mse;
        row.stagePsnr = psnrFromMse(st->mse, 1.0);
        row.psnr = err->psnr;
        rows.push_back(row);
    }
    return rows;
}

} // namespace

Result<std::vector<StageRow>> sweepEigenRate(const DataSet& data, const Model& exact,
                                             const std::vector<double>& rates, int threads) {
    return sweepStage(data, exact, rates, threads, true);
}

Result<std::vector<StageRow>> sweepCoeffRate(const DataSet& data, const Model& exact,
                                             const std::vector<double>& rates, int threads) {
    return sweepStage(data, exact, rates, threads, false);
}

Result<std::vector<RdRow>> sweepRateDistortion(const DataSet& data, const std::vector<int>& ks,
                                               const std::vector<double>& ratesEigen,
                                               const std::vector<double>& ratesCoeff,
                                               const EncodeSettings& base,
                                               const ProgressFn& progress) {
    detail::SerialProgress rep(progress);
    std::vector<RdRow> rows;
    const size_t total = ks.size() * ratesEigen.size() * ratesCoeff.size();
    size_t done = 0;
    for (int k : ks) {
        EncoderSession session(data);
        for (double rb : ratesEigen)
            for (double ra : ratesCoeff) {
                EncodeSettings s = base;
                s.k = k;
                s.rates.eigen = rb;
                s.rates.coeff = ra;
                s.evaluate = false; // stackError gives evaluateModel's figure, cheaper
                const auto t0 = std::chrono::steady_clock::now();
                auto r = session.encode(s);
                const double seconds = secondsSince(t0);
                if (!r)
                    return r.status();
                auto err = stackError(data, r->model, base.threads);
                if (!err)
                    return err.status();
                RdRow row;
                row.k = k;
                row.rank = s.rank;
                row.rates.eigen = rb;
                row.rates.coeff = ra;
                row.rates.mean = s.rates.mean;
                row.meanRank = r->stats.meanRank;
                row.bytes = r->stats.bundleBytes;
                row.ratio = r->stats.ratio;
                row.psnr = err->psnr;
                row.seconds = seconds;
                rows.push_back(row);
                if (!rep("rate-distortion", double(++done) / double(total)))
                    return cancelled();
            }
    }
    return rows;
}

Result<std::vector<SolverRow>> sweepSolvers(const DataSet& data,
                                            const std::vector<PcaSolver>& solvers,
                                            const std::vector<int>& ks, const EncodeSettings& base,
                                            const ProgressFn& progress) {
    detail::SerialProgress rep(progress);
    std::vector<SolverRow> rows;
    size_t done = 0;
    for (PcaSolver solver : solvers)
        for (int k : ks) {
            EncodeSettings s = base;
            s.k = k;
            s.pca.solver = solver;
            s.evaluate = false;
            const auto t0 = std::chrono::steady_clock::now();
            auto r = encodeDataSet(data, s);
            const double seconds = secondsSince(t0);
            if (!r)
                return r.status();
            auto err = stackError(data, r->model, base.threads);
            if (!err)
                return err.status();
            SolverRow row;
            row.solver = solver;
            row.k = k;
            row.encodeSeconds = seconds;
            for (const auto& p : r->stats.phases)
                if (p.name == "pca")
                    row.pcaSeconds = p.seconds;
            row.psnr = err->psnr;
            row.bytes = r->stats.bundleBytes;
            rows.push_back(row);
            if (!rep("solvers", double(++done) / double(solvers.size() * ks.size())))
                return cancelled();
        }
    return rows;
}

std::vector<Light> benchLights(const Model& model, int count, bool onGrid, uint64_t seed) {
    std::vector<Light> lights;
    if (count <= 0 || model.directions.empty())
        return lights;
    uint64_t rng = seed * 0x2545f4914f6cdd1dull + 1;
    const int m = int(model.directions.size());
    std::vector<int> used;
    for (int l = 0; l < count; ++l) {
        Light light;
        light.intensity = 1.0 / count;
        if (onGrid) {
            int s = 0;
            for (int tries = 0; tries < 64; ++tries) { // distinct samples while there are enough
                s = int(splitmix(rng) % uint64_t(m));
                if (std::find(used.begin(), used.end(), s) == used.end() || int(used.size()) >= m)
                    break;
            }
            used.push_back(s);
            light.dir = model.directions[size_t(s)];
        } else if (model.grid.isGrid) {
            const auto& th = model.grid.theta;
            const auto& ph = model.grid.phi;
            const double t = th.front() + uniform01(rng) * (th.back() - th.front());
            const double p = model.grid.phiWraps
                                 ? uniform01(rng) * 2.0 * std::numbers::pi
                                 : ph.front() + uniform01(rng) * (ph.back() - ph.front());
            light.dir = anglesToDirection(t, p);
        } else {
            // Scattered: midway between a sample and its nearest neighbour.
            const int s = int(splitmix(rng) % uint64_t(m));
            const Eigen::Vector3d a = model.directions[size_t(s)];
            int best = s;
            double bestDot = -2;
            for (int j = 0; j < m; ++j)
                if (j != s && a.dot(model.directions[size_t(j)]) > bestDot) {
                    bestDot = a.dot(model.directions[size_t(j)]);
                    best = j;
                }
            const Eigen::Vector3d mid = a + model.directions[size_t(best)];
            light.dir = mid.norm() > 1e-9 ? Eigen::Vector3d(mid.normalized()) : a;
        }
        lights.push_back(light);
    }
    return lights;
}

ImageF truthFromSamples(const DataSet& data, const std::vector<Light>& lights) {
    ImageF out(data.stack.width, data.stack.height, 3);
    for (const Light& l : lights) {
        int found = -1;
        for (int i = 0; i < data.count(); ++i)
            if (data.directions[size_t(i)].dot(l.dir.normalized()) > 1 - 1e-9) {
                found = i;
                break;
            }
        if (found < 0)
            return {};
        const ImageF img = data.stack.linearImage(found);
        for (size_t v = 0; v < img.data.size(); ++v)
            out.data[v] += float(l.intensity * l.color[int(v % 3)]) * img.data[v];
    }
    return out;
}

double bestSeconds(const std::function<void()>& fn, int runs) {
    std::vector<double> t;
    for (int i = 0; i < std::max(1, runs); ++i) {
        const auto t0 = std::chrono::steady_clock::now();
        fn();
        t.push_back(secondsSince(t0));
    }
    return *std::min_element(t.begin(), t.end());
}

std::vector<RelightRow> timeRelighting(const RelightEngine& engine, const std::vector<int>& counts,
                                       bool onGrid, const TruthFn& truth, int runs, int threads) {
    std::vector<RelightRow> rows;
    const DisplayQuantizer q(engine.model().transfer);
    for (int n : counts) {
        const std::vector<Light> lights =
            benchLights(engine.model(), n, onGrid, uint64_t(n) * 7919 + 17);
        RelightRow row;
        row.lights = n;
        row.onGrid = onGrid;
        ImageF img; // reused from run to run, as a viewer reuses its frame
        row.seconds = bestSeconds([&] { engine.relight(lights, img, threads); }, runs);
        row.combineSeconds = bestSeconds([&] { (void)engine.combine(lights); }, runs);
        const ImageF ref = truth ? truth(lights) : ImageF();
        if (!ref.empty() && ref.data.size() == img.data.size()) {
            double s = 0;
            for (size_t v = 0; v < img.data.size(); ++v) {
                const double d = double(q(ref.data[v])) - double(q(img.data[v]));
                s += d * d;
            }
            row.psnr = psnrFromMse(s / double(img.data.size()));
        }
        rows.push_back(row);
    }
    return rows;
}

double streamSeconds(size_t bytes, int runs, int threads) {
    if (bytes == 0)
        return 0;
    std::vector<uint8_t> src(bytes, 1), dst(bytes, 0);
    const int parts = resolveThreads(threads);
    const size_t chunk = (bytes + size_t(parts) - 1) / size_t(parts);
    return bestSeconds(
        [&] {
            parallelFor(parts, parts, [&](int i, int) {
                const size_t a = size_t(i) * chunk, b = std::min(bytes, a + chunk);
                if (a < b)
                    std::memcpy(dst.data() + a, src.data() + a, b - a);
            });
        },
        runs);
}

size_t frameBytes(const Model& model) {
    return (model.eigenRgb.size() + model.meanRgb.size()) * sizeof(float);
}

Model syntheticModel(int width, int height, int k, int thetaCount, int phiCount, uint64_t seed) {
    Model m;
    m.layout = BlockLayout(std::max(1, width), std::max(1, height), 16);
    m.k = std::max(0, k);
    m.count = std::max(1, thetaCount) * std::max(1, phiCount);
    for (int i = 0; i < std::max(1, thetaCount); ++i)
        for (int j = 0; j < std::max(1, phiCount); ++j) {
            const double theta = (i + 0.5) / std::max(1, thetaCount) * 0.5 * std::numbers::pi;
            m.directions.push_back(
                anglesToDirection(theta, double(j) / std::max(1, phiCount) * 2 * std::numbers::pi));
            m.names.push_back("synthetic_" + std::to_string(m.names.size()) + ".png");
        }
    m.grid = detectGrid(m.directions);
    uint64_t rng = seed;
    const size_t ps = m.planeSize();
    // RGB planes only: the frame cost is what is measured; the YCrCb planes would double memory.
    m.eigenRgb.resize(size_t(m.components()) * ps * 3);
    for (float& v : m.eigenRgb)
        v = float(uniform01(rng) * 0.1 - 0.05);
    m.meanRgb.resize(ps * 3);
    for (float& v : m.meanRgb)
        v = float(uniform01(rng) * 0.5);
    m.coeff.resize(size_t(m.count) * m.components() * m.layout.count());
    for (float& v : m.coeff)
        v = float(uniform01(rng) * 2 - 1);
    return m;
}

} // namespace relume
