// PTM 1.2, PTM_FORMAT_LRGB (relume/web_export.h): the per-pixel fit, the file, and the same
// written from a tiled bundle tile by tile (the whole image's relighting is never held).
#include "relume/web_export.h"

#include "bundle/web_common.h"
#include "relume/color.h"
#include "relume/file_util.h"
#include "relume/metrics.h"
#include "relume/parallel.h"
#include "relume/tiled_bundle.h"

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>

namespace relume {

namespace {

using detail::checkReference;
using detail::num;
using detail::planeRange;
using detail::ptmTerms;
using detail::to8;
using detail::viewerLight;

Status fail(ErrorCode code, const std::string& message) {
    return Status::error(code, message);
}

// The luminance polynomial's terms at each light, and the least-squares solve for them.
struct PtmSolver {
    Eigen::MatrixXd T, Pinv;
    explicit PtmSolver(const std::vector<Eigen::Vector3d>& directions) {
        const int m = int(directions.size());
        T.resize(m, 6);
        for (int l = 0; l < m; ++l) {
            const auto t = ptmTerms(viewerLight(directions[size_t(l)]));
            for (int k = 0; k < 6; ++k)
                T(l, k) = t[size_t(k)];
        }
        Pinv = (T.transpose() * T + 1e-9 * Eigen::MatrixXd::Identity(6, 6))
                   .ldlt()
                   .solve(T.transpose());
    }
};

// Pixel i of the reference: its colour (rgb[0..2]) and six coefficients (coef[k * stride]);
// returns the fitted model's squared error over the lights and channels (before quantisation).
double fitPixel(const WebReference& ref, size_t i, const PtmSolver& s, float* coef, size_t stride,
                uint8_t* rgb, Eigen::VectorXd& Lum) {
    const int m = ref.count;
    const size_t P = ref.pixels();
    // The pixel's colour: its mean over the lights, brightest channel at 255.
    double mean[3] = {0, 0, 0};
    for (int l = 0; l < m; ++l)
        for (int c = 0; c < 3; ++c)
            mean[c] += ref.rgb[(size_t(l) * P + i) * 3 + size_t(c)];
    const double mx = std::max({mean[0], mean[1], mean[2]});
    double rho[3], rr = 0;
    for (int c = 0; c < 3; ++c) {
        rgb[c] = mx > 0 ? uint8_t(std::lround(255.0 * mean[c] / mx)) : 255;
        rho[c] = rgb[c];
        rr += rho[c] * rho[c];
    }
    // Luminance (0..255 units) that best scales that colour to each light's pixel.
    Lum.resize(m);
    for (int l = 0; l < m; ++l) {
        double v = 0;
        for (int c = 0; c < 3; ++c)
            v += rho[c] * ref.rgb[(size_t(l) * P + i) * 3 + size_t(c)];
        Lum(l) = 255.0 * v / rr;
    }
    const Eigen::VectorXd a = s.Pinv * Lum;
    const Eigen::VectorXd L = s.T * a;
    double sse = 0;
    for (int l = 0; l < m; ++l)
        for (int c = 0; c < 3; ++c) {
            const double d = double(to8(L(l) / 255.0 * rho[c] / 255.0)) -
                             ref.rgb[(size_t(l) * P + i) * 3 + size_t(c)];
            sse += d * d;
        }
    for (int k = 0; k < 6; ++k)
        coef[size_t(k) * stride] = float(a(k));
    return sse;
}

// Per coefficient: an integer bias in 0..255 and a scale covering its range (lo, hi); `read`
// is the scale as the header prints it (what a reader dequantises with).
struct PtmQuantisation {
    float scale[6];
    int bias[6];
    double read[6];
};

PtmQuantisation quantisation(const std::array<std::pair<float, float>, 6>& ranges) {
    PtmQuantisation q;
    for (int k = 0; k < 6; ++k) {
        auto [lo, hi] = ranges[size_t(k)];
        lo = std::min(lo, 0.f);
        hi = std::max(hi, 0.f);
        int b = int(std::lround(255.0 * -lo / (double(hi) - lo)));
        b = std::clamp(b, 0, 255);
        double s = 1e-6;
        if (hi > 0)
            s = std::max(s, hi / (b < 255 ? 255.0 - b : 1e-6));
        if (lo < 0)
            s = std::max(s, -lo / (b > 0 ? double(b) : 1e-6));
        q.scale[k] = float(s);
        q.bias[k] = b;
        q.read[k] = std::strtod(num(q.scale[k]).c_str(), nullptr);
    }
    return q;
}

std::string ptmHeader(int W, int H, const PtmQuantisation& q) {
    std::ostringstream head;
    head << "PTM_1.2\nPTM_FORMAT_LRGB\n" << W << "\n" << H << "\n";
    for (int k = 0; k < 6; ++k)
        head << (k ? " " : "") << num(q.scale[k]);
    head << "\n";
    for (int k = 0; k < 6; ++k)
        head << (k ? " " : "") << q.bias[k];
    head << "\n";
    return head.str();
}

uint8_t quantise(float a, const PtmQuantisation& q, int k) {
    const long v = std::lround(a / q.scale[k] + q.bias[k]);
    return uint8_t(std::clamp(v, 0L, 255L));
}

} // namespace

// ---- PTM 1.2, PTM_FORMAT_LRGB ----

Result<PtmReport> exportPtm(const Model& model, const std::string& path, int threads) {
    return exportPtm(webReference(model, threads), path);
}

Result<PtmReport> exportPtm(const WebReference& ref, const std::string& path) {
    RELUME_TRY(checkReference(ref));
    const int m = ref.count, W = ref.width, H = ref.height;
    const size_t P = ref.pixels();
    const PtmSolver solver(ref.directions);
    std::vector<float> coef(6 * P);
    std::vector<uint8_t> rgb(3 * P);
    double sseModel = 0;
    Eigen::VectorXd Lum(m);
    for (size_t i = 0; i < P; ++i)
        sseModel += fitPixel(ref, i, solver, coef.data() + i, P, rgb.data() + i * 3, Lum);
    std::array<std::pair<float, float>, 6> ranges;
    for (int k = 0; k < 6; ++k)
        ranges[size_t(k)] = planeRange(
            std::vector<float>(coef.begin() + long(k * P), coef.begin() + long((k + 1) * P)));
    const PtmQuantisation q = quantisation(ranges);
    const std::string h = ptmHeader(W, H, q);
    const size_t off = h.size();
    std::vector<uint8_t> bytes(off + P * 9, 0);
    std::copy(h.begin(), h.end(), bytes.begin());
    // Rows bottom to top: all pixels' six coefficients, then all pixels' RGB.
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const size_t src = size_t(H - 1 - y) * W + x, dst = size_t(y) * W + x;
            for (int k = 0; k < 6; ++k)
                bytes[off + dst * 6 + size_t(k)] = quantise(coef[size_t(k) * P + src], q, k);
            for (int c = 0; c < 3; ++c)
                bytes[off + P * 6 + dst * 3 + size_t(c)] = rgb[src * 3 + size_t(c)];
        }
    RELUME_TRY(writeFileAtomic(path, bytes));
    PtmReport rep;
    rep.width = W;
    rep.height = H;
    rep.lights = m;
    rep.modelPsnr = psnrFromMse(sseModel / (double(P) * m * 3));
    rep.bytes = bytes.size();
    auto psnr = evaluatePtm(path, ref);
    if (!psnr)
        return psnr.status();
    rep.exportPsnr = *psnr;
    return rep;
}

