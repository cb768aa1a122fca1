// Held-out evaluation (heldout.h): leave every n-th light out, encode the rest, relight at the
// held-out directions and compare with the photographs and with per-pixel PTM and HSH fits.
#include "relume/heldout.h"

#include "relume/color.h"
#include "relume/light_grid.h"
#include "relume/metrics.h"
#include "relume/parallel.h"
#include "relume/relight.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cstring>
#include <memory>

namespace relume {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double pooledPsnr(const std::vector<double>& sse, size_t valuesPerImage) {
    double s = 0;
    for (double v : sse)
        s += v;
    return sse.empty() ? 0 : psnrFromMse(s / (double(valuesPerImage) * double(sse.size())));
}

double sse8(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
    double s = 0;
    for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
        const double d = double(a[i]) - double(b[i]);
        s += d * d;
    }
    return s;
}

} // namespace

DataSet subsetDataSet(const DataSet& data, const std::vector<int>& keep) {
    DataSet out;
    out.source = data.source;
    const ImageStack& st = data.stack;
    const size_t values = size_t(st.width) * st.height * 3;
    out.stack.allocate(st.width, st.height, int(keep.size()), st.format, st.transfer);
    for (size_t j = 0; j < keep.size(); ++j) {
        const int i = keep[j];
        out.names.push_back(data.names[size_t(i)]);
        out.directions.push_back(data.directions[size_t(i)]);
        if (st.format == SampleFormat::UInt8)
            std::memcpy(out.stack.u8Image(int(j)), st.u8.data() + size_t(i) * values, values);
        else if (st.format == SampleFormat::UInt16)
            std::memcpy(out.stack.u16Image(int(j)), st.u16.data() + size_t(i) * values,
                        values * sizeof(uint16_t));
        else
            std::memcpy(out.stack.f32Image(int(j)), st.f32.data() + size_t(i) * values,
                        values * sizeof(float));
    }
    out.grid = detectGrid(out.directions);
    out.fileBytes = data.count() > 0 ? data.fileBytes * keep.size() / size_t(data.count()) : 0;
    return out;
}

Eigen::MatrixXd basisFitWeights(BasisKind kind, int order, const std::vector<Eigen::Vector3d>& kept,
                                const std::vector<Eigen::Vector3d>& queries) {
    const int T = basisTerms(kind, order), n = int(kept.size());
    Eigen::MatrixXd phi(n, T), q(int(queries.size()), T);
    Eigen::VectorXd row(T);
    for (int i = 0; i < n; ++i) {
        evaluateBasis(kind, order, kept[size_t(i)], row.data());
        phi.row(i) = row.transpose();
    }
    for (int i = 0; i < int(queries.size()); ++i) {
        evaluateBasis(kind, order, queries[size_t(i)], row.data());
        q.row(i) = row.transpose();
    }
    // As the bench's fits: ridge-regularised normal equations (stable when the lights do not
    // pin every term down).
    Eigen::MatrixXd g = phi.transpose() * phi;
    g.diagonal().array() += 1e-6 * std::max(g.trace() / T, 1e-12);
    return q * g.ldlt().solve(phi.transpose());
}

