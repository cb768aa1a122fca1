// Publishing for the RTI viewers: global models fitted to a bundle's relighting, written as an
// OpenLIME / Relight directory (info.json + JPEG planes, optional Deep Zoom pyramids) or as a
// legacy PTM 1.2 LRGB file. See relume/web_export.h for the layouts.
#include "relume/web_export.h"

#include "bundle/web_common.h"

#include "relume/color.h"
#include "relume/file_util.h"
#include "relume/image_io.h"
#include "relume/metrics.h"
#include "relume/parallel.h"

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace fs = std::filesystem;

namespace relume {

namespace {

using detail::checkReference;
using detail::num;
using detail::planeRange;
using detail::to8;
using detail::viewerLight;

constexpr int kBlockPixels = 4096;

Status fail(ErrorCode code, const std::string& message) {
    return Status::error(code, message);
}

// OpenLIME BLN.lightWeights / Relight Rti::lightWeightsBilinear: the octahedral map of the
// hemisphere rotated 45 degrees onto [0, res - 1]^2, bilinear between the four nodes.
struct Bilinear {
    int node[4];
    double w[4];
};
Bilinear bilinearWeights(const Eigen::Vector3d& l, int res) {
    const double s = std::abs(l.x()) + std::abs(l.y()) + std::abs(l.z());
    double x = (l.x() + l.y()) / s, y = (l.y() - l.x()) / s;
    x = (x + 1.0) / 2.0 * (res - 1.0);
    y = (y + 1.0) / 2.0 * (res - 1.0);
    const int sx = std::min(res - 2, std::max(0, int(std::floor(x))));
    const int sy = std::min(res - 2, std::max(0, int(std::floor(y))));
    const double dx = x - sx, dy = y - sy;
    Bilinear b;
    b.node[0] = sx + sy * res;
    b.node[1] = sx + 1 + sy * res;
    b.node[2] = sx + (sy + 1) * res;
    b.node[3] = sx + 1 + (sy + 1) * res;
    b.w[0] = (1 - dx) * (1 - dy);
    b.w[1] = dx * (1 - dy);
    b.w[2] = (1 - dx) * dy;
    b.w[3] = dx * dy;
    return b;
}

// OpenLIME HSH.lightWeights (its PI = 3.1415 and minimum elevation 0.15 rad kept).
std::array<double, 9> hshWeights(const Eigen::Vector3d& l) {
    const double PI = 3.1415;
    double phi = std::atan2(l.y(), l.x());
    if (phi < 0)
        phi = 2 * PI + phi;
    const double theta = std::min(std::acos(std::clamp(l.z(), -1.0, 1.0)), PI / 2 - 0.15);
    const double cosP = std::cos(phi), cosT = std::cos(theta), cosT2 = cosT * cosT;
    const double sq = std::sqrt(std::max(0.0, cosT - cosT2));
    return {1.0 / std::sqrt(2 * PI),
            std::sqrt(6 / PI) * (cosP * sq),
            std::sqrt(3 / (2 * PI)) * (-1 + 2 * cosT),
            std::sqrt(6 / PI) * (sq * std::sin(phi)),
            std::sqrt(30 / PI) * (std::cos(2 * phi) * (-cosT + cosT2)),
            std::sqrt(30 / PI) * (cosP * (-1 + 2 * cosT) * sq),
            std::sqrt(5 / (2 * PI)) * (1 - 6 * cosT + 6 * cosT2),
            std::sqrt(30 / PI) * ((-1 + 2 * cosT) * sq * std::sin(phi)),
            std::sqrt(30 / PI) * ((-cosT + cosT2) * std::sin(2 * phi))};
}

struct Planes {
    int count = 0;                  // coefficient planes (a multiple of 3)
    std::vector<float> values;      // [plane * pixels + pixel]
    std::vector<float> lo, hi;      // quantisation range per plane
    std::vector<uint8_t> quantised; // [plane * pixels + pixel]
};

void quantisePlanes(Planes& p, size_t pixels) {
    p.lo.resize(size_t(p.count));
    p.hi.resize(size_t(p.count));
    p.quantised.resize(size_t(p.count) * pixels);
    for (int k = 0; k < p.count; ++k) {
        const float* v = p.values.data() + size_t(k) * pixels;
        auto [a, b] = planeRange(std::vector<float>(v, v + pixels));
        p.lo[size_t(k)] = a;
        p.hi[size_t(k)] = b;
        uint8_t* q = p.quantised.data() + size_t(k) * pixels;
        for (size_t i = 0; i < pixels; ++i)
            q[i] = to8((double(v[i]) - a) / (double(b) - a));
    }
}

// Plane triple j as an interleaved RGB image.
RawImage planeImage(const Planes& p, int j, int width, int height) {
    const size_t pixels = size_t(width) * height;
    RawImage raw;
    raw.info = {width, height, 3, SampleFormat::UInt8};
    raw.u8.resize(pixels * 3);
    for (int k = 0; k < 3; ++k) {
        const uint8_t* q = p.quantised.data() + size_t(3 * j + k) * pixels;
        for (size_t i = 0; i < pixels; ++i)
            raw.u8[i * 3 + size_t(k)] = q[i];
    }
    return raw;
}

// A Deep Zoom pyramid of one image, as Relight's DeepZoom builds it and OpenLIME's "deepzoom"
// layout reads it: level nlevels - 1 is the full image, each level below halves (w >> 1),
// level 0 fits one tile; tiles of `tile` pixels plus `overlap` on inner sides.
Status writeDeepZoom(const RawImage& image, const std::string& dir, const std::string& name,
                     int tile, int overlap, int quality, std::vector<std::string>& files,
                     uint64_t& bytes) {
    int levels = 1;
    for (int w = image.info.width, h = image.info.height; w > tile || h > tile; ++levels) {
        w = std::max(1, w >> 1);
        h = std::max(1, h >> 1);
    }
    RawImage level = image;
    WriteOptions wo;
    wo.quality = quality;
    wo.fullChroma = true;
    std::error_code ec;
    for (int L = levels - 1; L >= 0; --L) {
        const int w = level.info.width, h = level.info.height;
        const std::string rel = name + "_files/" + std::to_string(L);
        fs::create_directories(fs::path(dir) / rel, ec);
        if (ec)
            return fail(ErrorCode::IoError,
                        (fs::path(dir) / rel).string() + ": cannot create folder: " + ec.message());
        for (int r = 0; r * tile < h; ++r) {
            for (int c = 0; c * tile < w; ++c) {
                const int x0 = std::max(0, c * tile - overlap),
                          x1 = std::min(w, (c + 1) * tile + overlap);
                const int y0 = std::max(0, r * tile - overlap),
                          y1 = std::min(h, (r + 1) * tile + overlap);
                RawImage t;
                t.info = {x1 - x0, y1 - y0, 3, SampleFormat::UInt8};
                t.u8.resize(size_t(x1 - x0) * (y1 - y0) * 3);
                for (int y = y0; y < y1; ++y)
                    std::copy_n(level.u8.data() + (size_t(y) * w + x0) * 3, size_t(x1 - x0) * 3,
                                t.u8.data() + size_t(y - y0) * (x1 - x0) * 3);
                const std::string file =
                    rel + "/" + std::to_string(c) + "_" + std::to_string(r) + ".jpg";
                RELUME_TRY(writeImage((fs::path(dir) / file).string(), t, wo));
                bytes += uint64_t(fs::file_size(fs::path(dir) / file, ec));
                files.push_back(file);
            }
        }
        if (L == 0)
            break;
        // Halve: the mean of each 2 x 2 square (odd last rows and columns dropped, as w >> 1).
        const int nw = std::max(1, w >> 1), nh = std::max(1, h >> 1);
        RawImage next;
        next.info = {nw, nh, 3, SampleFormat::UInt8};
        next.u8.resize(size_t(nw) * nh * 3);
        for (int y = 0; y < nh; ++y)
            for (int x = 0; x < nw; ++x)
                for (int k = 0; k < 3; ++k) {
                    const int xa = std::min(2 * x, w - 1), xb = std::min(2 * x + 1, w - 1);
                    const int ya = std::min(2 * y, h - 1), yb = std::min(2 * y + 1, h - 1);
                    const int s = level.u8[(size_t(ya) * w + xa) * 3 + k] +
                                  level.u8[(size_t(ya) * w + xb) * 3 + k] +
                                  level.u8[(size_t(yb) * w + xa) * 3 + k] +
                                  level.u8[(size_t(yb) * w + xb) * 3 + k];
                    next.u8[(size_t(y) * nw + x) * 3 + k] = uint8_t((s + 2) / 4);
                }
        level = std::move(next);
    }
    std::ostringstream dzi;
    dzi << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
        << "<Image xmlns=\"http://schemas.microsoft.com/deepzoom/2008\"\n"
        << "  Format=\"jpg\"\n  Overlap=\"" << overlap << "\"\n  TileSize=\"" << tile << "\">\n"
        << "  <Size Height=\"" << image.info.height << "\" Width=\"" << image.info.width << "\"/>\n"
        << "</Image>\n";
    const std::string file = name + ".dzi";
    RELUME_TRY(writeTextFileAtomic((fs::path(dir) / file).string(), dzi.str()));
    bytes += dzi.str().size();
    files.push_back(file);
    return Status::ok();
}

// Regularised least squares on the grid: G (res^2 x cols) with W G ~ B at the lights (W:
// bilinear weights) and a small membrane penalty (squared differences of neighbouring nodes) in
// between, which extrapolates flat towards the horizon instead of overshooting.
Eigen::MatrixXd fitGrid(const std::vector<Eigen::Vector3d>& lights, int res,
                        const Eigen::MatrixXd& B, double& relativeResidual) {
    const int n = res * res, m = int(lights.size());
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(m, n);
    for (int i = 0; i < m; ++i) {
        const Bilinear b = bilinearWeights(lights[size_t(i)], res);
        for (int k = 0; k < 4; ++k)
            W(i, b.node[k]) += b.w[k];
    }
    Eigen::MatrixXd Lap = Eigen::MatrixXd::Zero(n, n);
    for (int y = 0; y < res; ++y)
        for (int x = 0; x < res; ++x) {
            const int i = x + y * res;
            const int nb[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
            for (auto& q : nb) {
                if (q[0] < 0 || q[0] >= res || q[1] < 0 || q[1] >= res)
                    continue;
                Lap(i, q[0] + q[1] * res) += 1;
                Lap(i, i) -= 1;
            }
        }
    const Eigen::MatrixXd WtW = W.transpose() * W;
    const Eigen::MatrixXd LtL = -Lap; // membrane: sum of squared differences of neighbours
    const double lambda = 1e-5 * WtW.trace() / std::max(1e-30, LtL.trace());
    const Eigen::MatrixXd A = WtW + lambda * LtL;
    Eigen::MatrixXd G = A.ldlt().solve(W.transpose() * B);
    const double e = (W * G - B).squaredNorm(), t = std::max(1e-30, B.squaredNorm());
    relativeResidual = e / t;
    return G;
}

Eigen::MatrixXd bilinearMatrix(const std::vector<Eigen::Vector3d>& lights, int res) {
    Eigen::MatrixXd W = Eigen::MatrixXd::Zero(Eigen::Index(lights.size()), res * res);
    for (size_t i = 0; i < lights.size(); ++i) {
        const Bilinear b = bilinearWeights(lights[i], res);
        for (int k = 0; k < 4; ++k)
            W(Eigen::Index(i), b.node[k]) += b.w[k];
    }
    return W;
}

struct Fit {
    std::string type, colorspace;
    int resolution = 0;
    std::vector<int> basis; // bilinear: (planes + 1) x res^2 x 3 integers
    std::vector<float> range;
    Planes planes;
    double modelPsnr = 0;
};

// Pixel block [b * kBlockPixels, ...) of the reference as an (n x 3m) matrix in [0, 1]:
// column l * 3 + c is light l, channel c.
Eigen::MatrixXd blockMatrix(const WebReference& ref, size_t start, size_t n) {
    const int m = ref.count;
    Eigen::MatrixXd X(Eigen::Index(n), 3 * m);
    const size_t P = ref.pixels();
    for (int l = 0; l < m; ++l)
        for (size_t i = 0; i < n; ++i)
            for (int c = 0; c < 3; ++c)
                X(Eigen::Index(i), 3 * l + c) =
                    ref.rgb[((size_t(l) * P) + start + i) * 3 + size_t(c)] / 255.0;
    return X;
}

// The 8-bit squared error of a block's reconstruction (rows: pixels, columns: 3m).
double blockSse(const Eigen::MatrixXd& R, const Eigen::MatrixXd& X) {
    double s = 0;
    for (Eigen::Index j = 0; j < R.cols(); ++j)
        for (Eigen::Index i = 0; i < R.rows(); ++i) {
            const double d = double(to8(R(i, j))) - std::lround(X(i, j) * 255.0);
            s += d * d;
        }
    return s;
}

// The bilinear model: a PCA of the whole image over every light and colour, its basis on the
// light grid (quantised as the format stores it), and the closed-loop coding of its planes.
struct BilinearFit {
    int np = 0;            // distinct components
    int refine = 0;        // refinement planes (repeats of the strongest components)
    std::vector<int> comp; // plane -> component (np + refine planes)
    Eigen::VectorXd muQ;   // the mean at the lights as the viewers dequantise it (D)
    Eigen::MatrixXd BQ;    // each plane's basis at the lights, dequantised (D x planes)
};

Result<Fit> fitBilinear(const WebReference& ref, const WebExportOptions& o, BilinearFit& bf) {
    const int m = ref.count, D = 3 * m;
    const size_t P = ref.pixels();
    const int np = std::max(3, std::min(o.planes, (D / 3) * 3));
    const int refine = std::min(o.refine, np);
    const int blocks = int((P + kBlockPixels - 1) / kBlockPixels);
    const int threads = resolveThreads(o.threads);

    // PCA of the whole image over every light and colour.
    std::vector<Eigen::MatrixXd> partGram(static_cast<size_t>(blocks));
    std::vector<Eigen::VectorXd> partSum(static_cast<size_t>(blocks));
    parallelFor(blocks, threads, [&](int b, int) {
        const size_t start = size_t(b) * kBlockPixels,
                     n = std::min<size_t>(kBlockPixels, P - start);
        const Eigen::MatrixXd X = blockMatrix(ref, start, n);
        partGram[size_t(b)] = X.transpose() * X;
        partSum[size_t(b)] = X.colwise().sum().transpose();
    });
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(D, D);
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(D);
    for (int b = 0; b < blocks; ++b) {
        S += partGram[size_t(b)];
        sum += partSum[size_t(b)];
    }
    partGram.clear();
    const Eigen::VectorXd mean = sum / double(P);
    const Eigen::MatrixXd cov = S / double(P) - mean * mean.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
    if (eig.info() != Eigen::Success)
        return fail(ErrorCode::Internal, "the PCA of the relit images did not converge");
    Eigen::MatrixXd E(D, np); // the top np eigenvectors
    for (int p = 0; p < np; ++p)
        E.col(p) = eig.eigenvectors().col(D - 1 - p);

    // Basis values at the lights, B: m x (3 (np + 1)); column block p holds plane p's RGB.
    Eigen::MatrixXd B(m, 3 * (np + 1));
    for (int l = 0; l < m; ++l)
        for (int c = 0; c < 3; ++c) {
            B(l, c) = mean(3 * l + c);
            for (int p = 0; p < np; ++p)
                B(l, 3 * (p + 1) + c) = E(3 * l + c, p);
        }
    std::vector<Eigen::Vector3d> lights;
    for (const auto& d : ref.directions)
        lights.push_back(viewerLight(d));

    // Grid side: given, or the smallest of 8..32 that reproduces the basis at the lights
    // (relative residual under 1e-8) without overshooting the lights' values by more than 25%
    // between them (an overshoot wastes the 8 bits the basis is stored in); else the one that
    // overshoots least.
    auto overshoot = [&](const Eigen::MatrixXd& G) {
        double o2 = 0;
        for (int p = 1; p <= np; ++p) {
            const double g = G.middleCols(3 * p, 3).cwiseAbs().maxCoeff();
            const double b = std::max(1e-12, B.middleCols(3 * p, 3).cwiseAbs().maxCoeff());
            o2 += (g / b) * (g / b);
        }
        return std::sqrt(o2 / np);
    };
    int res = o.resolution;
    Eigen::MatrixXd G;
    double residual = 0;
    if (res > 0) {
        G = fitGrid(lights, res, B, residual);
    } else {
        double best = 1e300;
        for (int r : {8, 10, 12, 14, 16, 20, 24, 28, 32}) {
            Eigen::MatrixXd g = fitGrid(lights, r, B, residual);
            const double ov = residual < 1e-8 ? overshoot(g) : 1e200 * (1 + residual);
            if (ov < best) {
                best = ov;
                G = std::move(g);
                res = r;
            }
            if (ov < 1.25)
                break;
        }
    }
    const Eigen::MatrixXd W = bilinearMatrix(lights, res);
    const int n = res * res;

    // Refinement planes repeat the components whose planes are coarsest (widest value range,
    // estimated from their variance): they carry those planes' coding error, measured after
    // the JPEG is written and read back.
    bf.np = np;
    bf.refine = refine;
    bf.comp.resize(size_t(np + refine));
    for (int p = 0; p < np; ++p)
        bf.comp[size_t(p)] = p;
    for (int q = 0; q < refine; ++q)
        bf.comp[size_t(np + q)] = q; // eigenvalues descend: the first components vary most

    // Quantise the basis as the format stores it (a repeated plane stores the same values).
    Fit fit;
    fit.type = "bilinear";
    fit.colorspace = "mrgb";
    fit.resolution = res;
    const int planes = np + refine;
    fit.range.resize(size_t(planes));
    fit.basis.resize(size_t(planes + 1) * n * 3);
    Eigen::MatrixXd Gq(n, 3 * (np + 1));
    std::vector<int> q8(size_t(np + 1) * n * 3);
    std::vector<float> rangeOf(size_t(np + 1), 255.f);
    for (int p = 0; p <= np; ++p) {
        double maxAbs = 0;
        for (int i = 0; i < n; ++i)
            for (int c = 0; c < 3; ++c)
                maxAbs = std::max(maxAbs, std::abs(G(i, 3 * p + c)));
        const float range = p == 0 ? 255.f : float(127.0 / std::max(maxAbs, 1e-12));
        rangeOf[size_t(p)] = range;
        for (int i = 0; i < n; ++i)
            for (int c = 0; c < 3; ++c) {
                const double v = G(i, 3 * p + c);
                const int q = p == 0 ? int(std::clamp(std::lround(v * 255.0), 0L, 255L))
                                     : int(std::clamp(std::lround(127.0 + range * v), 0L, 255L));
                q8[(size_t(p) * n + size_t(i)) * 3 + size_t(c)] = q;
                Gq(i, 3 * p + c) =
                    p == 0 ? double(float(q) / 255.0f) : double((float(q) - 127.0f) / range);
            }
    }
    for (int p = 0; p <= planes; ++p) {
        const int src = p == 0 ? 0 : bf.comp[size_t(p - 1)] + 1;
        std::copy_n(q8.data() + size_t(src) * n * 3, size_t(n) * 3,
                    fit.basis.data() + size_t(p) * n * 3);
        if (p > 0)
            fit.range[size_t(p - 1)] = rangeOf[size_t(src)];
    }
    // The basis at the lights, float (the model) and as the viewers dequantise it.
    auto atLights = [&](const Eigen::MatrixXd& grid, Eigen::VectorXd& mu, Eigen::MatrixXd& basis) {
        const Eigen::MatrixXd V = W * grid; // m x 3 (np + 1)
        mu.resize(D);
        basis.resize(D, np);
        for (int l = 0; l < m; ++l)
            for (int c = 0; c < 3; ++c) {
                mu(3 * l + c) = V(l, c);
                for (int p = 0; p < np; ++p)
                    basis(3 * l + c, p) = V(l, 3 * (p + 1) + c);
            }
    };
    Eigen::VectorXd muF;
    Eigen::MatrixXd BF, BQd;
    atLights(G, muF, BF);
    atLights(Gq, bf.muQ, BQd);
    bf.BQ.resize(D, planes);
    for (int p = 0; p < planes; ++p)
        bf.BQ.col(p) = BQd.col(bf.comp[size_t(p)]);

    // The fitted model's own PSNR: float basis, least-squares coefficients.
    const Eigen::MatrixXd PF =
        BF * (BF.transpose() * BF).ldlt().solve(Eigen::MatrixXd::Identity(np, np));
    std::vector<double> sse(size_t(blocks), 0.0);
    parallelFor(blocks, threads, [&](int b, int) {
        const size_t start = size_t(b) * kBlockPixels,
                     cnt = std::min<size_t>(kBlockPixels, P - start);
        const Eigen::MatrixXd X = blockMatrix(ref, start, cnt);
        const Eigen::MatrixXd CF = (X.rowwise() - muF.transpose()) * PF;
        const Eigen::MatrixXd RF = (CF * BF.transpose()).rowwise() + muF.transpose();
        sse[size_t(b)] = blockSse(RF, X);
    });
    double total = 0;
    for (double s : sse)
        total += s;
    fit.modelPsnr = psnrFromMse(total / (double(P) * D));
    fit.planes.count = planes;
    return fit;
}

// Writes the bilinear model's planes closed loop, one JPEG (three planes) at a time: each
// group's coefficients are the least-squares fit of what the planes already written (as read
// back from their JPEGs) leave of the images, so later planes carry the earlier ones' coding
// error where they can (refinement planes, which repeat a component, carry all of it).
Status writeBilinearPlanes(const WebReference& ref, const BilinearFit& bf, Fit& fit,
                           const std::string& dir, const WebExportOptions& o,
                           WebExportReport& rep) {
    const int D = 3 * ref.count, planes = bf.np + bf.refine;
    const size_t P = ref.pixels();
    const int blocks = int((P + kBlockPixels - 1) / kBlockPixels);
    Planes& pl = fit.planes;
    pl.lo.assign(size_t(planes), 0.f);
    pl.hi.assign(size_t(planes), 1.f);
    pl.quantised.assign(size_t(planes) * P, 0);
    std::vector<float> decoded(size_t(planes) * P, 0.f); // what the viewers read, dequantised
    WriteOptions wo;
    wo.quality = o.quality;
    wo.fullChroma = true;
    std::error_code ec;
    for (int j = 0; j * 3 < planes; ++j) {
        const int first = 3 * j;
        // Projection: distinct groups jointly with every distinct component not yet written
        // (the plain least-squares fit); a refinement group on its own bases.
        const int last = first < bf.np ? bf.np : first + 3;
        const Eigen::MatrixXd Bs = bf.BQ.middleCols(first, last - first);
        const Eigen::MatrixXd Pj =
            (Bs * (Bs.transpose() * Bs)
                      .ldlt()
                      .solve(Eigen::MatrixXd::Identity(last - first, last - first)))
                .leftCols(3);
        std::vector<float> values(3 * P);
        parallelFor(blocks, o.threads, [&](int b, int) {
            const size_t start = size_t(b) * kBlockPixels,
                         cnt = std::min<size_t>(kBlockPixels, P - start);
            Eigen::MatrixXd R = blockMatrix(ref, start, cnt).rowwise() - bf.muQ.transpose();
            if (first > 0) {
                Eigen::MatrixXd C(Eigen::Index(cnt), first);
                for (int q = 0; q < first; ++q)
                    for (size_t i = 0; i < cnt; ++i)
                        C(Eigen::Index(i), q) = decoded[size_t(q) * P + start + i];
                R -= C * bf.BQ.leftCols(first).transpose();
            }
            const Eigen::MatrixXd Cj = R * Pj;
            for (int k = 0; k < 3; ++k)
                for (size_t i = 0; i < cnt; ++i)
                    values[size_t(k) * P + start + i] = float(Cj(Eigen::Index(i), k));
        });
        for (int k = 0; k < 3; ++k) {
            const int p = first + k;
            const float* v = values.data() + size_t(k) * P;
            auto [a, b] = planeRange(std::vector<float>(v, v + P));
            pl.lo[size_t(p)] = a;
            pl.hi[size_t(p)] = b;
            uint8_t* q = pl.quantised.data() + size_t(p) * P;
            for (size_t i = 0; i < P; ++i)
                q[i] = to8((double(v[i]) - a) / (double(b) - a));
        }
        const RawImage img = planeImage(pl, j, ref.width, ref.height);
        const std::string name = "plane_" + std::to_string(j);
        const std::string path = (fs::path(dir) / (name + ".jpg")).string();
        RELUME_TRY(writeImage(path, img, wo));
        rep.files.push_back(name + ".jpg");
        rep.bytes += uint64_t(fs::file_size(path, ec));
        if (o.deepZoom)
            RELUME_TRY(writeDeepZoom(img, dir, name, o.tileSize, o.overlap, o.quality, rep.files,
                                     rep.bytes));
        auto back = readImage(path);
        if (!back)
            return back.status();
        if (back->info.width != ref.width || back->info.height != ref.height ||
            back->info.channels != 3 || back->u8.size() != P * 3)
            return fail(ErrorCode::IoError, path + ": the JPEG written does not read back");
        for (int k = 0; k < 3; ++k) {
            const int p = first + k;
            const float scale = pl.hi[size_t(p)] - pl.lo[size_t(p)];
            const float bias = -pl.lo[size_t(p)] / scale;
            for (size_t i = 0; i < P; ++i)
                decoded[size_t(p) * P + i] = (back->u8[i * 3 + size_t(k)] / 255.0f - bias) * scale;
        }
    }
    (void)D;
    return Status::ok();
}

Result<Fit> fitHsh(const WebReference& ref, const WebExportOptions& o) {
    const int m = ref.count;
    const size_t P = ref.pixels();
    Eigen::MatrixXd H(m, 9);
    for (int l = 0; l < m; ++l) {
        const auto w = hshWeights(viewerLight(ref.directions[size_t(l)]));
        for (int j = 0; j < 9; ++j)
            H(l, j) = w[size_t(j)];
    }
    // Least squares (a tiny ridge keeps it defined with fewer than 9 independent lights).
    const Eigen::MatrixXd HtH = H.transpose() * H + 1e-9 * Eigen::MatrixXd::Identity(9, 9);
    const Eigen::MatrixXd Pinv = HtH.ldlt().solve(H.transpose()); // 9 x m
    Fit fit;
    fit.type = "hsh";
    fit.colorspace = "rgb";
    fit.planes.count = 27;
    fit.planes.values.assign(27 * P, 0.f);
    const int blocks = int((P + kBlockPixels - 1) / kBlockPixels);
    std::vector<double> sse(size_t(blocks), 0.0);
    parallelFor(blocks, o.threads, [&](int b, int) {
        const size_t start = size_t(b) * kBlockPixels,
                     cnt = std::min<size_t>(kBlockPixels, P - start);
        Eigen::VectorXd v(m);
        double s = 0;
        for (size_t i = 0; i < cnt; ++i) {
            for (int c = 0; c < 3; ++c) {
                for (int l = 0; l < m; ++l)
                    v(l) = ref.rgb[((size_t(l) * P) + start + i) * 3 + size_t(c)] / 255.0;
                const Eigen::VectorXd a = Pinv * v;
                const Eigen::VectorXd r = H * a;
                for (int l = 0; l < m; ++l) {
                    const double d = double(to8(r(l))) - std::lround(v(l) * 255.0);
                    s += d * d;
                }
                for (int j = 0; j < 9; ++j)
                    fit.planes.values[size_t(3 * j + c) * P + start + i] = float(a(j));
            }
        }
        sse[size_t(b)] = s;
    });
    double total = 0;
    for (double s : sse)
        total += s;
    fit.modelPsnr = psnrFromMse(total / (double(P) * 3 * m));
    return fit;
}

std::string infoJson(const Fit& fit, const WebReference& ref, int quality) {
    std::ostringstream s;
    s << "{\n\"width\": " << ref.width << ", \"height\": " << ref.height << ",\n"
      << "\"format\": \"jpg\",\n\"type\": \"" << fit.type << "\",\n";
    if (fit.type == "bilinear")
        s << "\"resolution\": " << fit.resolution << ",\n";
    s << "\"colorspace\": \"" << fit.colorspace << "\",\n\"lights\": [";
    for (int l = 0; l < ref.count; ++l) {
        const Eigen::Vector3d d = ref.directions[size_t(l)].normalized();
        s << (l ? ", " : "") << num(d.x()) << ", " << num(d.y()) << ", " << num(d.z());
    }
    s << "],\n\"nplanes\": " << fit.planes.count << ",\n\"quality\": " << quality
      << ",\n\"colorprofile\": \"sRGB\",\n";
    if (!fit.basis.empty()) {
        s << "\"basis\": [";
        for (size_t i = 0; i < fit.basis.size(); ++i)
            s << (i ? (i % 48 == 0 ? ",\n" : ",") : "") << fit.basis[i];
        s << "],\n";
    }
    s << "\"materials\": [ {\n";
    if (!fit.range.empty()) {
        s << " \"range\": [";
        for (size_t p = 0; p < fit.range.size(); ++p)
            s << (p ? "," : "") << num(fit.range[p]);
        s << "],\n";
    }
    // Dequantisation (t / 255 - bias) * scale = lo + t / 255 (hi - lo).
    s << " \"scale\": [";
    for (int p = 0; p < fit.planes.count; ++p)
        s << (p ? "," : "") << num(double(fit.planes.hi[size_t(p)]) - fit.planes.lo[size_t(p)]);
    s << "],\n \"bias\": [";
    for (int p = 0; p < fit.planes.count; ++p) {
        const double lo = fit.planes.lo[size_t(p)], hi = fit.planes.hi[size_t(p)];
        s << (p ? "," : "") << num(-lo / (hi - lo));
    }
    s << "] }\n]\n}\n";
    return s.str();
}

} // namespace

WebReference webReference(const Model& model, int threads) {
    WebReference ref;
    ref.width = model.layout.width;
    ref.height = model.layout.height;
    ref.count = model.count;
    ref.directions = model.directions;
    ref.rgb.resize(ref.pixels() * size_t(ref.count) * 3);
    parallelFor(model.count, threads, [&](int i, int) {
        const ImageF img = model.reconstruct(i);
        uint8_t* out = ref.rgb.data() + size_t(i) * ref.pixels() * 3;
        for (size_t j = 0; j < img.data.size() && j < ref.pixels() * 3; ++j)
            out[j] = linearToSrgb8(img.data[j]);
    });
    return ref;
}

Result<WebExportReport> exportOpenLime(const Model& model, const std::string& dir,
                                       const WebExportOptions& options) {
    return exportOpenLime(webReference(model, options.threads), dir, options);
}

Result<WebExportReport> exportOpenLime(const WebReference& ref, const std::string& dir,
                                       const WebExportOptions& o) {
    RELUME_TRY(checkReference(ref));
    if (o.model == WebModel::Bilinear && (o.planes < 3 || o.planes % 3 != 0 || o.planes > 96))
        return fail(ErrorCode::InvalidArgument, "planes must be a multiple of 3 in 3..96");
    if (o.model == WebModel::Bilinear && o.resolution != 0 &&
        (o.resolution < 2 || o.resolution > 64))
        return fail(ErrorCode::InvalidArgument, "resolution must be in 2..64");
    if (o.quality < 0 || o.quality > 100)
        return fail(ErrorCode::InvalidArgument, "JPEG quality must be in 1..100 (0: automatic)");
    if (o.deepZoom && (o.tileSize < 16 || o.overlap < 0 || o.overlap >= o.tileSize / 2))
        return fail(ErrorCode::InvalidArgument,
                    "Deep Zoom tiles must be 16 px or more, overlap under half");
    if (o.model == WebModel::Bilinear && (o.refine < 0 || o.refine % 3 != 0 || o.refine > o.planes))
        return fail(ErrorCode::InvalidArgument,
                    "refinement planes must be a multiple of 3, at most the planes");
    BilinearFit bf;
    auto fit = o.model == WebModel::Bilinear ? fitBilinear(ref, o, bf) : fitHsh(ref, o);
    if (!fit)
        return fit.status();

    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir))
        return fail(ErrorCode::IoError,
                    dir + ": cannot create folder" + (ec ? ": " + ec.message() : ""));
    WebExportReport rep;
    rep.type = fit->type;
    rep.colorspace = fit->colorspace;
    rep.planes = fit->planes.count;
    rep.resolution = fit->resolution;
    rep.width = ref.width;
    rep.height = ref.height;
    rep.lights = ref.count;
    rep.modelPsnr = fit->modelPsnr;
    // Automatic quality: the lowest of 95, 98 and 100 whose files stay within 1 dB of the fit.
    const std::vector<int> qualities =
        o.quality > 0 ? std::vector<int>{o.quality} : std::vector<int>{95, 98, 100};
    const std::string infoPath = (fs::path(dir) / "info.json").string();
    for (size_t t = 0; t < qualities.size(); ++t) {
        WebExportOptions ot = o;
        ot.quality = qualities[t];
        ot.deepZoom = false; // the pyramids of the planes kept, below
        rep.files.clear();
        rep.bytes = 0;
        fs::remove(infoPath, ec); // planes and info.json are rewritten together
        if (o.model == WebModel::Bilinear) {
            RELUME_TRY(writeBilinearPlanes(ref, bf, *fit, dir, ot, rep));
        } else {
            WriteOptions wo;
            wo.quality = ot.quality;
            wo.fullChroma = true;
            quantisePlanes(fit->planes, ref.pixels());
            for (int j = 0; j * 3 < fit->planes.count; ++j) {
                const RawImage img = planeImage(fit->planes, j, ref.width, ref.height);
                const std::string name = "plane_" + std::to_string(j);
                RELUME_TRY(writeImage((fs::path(dir) / (name + ".jpg")).string(), img, wo));
                rep.files.push_back(name + ".jpg");
                rep.bytes += uint64_t(fs::file_size(fs::path(dir) / (name + ".jpg"), ec));
            }
        }
        // info.json after the planes: a directory whose export failed has none.
        const std::string json = infoJson(*fit, ref, ot.quality);
        RELUME_TRY(writeTextFileAtomic(infoPath, json));
        rep.files.push_back("info.json");
        rep.bytes += json.size();
        auto psnr = evaluateOpenLime(dir, ref);
        if (!psnr)
            return psnr.status();
        rep.exportPsnr = *psnr;
        rep.quality = ot.quality;
        if (rep.exportPsnr >= rep.modelPsnr - 1.0)
            break;
    }
    if (o.deepZoom)
        for (int j = 0; j * 3 < fit->planes.count; ++j)
            RELUME_TRY(writeDeepZoom(planeImage(fit->planes, j, ref.width, ref.height), dir,
                                     "plane_" + std::to_string(j), o.tileSize, o.overlap,
                                     rep.quality, rep.files, rep.bytes));
    return rep;
}