Result<double> evaluatePtm(const std::string& path, const WebReference& ref) {
    RELUME_TRY(checkReference(ref));
    auto file = readFile(path);
    if (!file)
        return file.status();
    const std::vector<uint8_t>& b = *file;
    size_t pos = 0;
    auto line = [&](std::string& out) {
        out.clear();
        while (pos < b.size() && b[pos] != '\n')
            out.push_back(char(b[pos++]));
        if (pos >= b.size())
            return false;
        ++pos;
        while (!out.empty() && (out.back() == ' ' || out.back() == '\r'))
            out.pop_back();
        return true;
    };
    std::string l1, l2, lw, lh, ls, lb;
    if (!line(l1) || !line(l2) || !line(lw) || !line(lh) || !line(ls) || !line(lb))
        return fail(ErrorCode::BadInput, path + ": truncated PTM header");
    if (l1 != "PTM_1.2" || l2 != "PTM_FORMAT_LRGB")
        return fail(ErrorCode::BadInput, path + ": not a PTM 1.2 LRGB file");
    const int W = std::atoi(lw.c_str()), H = std::atoi(lh.c_str());
    std::istringstream ss(ls), sb(lb);
    double scale[6];
    double bias[6];
    for (int k = 0; k < 6; ++k)
        if (!(ss >> scale[k]) || !(sb >> bias[k]))
            return fail(ErrorCode::BadInput,
                        path + ": scale or bias line has fewer than 6 numbers");
    if (W != ref.width || H != ref.height)
        return fail(ErrorCode::BadInput, path + ": size is not the bundle's");
    const size_t P = ref.pixels();
    if (b.size() - pos != P * 9)
        return fail(ErrorCode::BadInput, path + ": pixel data is not 9 bytes per pixel");
    const uint8_t* coef = b.data() + pos;
    const uint8_t* rgb = coef + P * 6;
    double sse = 0;
    for (int l = 0; l < ref.count; ++l) {
        const auto t = ptmTerms(viewerLight(ref.directions[size_t(l)]));
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W; ++x) {
                const size_t fi = size_t(H - 1 - y) * W + x, ri = size_t(y) * W + x;
                double L = 0;
                for (int k = 0; k < 6; ++k)
                    L += t[size_t(k)] * (coef[fi * 6 + size_t(k)] - bias[k]) * scale[k];
                for (int c = 0; c < 3; ++c) {
                    const double d = double(to8(L / 255.0 * rgb[fi * 3 + size_t(c)] / 255.0)) -
                                     ref.rgb[(size_t(l) * P + ri) * 3 + size_t(c)];
                    sse += d * d;
                }
            }
    }
    return psnrFromMse(sse / (double(P) * ref.count * 3));
}

