#include "session/snapshot_builder.h"

#include "relume/bundle.h"
#include "relume/parallel.h"
#include "relume/stream_rates.h"

#include <QElapsedTimer>
#include <QFileInfo>
#include <QImage>

#include <algorithm>
#include <cmath>

namespace relume::ui {

std::vector<PlaneSummary> summarisePlanes(const relume::Model& model,
                                          const relume::EncodeStats* stats,
                                          const relume::EncodeSettings& settings) {
    std::vector<PlaneSummary> out;
    const size_t plane = model.planeSize();
    const relume::BlockLayout& L = model.layout;
    const int blocks = L.count(), nc = model.components();
    // Paper's eigenimages are sqrt(S) V^T: a plane's energy is the sum over tiles of s_j (times
    // the channel's share). Rd's are unit eigenvectors (the coefficients carry S): the same
    // figure weighs each tile by its s_j = ||A_j||, from the decoded coefficients.
    const bool unitEigen = settings.profile == relume::Profile::Rd;
    std::vector<double> tileSingular; // [comp * blocks + block]
    if (unitEigen && model.coeff.size() >= size_t(model.count) * nc * blocks) {
        tileSingular.assign(size_t(nc) * blocks, 0.0);
        for (int i = 0; i < model.count; ++i)
            for (int c = 0; c < nc; ++c)
                for (int b = 0; b < blocks; ++b) {
                    const double a = model.coeff[(size_t(i) * nc + c) * blocks + b];
                    tileSingular[size_t(c) * blocks + b] += a * a;
                }
        for (double& v : tileSingular)
            v = std::sqrt(v);
    }
    // The planes are listed first, then summed in parallel (each in the order it always was:
    // the same figures): this runs before a bundle's first frame.
    std::vector<std::pair<const float*, size_t>> sources; // plane data, index into `out`
    auto summarise = [&](const float* p, PlaneSummary s) {
        sources.emplace_back(p, out.size());
        out.push_back(s);
    };
    auto sum = [&](const float* p, PlaneSummary& s) {
        double e = 0;
        float mx = 0;
        const bool weigh = !s.mean && !tileSingular.empty() && L.block > 0;
        if (!p) { // a packed model's eigenimage: the tiles that keep it (zeros elsewhere)
            const size_t tile = size_t(L.block) * L.block;
            for (int b = 0; b < blocks; ++b) {
                const float* t = model.packedTile(s.comp, b);
                if (!t)
                    continue;
                const double w = weigh ? tileSingular[size_t(s.comp) * blocks + b] : 1.0;
                t += size_t(s.channel) * tile;
                for (size_t i = 0; i < tile; ++i) {
                    e += w * double(t[i]) * t[i];
                    mx = std::max(mx, std::abs(t[i]));
                }
            }
            s.energy = e;
            s.maxAbs = mx;
            return;
        }
        const size_t pw = size_t(L.paddedWidth);
        const int rows = pw ? int(plane / pw) : 0;
        if (!weigh || pw == 0) {
            for (size_t i = 0; i < plane; ++i) {
                e += double(p[i]) * p[i];
                mx = std::max(mx, std::abs(p[i]));
            }
        } else {
            const double* singular = tileSingular.data() + size_t(s.comp) * blocks;
            for (int y = 0; y < rows; ++y) {
                const float* row = p + size_t(y) * pw;
                const int rowBlock = (y / L.block) * L.blocksX;
                for (size_t x0 = 0; x0 < pw; x0 += size_t(L.block)) {
                    const int b = rowBlock + int(x0 / size_t(L.block));
                    const double w = b < blocks ? singular[b] : 0.0;
                    const size_t x1 = std::min(pw, x0 + size_t(L.block));
                    for (size_t x = x0; x < x1; ++x) {
                        e += w * double(row[x]) * row[x];
                        mx = std::max(mx, std::abs(row[x]));
                    }
                }
            }
        }
        s.energy = e;
        s.maxAbs = mx;
    };
    auto finishSums = [&] {
        relume::parallelFor(int(sources.size()), 0, [&](int j, int) {
            sum(sources[size_t(j)].first, out[sources[size_t(j)].second]);
        });
    };
    // Y : Cr : Cb = 2 : 1 : 1 around the overall rate (paper); rd has no rates (0: unknown).
    const double meanRate = settings.profile == relume::Profile::Paper ? settings.rates.mean : 0.0;
    if (model.meanYcc.size() >= 3 * plane)
        for (int c = 0; c < 3; ++c) {
            PlaneSummary s;
            s.mean = true;
            s.channel = c;
            s.rate = relume::channelRate(meanRate, c);
            summarise(model.meanYcc.data() + size_t(c) * plane, s);
        }
    const int comps = model.components();
    const bool packed = model.packed() && !model.hasPlanes();
    if (!packed && model.eigenYcc.size() < size_t(comps) * 3 * plane) {
        finishSums();
        return out;
    }
    const bool mixed = model.color == relume::ColorMode::Mixed;
    for (int comp = 0; comp < comps; ++comp) {
        // Separated: components 0..k-1 are Y, then Cr, then Cb; each has one non-zero plane.
        const int cFirst = mixed ? 0 : comp / std::max(1, model.k);
        const int cLast = mixed ? 2 : cFirst;
        for (int c = cFirst; c <= cLast; ++c) {
            PlaneSummary s;
            s.comp = comp;
            s.order = mixed ? comp : comp % std::max(1, model.k);
            s.channel = c;
            const size_t idx = size_t(comp) * 3 + c;
            if (stats && idx < stats->eigenPlaneRates.size())
                s.rate = stats->eigenPlaneRates[idx];
            if (stats && mixed && !stats->tiles.empty()) {
                double singularSum = 0;
                for (const auto& t : stats->tiles)
                    if (size_t(comp) < t.singular.size())
                        singularSum += t.singular[size_t(comp)];
                s.meanSingular = singularSum / double(stats->tiles.size());
            }
            summarise(packed ? nullptr : model.eigenYcc.data() + idx * plane, s);
        }
    }
    finishSums();
    return out;
}

static double timeOneFrame(const relume::RelightEngine& engine) {
    relume::Light light;
    light.dir = Eigen::Vector3d(0.3, 0.3, 0.9).normalized();
    const relume::Light lights[1] = {light};
    QElapsedTimer t;
    t.start();
    const auto img = engine.relight(lights, 0);
    (void)img;
    return double(t.nsecsElapsed()) * 1e-9;
}

static SnapshotPtr finish(std::shared_ptr<relume::EncodeResult> result, EncodeSnapshot snap) {
    snap.result = result;
    snap.model = std::shared_ptr<const relume::Model>(result, &result->model);
    auto engine = std::make_shared<const relume::RelightEngine>(snap.model);
    snap.engine = engine;
    const bool fromBundle = snap.fromBundle;
    snap.lazyDetails =
        std::make_shared<const LazyDetails>([result, engine, settings = snap.settings, fromBundle] {
            SnapshotDetails d;
            d.relightSeconds = timeOneFrame(*engine);
            d.planes =
                summarisePlanes(result->model, fromBundle ? nullptr : &result->stats, settings);
            return d;
        });
    // An encode's now, on this worker: only an opened bundle's wait for its first frame.
    if (!fromBundle)
        snap.lazyDetails->get();
    return std::make_shared<const EncodeSnapshot>(std::move(snap));
}

SnapshotPtr buildSnapshot(relume::EncodeResult result, const relume::EncodeSettings& settings,
                          int serial, double encodeSeconds, const RateControlInfo& rateControl) {
    EncodeSnapshot snap;
    snap.rateControl = rateControl;
    snap.serial = serial;
    snap.settings = settings;
    snap.encodeSeconds = encodeSeconds;
    return finish(std::make_shared<relume::EncodeResult>(std::move(result)), std::move(snap));
}

relume::Result<SnapshotPtr> buildBundleSnapshot(const QString& path, std::vector<uint8_t> bytes,
                                                int serial, DataInfo& info) {
    const std::string name = path.toStdString();
    auto header = relume::readBundleInfo(bytes);
    if (!header) {
        // Name the file: the core's message says what is wrong with the bytes.
        const std::string msg = header.status().message();
        return relume::Status::error(header.status().code(),
                                     msg.find(name) == std::string::npos ? name + ": " + msg : msg);
    }
    QElapsedTimer t;
    t.start();
    // Packed: the tiles each block keeps, what the first frame needs (the panels that show
    // whole planes build them from the tiles: session/model_planes.h).
    auto model = relume::decodeBundle(bytes, 0, relume::ModelPlanes::Packed);
    if (!model)
        return relume::Status::error(model.status().code(), name + ": " + model.status().message());
    const double seconds = double(t.nsecsElapsed()) * 1e-9;

    auto result = std::make_shared<relume::EncodeResult>();
    result->model = std::move(model.value());
    const relume::Model& m = result->model;
    auto& st = result->stats;
    st.inputBytes = uint64_t(m.count) * m.layout.width * m.layout.height * 3;
    st.bundleBytes = bytes.size();
    st.ratio = st.bundleBytes ? double(st.inputBytes) / double(st.bundleBytes) : 0.0;
    for (const auto& [tag, n] : header->chunkBytes) {
        if (tag == "META")
            st.metaBytes = n;
        else if (tag == "MEAN")
            st.meanBytes = n;
        else if (tag == "EIGN")
            st.eigenBytes = n;
        else if (tag == "COEF")
            st.coeffBytes = n;
    }
    st.totalSeconds = seconds;
    result->bundle = std::move(bytes);

    EncodeSnapshot snap;
    snap.serial = serial;
    snap.fromBundle = true;
    snap.encodeSeconds = seconds;
    snap.settings.k = m.k;
    snap.settings.block = m.layout.block;
    snap.settings.color = m.color;
    // What the bundle records: its method (0 paper, 1 rd) with the quality or the rates coded
    // (exactly those: a manual split), the rank mode, the solver and the coded domain.
    const relume::BundleSettings& bs = header->settings;
    snap.settings.profile = bs.method >= 1 ? relume::Profile::Rd : relume::Profile::Paper;
    snap.settings.quality = bs.method >= 1 ? bs.quality : relume::EncodeSettings{}.quality;
    snap.settings.rates = bs.rates;
    snap.settings.rank = bs.rankMode == 0 ? relume::RankMode::Fixed : relume::RankMode::Adaptive;
    if (snap.settings.profile == relume::Profile::Paper)
        snap.settings.split = relume::RateSplit::Manual;
    snap.settings.domain = m.domain;
    snap.settings.pca.solver = relume::PcaSolver(bs.solver);

    info = DataInfo{};
    info.source = path;
    info.title = QFileInfo(path).fileName();
    info.fromBundle = true;
    info.hasImages = false;
    info.width = m.layout.width;
    info.height = m.layout.height;
    info.count = m.count;
    info.isGrid = m.grid.isGrid;
    info.p = m.grid.p();
    info.q = m.grid.q();
    info.format = m.transfer == relume::Transfer::SRGB ? QStringLiteral("bundle, sRGB")
                                                       : QStringLiteral("bundle, linear");
    info.inputBytes = st.inputBytes;
    info.loadSeconds = seconds;
    info.directions = m.directions;
    return finish(std::move(result), std::move(snap));
}

DataInfo describeDataSet(const relume::DataSet& data, const QString& source, double seconds) {
    DataInfo info;
    info.source = source;
    info.title = source == QLatin1String("sample") ? QStringLiteral("Sample scene")
                                                   : QFileInfo(source).fileName();
    info.hasImages = true;
    info.width = data.stack.width;
    info.height = data.stack.height;
    info.count = data.count();
    info.isGrid = data.grid.isGrid;
    info.p = data.grid.p();
    info.q = data.grid.q();
    const char* fmt = data.stack.format == relume::SampleFormat::UInt8    ? "8-bit"
                      : data.stack.format == relume::SampleFormat::UInt16 ? "16-bit"
                                                                          : "float";
    info.format = QStringLiteral("%1 %2").arg(QLatin1String(fmt),
                                              data.stack.transfer == relume::Transfer::SRGB
                                                  ? QStringLiteral("sRGB")
                                                  : QStringLiteral("linear"));
    info.inputBytes = uint64_t(info.count) * info.width * info.height * 3;
    info.fileBytes = data.fileBytes;
    info.loadSeconds = seconds;
    info.directions = data.directions;
    info.colorProfile = QString::fromStdString(data.colorProfile);
    for (const std::string& w : data.warnings)
        info.warnings << QString::fromStdString(w);
    for (const std::string& name : data.names)
        info.names << QString::fromStdString(name);
    return info;
}

QImage originalImage(const relume::DataSet& data, int sample) {
    if (sample < 0 || sample >= data.count())
        return {};
    const auto bytes = data.stack.display8(sample);
    const int w = data.stack.width, h = data.stack.height;
    if (bytes.size() < size_t(w) * h * 3)
        return {};
    QImage img(w, h, QImage::Format_RGB888);
    for (int y = 0; y < h; ++y)
        std::copy_n(bytes.data() + size_t(y) * w * 3, w * 3, img.scanLine(y));
    return img;
}

} // namespace relume::ui