Result<HoldoutResult> evaluateHoldout(const DataSet& data, const HoldoutSettings& settings,
                                      const ProgressFn& progress) {
    const auto t0 = std::chrono::steady_clock::now();
    const int m = data.count(), n = settings.every;
    if (n < 2)
        return Status::error(ErrorCode::InvalidArgument, "--holdout must be 2 or more");
    std::vector<int> keep, held;
    for (int i = 0; i < m; ++i)
        (i % n == 0 ? held : keep).push_back(i);
    if (keep.size() < 3 || held.empty())
        return Status::error(ErrorCode::InvalidArgument, "holding out every " + std::to_string(n) +
                                                             "th of " + std::to_string(m) +
                                                             " lights leaves too few to encode");
    auto report = [&](const char* stage, double f) { return !progress || progress(stage, f); };
    const int threads = settings.encode.threads;
    HoldoutResult res;
    res.kept = int(keep.size());
    res.heldOut = int(held.size());

    const DataSet train = subsetDataSet(data, keep);
    EncodeSettings es = settings.encode;
    es.evaluate = false;
    const auto te = std::chrono::steady_clock::now();
    auto enc = encodeDataSet(train, es, [&](std::string_view s, double f) {
        return report(std::string(s).c_str(), 0.8 * f);
    });
    if (!enc)
        return enc.status();
    res.encodeSeconds = secondsSince(te);
    res.bundleBytes = enc->bundle.size();
    res.interpolation = enc->model.interpolation;

    auto model = std::make_shared<const Model>(std::move(enc->model));
    auto plainModel = std::make_shared<Model>(*model);
    plainModel->interpolation = {};
    const RelightEngine engine(model), plain(plainModel);
    const Transfer shown = displayTransfer(model->sourceFormat, model->transfer);
    const ImageStack& st = data.stack;
    const size_t values = size_t(st.width) * st.height * 3;

    std::vector<Eigen::Vector3d> keptDirs, heldDirs;
    for (int i : keep)
        keptDirs.push_back(data.directions[size_t(i)].normalized());
    for (int i : held)
        heldDirs.push_back(data.directions[size_t(i)].normalized());

    // The bundle at the held-out and at the kept directions, through both interpolations.
    std::vector<double> sseRelume(held.size()), ssePiece(held.size());
    std::vector<std::vector<uint8_t>> ref(held.size());
    for (size_t h = 0; h < held.size(); ++h) {
        ref[h] = st.display8(held[h]);
        Light l;
        l.dir = heldDirs[h];
        sseRelume[h] = sse8(ref[h], toDisplay8(engine.relight({&l, 1}, threads), shown));
        ssePiece[h] = sse8(ref[h], toDisplay8(plain.relight({&l, 1}, threads), shown));
        if (!report("relight", 0.8 + 0.05 * double(h + 1) / double(held.size())))
            return Status::error(ErrorCode::Cancelled, "cancelled");
    }
    {
        std::vector<double> a(keep.size()), b(keep.size());
        for (size_t k = 0; k < keep.size(); ++k) {
            const std::vector<uint8_t> r = st.display8(keep[k]);
            Light l;
            l.dir = keptDirs[k];
            a[k] = sse8(r, toDisplay8(engine.relight({&l, 1}, threads), shown));
            b[k] = sse8(r, toDisplay8(plain.relight({&l, 1}, threads), shown));
        }
        res.capturedRelume = pooledPsnr(a, values);
        res.capturedPiecewise = pooledPsnr(b, values);
    }
    if (!report("fits", 0.9))
        return Status::error(ErrorCode::Cancelled, "cancelled");

    // The fits: W (held x kept) per basis, applied to the kept images' stored 8-bit values and
    // to their linear radiance.
    const bool sixteen = keep.size() >= 24;
    std::vector<Eigen::MatrixXd> W{
        basisFitWeights(BasisKind::Ptm, 2, keptDirs, heldDirs),
        basisFitWeights(BasisKind::HemisphericalHarmonics, 3, keptDirs, heldDirs)};
    if (sixteen)
        W.push_back(basisFitWeights(BasisKind::HemisphericalHarmonics, 4, keptDirs, heldDirs));
    const int fits = int(W.size()), H = int(held.size()), K = int(keep.size());
    // sse[domain][fit][held]
    std::vector<std::vector<std::vector<double>>> sse(
        2, std::vector<std::vector<double>>(size_t(fits), std::vector<double>(size_t(H), 0.0)));
    std::vector<std::vector<uint8_t>> keptStored(static_cast<size_t>(K));
    for (int k = 0; k < K; ++k)
        keptStored[size_t(k)] = st.display8(keep[size_t(k)]);
    for (int domain = 0; domain < 2; ++domain) {
        // Rows in parallel; each row's predictions for every fit and held-out image.
        std::vector<std::vector<double>> rowSse(size_t(st.height),
                                                std::vector<double>(size_t(fits) * H, 0.0));
        parallelFor(st.height, threads, [&](int y, int) {
            const size_t w3 = size_t(st.width) * 3, at = size_t(y) * w3;
            std::vector<float> v(size_t(K) * w3);
            for (int k = 0; k < K; ++k)
                for (size_t i = 0; i < w3; ++i) {
                    if (domain == 0) {
                        v[size_t(k) * w3 + i] = float(keptStored[size_t(k)][at + i]) / 255.0f;
                    } else {
                        const int x = int(i / 3), c = int(i % 3);
                        v[size_t(k) * w3 + i] = st.linear(keep[size_t(k)], x, y, c);
                    }
                }
            std::vector<float> pred(w3);
            for (int f = 0; f < fits; ++f)
                for (int h = 0; h < H; ++h) {
                    std::fill(pred.begin(), pred.end(), 0.0f);
                    for (int k = 0; k < K; ++k) {
                        const float wk = float(W[size_t(f)](h, k));
                        const float* src = &v[size_t(k) * w3];
                        for (size_t i = 0; i < w3; ++i)
                            pred[i] += wk * src[i];
                    }
                    double s = 0;
                    for (size_t i = 0; i < w3; ++i) {
                        const uint8_t p =
                            domain == 0
                                ? uint8_t(std::clamp(std::lround(pred[i] * 255.0f), 0L, 255L))
                                : (shown == Transfer::SRGB ? linearToSrgb8(pred[i])
                                                           : linearTo8(pred[i]));
                        const double d = double(p) - double(ref[size_t(h)][at + i]);
                        s += d * d;
                    }
                    rowSse[size_t(y)][size_t(f) * H + h] = s;
                }
        });
        for (int y = 0; y < st.height; ++y)
            for (int f = 0; f < fits; ++f)
                for (int h = 0; h < H; ++h)
                    sse[size_t(domain)][size_t(f)][size_t(h)] +=
                        rowSse[size_t(y)][size_t(f) * H + h];
        if (!report("fits", 0.9 + 0.05 * (domain + 1)))
            return Status::error(ErrorCode::Cancelled, "cancelled");
    }
    auto setFits = [&](HoldoutScores& s, int domain) {
        s.ptm = pooledPsnr(sse[size_t(domain)][0], values);
        s.hsh9 = pooledPsnr(sse[size_t(domain)][1], values);
        s.hsh16 = sixteen ? pooledPsnr(sse[size_t(domain)][2], values) : 0;
    };
    setFits(res.storedFits, 0);
    setFits(res.linearFits, 1);
    // Per basis the better domain (over all held-out images).
    int dom[3] = {0, 0, 0};
    const double* stored[3] = {&res.storedFits.ptm, &res.storedFits.hsh9, &res.storedFits.hsh16};
    const double* linear[3] = {&res.linearFits.ptm, &res.linearFits.hsh9, &res.linearFits.hsh16};
    for (int f = 0; f < 3; ++f)
        dom[f] = *linear[f] > *stored[f] ? 1 : 0;
    auto name = [](int d) { return std::string(d ? "linear" : "stored"); };
    res.ptmDomain = name(dom[0]);
    res.hsh9Domain = name(dom[1]);
    res.hsh16Domain = sixteen ? name(dom[2]) : "";
    res.psnr.relume = pooledPsnr(sseRelume, values);
    res.psnr.piecewise = pooledPsnr(ssePiece, values);
    res.psnr.ptm = dom[0] ? res.linearFits.ptm : res.storedFits.ptm;
    res.psnr.hsh9 = dom[1] ? res.linearFits.hsh9 : res.storedFits.hsh9;
    res.psnr.hsh16 = sixteen ? (dom[2] ? res.linearFits.hsh16 : res.storedFits.hsh16) : 0;
    for (int h = 0; h < H; ++h) {
        HoldoutImage im;
        im.name = data.names[size_t(held[size_t(h)])];
        im.dir = heldDirs[size_t(h)];
        im.psnr.relume = psnrFromMse(sseRelume[size_t(h)] / double(values));
        im.psnr.piecewise = psnrFromMse(ssePiece[size_t(h)] / double(values));
        auto one = [&](int f) {
            return psnrFromMse(sse[size_t(dom[f])][size_t(f)][size_t(h)] / double(values));
        };
        im.psnr.ptm = one(0);
        im.psnr.hsh9 = one(1);
        im.psnr.hsh16 = sixteen ? one(2) : 0;
        res.images.push_back(im);
    }
    res.seconds = secondsSince(t0);
    report("done", 1.0);
    return res;
}

} // namespace relume