// ---- the same from a tiled bundle ----

namespace {

// Coefficient values the ranges are taken from: every pixel up to this many, else every n-th.
constexpr size_t kRangeSamples = size_t(1) << 21;

// One tile relit at the captured lights and fitted: its pixels' coefficients ([k * n + i]) and
// colours, and the squared error of the fit, row by row in parallel (summed in row order).
struct TileFit {
    const TileEntry* tile = nullptr;
    WebReference ref;
    std::vector<float> coef;
    std::vector<uint8_t> rgb;
    double sse = 0;
};

// The tile's pixels of a reference of the tile and its margins.
WebReference cropReference(const WebReference& r, int x, int y, int w, int h) {
    WebReference out;
    out.width = w;
    out.height = h;
    out.count = r.count;
    out.directions = r.directions;
    out.rgb.resize(out.pixels() * size_t(out.count) * 3);
    for (int l = 0; l < r.count; ++l)
        for (int yy = 0; yy < h; ++yy)
            std::copy_n(&r.rgb[((size_t(l) * r.height + y + yy) * r.width + x) * 3], size_t(w) * 3,
                        &out.rgb[((size_t(l) * h + yy) * w) * 3]);
    return out;
}

// The decoded tiles of the rows the fits in row order need (the row above, this one and the
// one below), their RGB planes only (joinTiles of one): each tile decoded once a pass.
class TileRows {
public:
    explicit TileRows(TiledBundleReader& reader, int threads)
        : reader_(reader), threads_(threads) {}
    // Tile (tx, ty) with its neighbours' margins (tileWithMargins); the rows above ty - 1 go.
    Result<Model> withMargins(int tx, int ty, TileMargins& margins) {
        const TiledIndex& ix = reader_.index();
        for (auto it = held_.begin(); it != held_.end();)
            it = it->first / ix.tilesX < ty - 1 ? held_.erase(it) : std::next(it);
        const unsigned mask = marginTiles(ix, tx, ty);
        std::array<const Model*, 9> around{};
        for (int i = 0; i < 9; ++i) {
            if (!(mask & (1u << i)))
                continue;
            const int x = tx + i % 3 - 1, y = ty + i / 3 - 1, id = y * ix.tilesX + x;
            auto it = held_.find(id);
            if (it == held_.end()) {
                auto t = reader_.tile(x, y, threads_);
                if (!t)
                    return t.status();
                auto rgb = joinTiles({&*t}, 1, 1); // the YCrCb planes dropped
                if (!rgb)
                    return rgb.status();
                it = held_.emplace(id, std::move(*rgb)).first;
            }
            around[size_t(i)] = &it->second;
        }
        return tileWithMargins(around, margins);
    }
    void clear() { held_.clear(); }

private:
    TiledBundleReader& reader_;
    int threads_;
    std::map<int, Model> held_;
};

// Relit with its neighbours' margins, so the deblocking filter runs across its seams as in the
// whole image, then cut back to the tile.
Result<TileFit> fitTile(TiledBundleReader& reader, TileRows& rows, int index, bool deblock,
                        const std::vector<Eigen::Vector3d>& directions, const PtmSolver& solver,
                        int threads) {
    TileFit f;
    const int tilesX = reader.index().tilesX;
    f.tile = &reader.index().tiles[size_t(index)];
    TileMargins mg;
    auto model = rows.withMargins(index % tilesX, index / tilesX, mg);
    if (!model)
        return model.status();
    model->deblock = deblock;
    const WebReference withMargins = webReference(*model, threads);
    RELUME_TRY(checkReference(withMargins));
    if (withMargins.directions != directions)
        return fail(ErrorCode::BadInput, reader.path() + ": tile " + std::to_string(index) +
                                             " has other lights than the bundle's header");
    if (withMargins.width != f.tile->width + mg.left + mg.right ||
        withMargins.height != f.tile->height + mg.top + mg.bottom)
        return fail(ErrorCode::BadInput,
                    reader.path() + ": tile " + std::to_string(index) + " is not its index's size");
    f.ref = cropReference(withMargins, mg.left, mg.top, f.tile->width, f.tile->height);
    const size_t n = f.ref.pixels();
    f.coef.assign(6 * n, 0.0f);
    f.rgb.assign(3 * n, 0);
    std::vector<double> rowSse(size_t(f.ref.height), 0.0);
    parallelFor(f.ref.height, threads, [&](int y, int) {
        Eigen::VectorXd lum;
        for (int x = 0; x < f.ref.width; ++x) {
            const size_t i = size_t(y) * f.ref.width + x;
            rowSse[size_t(y)] +=
                fitPixel(f.ref, i, solver, f.coef.data() + i, n, f.rgb.data() + i * 3, lum);
        }
    });
    for (double e : rowSse)
        f.sse += e;
    return f;
}

Status writeAt(std::FILE* file, uint64_t offset, const uint8_t* data, size_t n,
               const std::string& path) {
    if (fseeko(file, off_t(offset), SEEK_SET) != 0 || std::fwrite(data, 1, n, file) != n)
        return fail(ErrorCode::IoError, path + ": cannot write (" + std::strerror(errno) + ")");
    return Status::ok();
}

} // namespace