Result<double> evaluateOpenLime(const std::string& dir, const WebReference& ref) {
    RELUME_TRY(checkReference(ref));
    const std::string infoPath = (fs::path(dir) / "info.json").string();
    auto text = readFile(infoPath, size_t(1) << 28);
    if (!text)
        return text.status();
    try {
        const auto j = nlohmann::json::parse(text->begin(), text->end(), nullptr, false);
        if (j.is_discarded() || !j.is_object())
            return fail(ErrorCode::BadInput, infoPath + ": not a JSON object");
        const std::string type = j.value("type", ""), cs = j.value("colorspace", "");
        const int w = j.value("width", 0), h = j.value("height", 0), np = j.value("nplanes", 0);
        if (w != ref.width || h != ref.height)
            return fail(ErrorCode::BadInput, infoPath + ": size " + std::to_string(w) + "x" +
                                                 std::to_string(h) + " is not the bundle's");
        if (!((type == "bilinear" && cs == "mrgb") || (type == "hsh" && cs == "rgb")))
            return fail(ErrorCode::Unsupported, infoPath + ": type '" + type + "' / colorspace '" +
                                                    cs + "' is not evaluated here");
        if (np <= 0 || np % 3 != 0 || np > 300 || !j.contains("materials") ||
            !j["materials"].is_array() || j["materials"].empty())
            return fail(ErrorCode::BadInput, infoPath + ": bad nplanes or materials");
        const auto& mat = j["materials"][0];
        const auto scale = mat.at("scale").get<std::vector<double>>();
        const auto bias = mat.at("bias").get<std::vector<double>>();
        if (int(scale.size()) != np || int(bias.size()) != np)
            return fail(ErrorCode::BadInput, infoPath + ": scale/bias do not have nplanes values");
        const size_t P = ref.pixels();
        const int m = ref.count;
        // Per light: the weight (RGB) of each plane and of the constant term (mrgb's plane 0).
        std::vector<double> lw(size_t(m) * size_t(np + 3) * 3,
                               0.0); // [(l * (np + 3) + slot) * 3 + c]
        const int slots = np + 3;
        if (type == "bilinear") {
            const int res = j.value("resolution", 0);
            const auto basisInt = j.at("basis").get<std::vector<int>>();
            const auto range = mat.at("range").get<std::vector<double>>();
            if (res < 2 || basisInt.size() != size_t(np + 1) * res * res * 3 ||
                int(range.size()) != np)
                return fail(ErrorCode::BadInput,
                            infoPath + ": basis, resolution or range inconsistent");
            auto basis = [&](int p, int node, int c) {
                const float q =
                    float(basisInt[(size_t(p) * res * res + size_t(node)) * 3 + size_t(c)]);
                return p == 0 ? double(q / 255.0f)
                              : double((q - 127.0f) / float(range[size_t(p - 1)]));
            };
            for (int l = 0; l < m; ++l) {
                const Bilinear b = bilinearWeights(viewerLight(ref.directions[size_t(l)]), res);
                for (int p = 0; p <= np; ++p)
                    for (int c = 0; c < 3; ++c) {
                        double v = 0;
                        for (int k = 0; k < 4; ++k)
                            v += b.w[k] * basis(p, b.node[k], c);
                        // slot 0: constant; slot 3 + q: plane q (slots 1, 2 unused)
                        lw[(size_t(l) * slots + size_t(p == 0 ? 0 : p + 2)) * 3 + size_t(c)] = v;
                    }
            }
        } else {
            for (int l = 0; l < m; ++l) {
                const auto hw = hshWeights(viewerLight(ref.directions[size_t(l)]));
                for (int p = 0; p < np; ++p) // rgb: plane 3j + c weighs harmonic j into channel c
                    lw[(size_t(l) * slots + size_t(p + 3)) * 3 + size_t(p % 3)] =
                        p / 3 < 9 ? hw[size_t(p / 3)] : 0;
            }
        }
        // Dequantised planes.
        std::vector<float> val(size_t(np) * P);
        for (int jp = 0; jp * 3 < np; ++jp) {
            const std::string path =
                (fs::path(dir) / ("plane_" + std::to_string(jp) + ".jpg")).string();
            auto img = readImage(path);
            if (!img)
                return img.status();
            if (img->info.width != w || img->info.height != h || img->info.channels != 3 ||
                img->info.format != SampleFormat::UInt8)
                return fail(ErrorCode::BadInput, path + ": not an 8-bit RGB image of " +
                                                     std::to_string(w) + "x" + std::to_string(h));
            for (int k = 0; k < 3; ++k) {
                const int p = 3 * jp + k;
                for (size_t i = 0; i < P; ++i)
                    val[size_t(p) * P + i] = float(
                        (img->u8[i * 3 + size_t(k)] / 255.0f - bias[size_t(p)]) * scale[size_t(p)]);
            }
        }
        double sse = 0;
        for (int l = 0; l < m; ++l) {
            const double* L = lw.data() + size_t(l) * slots * 3;
            const uint8_t* r = ref.rgb.data() + size_t(l) * P * 3;
            for (size_t i = 0; i < P; ++i)
                for (int c = 0; c < 3; ++c) {
                    double v = L[c];
                    if (type == "bilinear") {
                        for (int p = 0; p < np; ++p)
                            v += L[size_t(p + 3) * 3 + size_t(c)] * val[size_t(p) * P + i];
                    } else {
                        for (int p = c; p < np; p += 3)
                            v += L[size_t(p + 3) * 3 + size_t(c)] * val[size_t(p) * P + i];
                    }
                    const double d = double(to8(v)) - r[i * 3 + size_t(c)];
                    sse += d * d;
                }
        }
        return psnrFromMse(sse / (double(P) * m * 3));
    } catch (const std::exception& e) {
        return fail(ErrorCode::BadInput, infoPath + ": " + e.what());
    }
}

} // namespace relume