Result<PtmReport> exportPtmTiled(const std::string& bundlePath, const std::string& path,
                                 bool deblock, int threads, const ProgressFn& progress) {
    auto opened = TiledBundleReader::open(bundlePath);
    if (!opened)
        return opened.status();
    TiledBundleReader& reader = **opened;
    const TiledIndex& ix = reader.index();
    const int W = ix.width, H = ix.height, tiles = int(ix.tiles.size());
    const size_t P = size_t(W) * size_t(H);
    if (tiles <= 0 || P == 0)
        return fail(ErrorCode::BadInput, bundlePath + ": a tiled bundle without tiles");
    auto step = [&](int done, const char* what) {
        return !progress || progress(what, double(done) / double(2 * tiles));
    };
    const Status cancelled = fail(ErrorCode::Cancelled, "cancelled");
    // Pass 1: every tile fitted; the ranges from (a sample of) all pixels' coefficients.
    auto info = reader.info();
    if (!info)
        return info.status();
    const std::vector<Eigen::Vector3d> directions = info->header.directions;
    const PtmSolver solver(directions);
    const size_t every = std::max<size_t>(1, (P + kRangeSamples - 1) / kRangeSamples);
    std::array<std::vector<float>, 6> samples;
    double sseModel = 0;
    TileRows fitRows(reader, threads);
    for (int t = 0; t < tiles; ++t) {
        if (!step(t, "fit"))
            return cancelled;
        auto f = fitTile(reader, fitRows, t, deblock, directions, solver, threads);
        if (!f)
            return f.status();
        sseModel += f->sse;
        const size_t n = f->ref.pixels();
        for (int y = 0; y < f->ref.height; ++y)
            for (int x = 0; x < f->ref.width; ++x) {
                const size_t g = size_t(f->tile->y + y) * W + size_t(f->tile->x + x);
                if (g % every != 0)
                    continue;
                const size_t i = size_t(y) * f->ref.width + x;
                for (int k = 0; k < 6; ++k)
                    samples[size_t(k)].push_back(f->coef[size_t(k) * n + i]);
            }
    }
    fitRows.clear();
    std::array<std::pair<float, float>, 6> ranges;
    for (int k = 0; k < 6; ++k)
        ranges[size_t(k)] = planeRange(std::move(samples[size_t(k)]));
    const PtmQuantisation q = quantisation(ranges);
    const std::string head = ptmHeader(W, H, q);
    const uint64_t off = head.size(), total = off + uint64_t(P) * 9;

    // Pass 2: each tile fitted again (the same values), quantised and written at its rows
    // (bottom to top), and evaluated with a reader's arithmetic as it is written.
    const std::string temp = temporaryPathFor(path);
    std::FILE* file = std::fopen(temp.c_str(), "wb");
    if (!file)
        return fail(ErrorCode::IoError, path + ": cannot create (" + std::strerror(errno) + ")");
    struct Closer { // the temporary file goes unless the export completes
        std::FILE*& file;
        const std::string& temp;
        bool keep = false;
        ~Closer() {
            if (file)
                std::fclose(file);
            if (!keep)
                std::remove(temp.c_str());
        }
    } closer{file, temp};
    RELUME_TRY(writeAt(file, 0, reinterpret_cast<const uint8_t*>(head.data()), head.size(), path));
    const int m = int(directions.size());
    std::vector<std::array<double, 6>> terms(static_cast<size_t>(m));
    for (int l = 0; l < m; ++l)
        terms[size_t(l)] = ptmTerms(viewerLight(directions[size_t(l)]));
    double sseExport = 0;
    TileRows writeRows(reader, threads);
    for (int t = 0; t < tiles; ++t) {
        if (!step(tiles + t, "write"))
            return cancelled;
        auto f = fitTile(reader, writeRows, t, deblock, directions, solver, threads);
        if (!f)
            return f.status();
        const TileEntry& e = *f->tile;
        const int tw = f->ref.width, th = f->ref.height;
        const size_t n = f->ref.pixels();
        std::vector<uint8_t> quantised(n * 6);
        for (size_t i = 0; i < n; ++i)
            for (int k = 0; k < 6; ++k)
                quantised[i * 6 + size_t(k)] = quantise(f->coef[size_t(k) * n + i], q, k);
        std::vector<double> rowSse(size_t(th), 0.0);
        parallelFor(th, threads, [&](int y, int) {
            for (int x = 0; x < tw; ++x) {
                const size_t i = size_t(y) * tw + x;
                for (int l = 0; l < m; ++l) {
                    double L = 0;
                    for (int k = 0; k < 6; ++k)
                        L += terms[size_t(l)][size_t(k)] *
                             (quantised[i * 6 + size_t(k)] - q.bias[k]) * q.read[k];
                    for (int c = 0; c < 3; ++c) {
                        const double d =
                            double(to8(L / 255.0 * f->rgb[i * 3 + size_t(c)] / 255.0)) -
                            f->ref.rgb[(size_t(l) * n + i) * 3 + size_t(c)];
                        rowSse[size_t(y)] += d * d;
                    }
                }
            }
        });
        for (double s : rowSse)
            sseExport += s;
        for (int y = 0; y < th; ++y) {
            const uint64_t row = uint64_t(H - 1 - (e.y + y)) * W + uint64_t(e.x);
            RELUME_TRY(writeAt(file, off + row * 6, quantised.data() + size_t(y) * tw * 6,
                               size_t(tw) * 6, path));
            RELUME_TRY(writeAt(file, off + uint64_t(P) * 6 + row * 3,
                               f->rgb.data() + size_t(y) * tw * 3, size_t(tw) * 3, path));
        }
    }
    if (std::fflush(file) != 0 || std::ferror(file))
        return fail(ErrorCode::IoError, path + ": cannot write (" + std::strerror(errno) + ")");
    if (fseeko(file, 0, SEEK_END) != 0 || uint64_t(ftello(file)) != total)
        return fail(ErrorCode::Internal, path + ": the tiles did not cover the image");
    const int closed = std::fclose(file);
    file = nullptr;
    if (closed != 0)
        return fail(ErrorCode::IoError, path + ": cannot write (" + std::strerror(errno) + ")");
    std::error_code ec;
    std::filesystem::rename(temp, path, ec);
    if (ec)
        return fail(ErrorCode::IoError,
                    path + ": cannot rename the finished file (" + ec.message() + ")");
    closer.keep = true;
    if (progress)
        progress("write", 1.0);
    PtmReport rep;
    rep.width = W;
    rep.height = H;
    rep.lights = m;
    rep.modelPsnr = psnrFromMse(sseModel / (double(P) * m * 3));
    rep.exportPsnr = psnrFromMse(sseExport / (double(P) * m * 3));
    rep.bytes = total;
    return rep;
}

} // namespace relume
