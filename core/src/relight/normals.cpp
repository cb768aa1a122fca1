// Photometric stereo on a decoded model, specular enhancement and raking light.
//
// Normals: per pixel, the luminance I_i of the (up to maxLights) chosen captured images is
// fitted by I = b . l_i + a (b = rho n; a the light-independent fill), by weighted least
// squares with a small ridge on a (lights that do not separate a from b_z, such as one ring at
// one elevation, then give a ~ 0). The first fit leaves out the darkest and brightest fractions
// of the samples; each later pass reweights every sample by Tukey's biweight of its residual
// (scale: 1.4826 x the median absolute residual of the samples in use, with a floor), and gives
// no weight to samples the fitted normal puts in attached shadow (n . l below 0.05), where the
// linear model does not hold.
#include "relume/normals.h"

#include "relume/color.h"
#include "relume/image_io.h"
#include "relume/parallel.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>

namespace relume {

namespace {

// Linear luminance weights (BT.709 / sRGB primaries).
constexpr float kLumR = 0.2126f, kLumG = 0.7152f, kLumB = 0.0722f;

// Farthest-point order over the unit directions, from the one nearest the zenith.
std::vector<int> spreadLights(const std::vector<Eigen::Vector3d>& dirs, int count) {
    const int m = int(dirs.size());
    std::vector<Eigen::Vector3d> unit(dirs.size());
    for (int i = 0; i < m; ++i) {
        const double n = dirs[size_t(i)].norm();
        unit[size_t(i)] = n > 0 && std::isfinite(n) ? Eigen::Vector3d(dirs[size_t(i)] / n)
                                                    : Eigen::Vector3d(0, 0, 0);
    }
    std::vector<int> chosen;
    if (count >= m) {
        chosen.resize(size_t(m));
        std::iota(chosen.begin(), chosen.end(), 0);
        return chosen;
    }
    int first = 0;
    for (int i = 1; i < m; ++i)
        if (unit[size_t(i)].z() > unit[size_t(first)].z())
            first = i;
    std::vector<double> nearest(size_t(m), 1e9); // angle-like distance 1 - cos to the chosen
    int next = first;
    while (int(chosen.size()) < count) {
        chosen.push_back(next);
        nearest[size_t(next)] = -1;
        int best = -1;
        for (int i = 0; i < m; ++i) {
            if (nearest[size_t(i)] < 0)
                continue;
            nearest[size_t(i)] =
                std::min(nearest[size_t(i)], 1.0 - unit[size_t(i)].dot(unit[size_t(next)]));
            if (best < 0 || nearest[size_t(i)] > nearest[size_t(best)])
                best = i;
        }
        if (best < 0)
            break;
        next = best;
    }
    std::sort(chosen.begin(), chosen.end());
    return chosen;
}

struct PixelFit {
    Eigen::Vector3d b{0, 0, 0};
    double a = 0;
    bool ok = false;
};

// Weighted least squares for (b, a) with a ridge on a.
PixelFit solve(const float* I, const Eigen::Vector3d* L, const double* w, int m) {
    Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
    Eigen::Vector4d r = Eigen::Vector4d::Zero();
    double wsum = 0;
    for (int i = 0; i < m; ++i) {
        if (w[i] <= 0)
            continue;
        const Eigen::Vector4d x(L[i].x(), L[i].y(), L[i].z(), 1.0);
        M.noalias() += w[i] * x * x.transpose();
        r.noalias() += (w[i] * double(I[i])) * x;
        wsum += w[i];
    }
    PixelFit f;
    if (wsum < 4.0)
        return f;
    M(3, 3) += 0.05 * wsum; // the ridge on the ambient term
    for (int k = 0; k < 3; ++k)
        M(k, k) += 1e-9 * wsum;
    const Eigen::LDLT<Eigen::Matrix4d> ldlt(M);
    if (ldlt.info() != Eigen::Success)
        return f;
    const Eigen::Vector4d s = ldlt.solve(r);
    if (!s.allFinite())
        return f;
    f.b = s.head<3>();
    f.a = s[3];
    f.ok = true;
    return f;
}

double median(std::vector<double>& v) {
    if (v.empty())
        return 0;
    const size_t mid = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + mid, v.end());
    return v[mid];
}

struct PixelScratch {
    std::vector<int> order;
    std::vector<double> w, absResidual;
};

// One pixel's robust fit; I: the samples' luminance.
void fitPixel(const float* I, const Eigen::Vector3d* L, int m, const NormalOptions& o,
              PixelScratch& s, Eigen::Vector3f& normal, float& albedo, float& ambient,
              uint8_t& valid) {
    normal = Eigen::Vector3f(0, 0, 1);
    albedo = 0;
    ambient = 0;
    valid = 0;
    float peak = 0;
    for (int i = 0; i < m; ++i)
        peak = std::max(peak, std::isfinite(I[i]) ? I[i] : 0.0f);
    if (!(peak > 1e-4f))
        return;
    s.order.resize(size_t(m));
    std::iota(s.order.begin(), s.order.end(), 0);
    std::sort(s.order.begin(), s.order.end(), [&](int x, int y) { return I[x] < I[y]; });
    s.w.assign(size_t(m), 0.0);
    const int lo = int(std::floor(o.darkFraction * m));
    const int hi = m - int(std::floor(o.brightFraction * m));
    for (int k = std::clamp(lo, 0, m); k < std::clamp(hi, 0, m); ++k)
        s.w[size_t(s.order[size_t(k)])] = 1.0;
    PixelFit f = solve(I, L, s.w.data(), m);
    if (!f.ok)
        return;
    for (int it = 0; it < o.iterations; ++it) {
        const double rho = f.b.norm();
        if (!(rho > 1e-6))
            return;
        const Eigen::Vector3d n = f.b / rho;
        s.absResidual.clear();
        for (int i = 0; i < m; ++i)
            if (n.dot(L[i]) >= 0.05)
                s.absResidual.push_back(std::abs(double(I[i]) - f.b.dot(L[i]) - f.a));
        if (s.absResidual.size() < 4)
            return;
        const double sigma = std::max(1.4826 * median(s.absResidual), 0.002 + 0.01 * rho);
        const double c = 4.685 * sigma;
        for (int i = 0; i < m; ++i) {
            const double r = double(I[i]) - f.b.dot(L[i]) - f.a;
            const double u = r / c;
            s.w[size_t(i)] =
                (n.dot(L[i]) >= 0.05 && std::abs(u) < 1.0) ? (1 - u * u) * (1 - u * u) : 0.0;
        }
        const PixelFit next = solve(I, L, s.w.data(), m);
        if (!next.ok)
            break;
        f = next;
    }
    const double rho = f.b.norm();
    if (!(rho > 1e-6) || !f.b.allFinite())
        return;
    const Eigen::Vector3d n = f.b / rho;
    double support = 0;
    for (int i = 0; i < m; ++i)
        support += s.w[size_t(i)];
    normal = n.cast<float>();
    albedo = float(rho);
    ambient = float(f.a);
    valid = support >= 6.0 && n.z() > 0 ? 1 : 0;
    if (!valid)
        normal = Eigen::Vector3f(0, 0, 1);
}

} // namespace

Result<NormalMap> estimateNormals(const Model& model, const NormalOptions& options) {
    const int m = int(model.directions.size());
    if (m < 4 || model.count < m)
        return Status::error(ErrorCode::InvalidArgument,
                             "normals need at least 4 captured lights, the model has " +
                                 std::to_string(m));
    if (!model.hasPlanes() && model.packed()) { // the fit reads full planes
        Model full = model;
        full.expandPlanes(options.threads);
        return estimateNormals(full, options);
    }
    const BlockLayout& lay = model.layout;
    const int nc = model.components(), blocks = lay.count();
    const size_t ps = model.planeSize();
    if (model.meanRgb.size() < ps * 3 || model.eigenRgb.size() < size_t(nc) * ps * 3 ||
        model.coeff.size() < size_t(model.count) * nc * blocks)
        return Status::error(ErrorCode::InvalidArgument, "the model has no RGB planes");
    const std::vector<int> chosen = spreadLights(model.directions, std::max(4, options.maxLights));
    const int n = int(chosen.size());
    std::vector<Eigen::Vector3d> dirs(static_cast<size_t>(n));
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d d = model.directions[size_t(chosen[size_t(i)])];
        dirs[size_t(i)] = d.norm() > 0 ? Eigen::Vector3d(d.normalized()) : Eigen::Vector3d::Zero();
        scatter += dirs[size_t(i)] * dirs[size_t(i)].transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
    if (eig.eigenvalues()[0] < 1e-4 * std::max(scatter.trace(), 1e-12))
        return Status::error(ErrorCode::InvalidArgument,
                             "normals: the captured light directions do not span three "
                             "dimensions (all in one plane)");

    NormalMap out;
    out.width = lay.width;
    out.height = lay.height;
    out.lightsUsed = n;
    const size_t pixels = size_t(lay.width) * lay.height;
    out.normal.assign(pixels, Eigen::Vector3f(0, 0, 1));
    out.albedo.assign(pixels, 0.0f);
    out.ambient.assign(pixels, 0.0f);
    out.valid.assign(pixels, 0);
    const int B = lay.block, pw = lay.paddedWidth;
    parallelFor(blocks, options.threads, [&](int bi, int) {
        const int bx = bi % lay.blocksX, by = bi / lay.blocksX;
        const int x0 = bx * B, y0 = by * B;
        const int tw = std::min(B, lay.width - x0), th = std::min(B, lay.height - y0);
        if (tw <= 0 || th <= 0)
            return;
        const int P = tw * th;
        std::vector<float> coded(size_t(P) * 3);
        std::vector<float> lum(size_t(P) * n); // [pixel * n + light]
        for (int li = 0; li < n; ++li) {
            const int sample = chosen[size_t(li)];
            for (int y = 0; y < th; ++y) {
                const float* mean = &model.meanRgb[(size_t(y0 + y) * pw + x0) * 3];
                std::copy_n(mean, tw * 3, &coded[size_t(y) * tw * 3]);
            }
            const float* a = model.coeff.data() + size_t(sample) * nc * blocks;
            for (int c = 0; c < nc; ++c) {
                const float w = a[size_t(c) * blocks + bi];
                if (w == 0.0f)
                    continue;
                for (int y = 0; y < th; ++y) {
                    const float* e =
                        &model.eigenRgb[((size_t(c) * ps) + size_t(y0 + y) * pw + x0) * 3];
                    float* d = &coded[size_t(y) * tw * 3];
                    for (int v = 0; v < tw * 3; ++v)
                        d[v] += w * e[v];
                }
            }
            for (int p = 0; p < P; ++p) {
                const float r = codedToLinear(model.domain, model.transfer, coded[size_t(p) * 3]);
                const float g =
                    codedToLinear(model.domain, model.transfer, coded[size_t(p) * 3 + 1]);
                const float b =
                    codedToLinear(model.domain, model.transfer, coded[size_t(p) * 3 + 2]);
                lum[size_t(p) * n + li] = kLumR * r + kLumG * g + kLumB * b;
            }
        }
        PixelScratch scratch;
        for (int y = 0; y < th; ++y)
            for (int x = 0; x < tw; ++x) {
                const size_t pix = size_t(y0 + y) * lay.width + (x0 + x);
                fitPixel(&lum[size_t(y * tw + x) * n], dirs.data(), n, options, scratch,
                         out.normal[pix], out.albedo[pix], out.ambient[pix], out.valid[pix]);
            }
    });
    return out;
}

std::vector<uint8_t> normalMapRgb8(const NormalMap& nm) {
    std::vector<uint8_t> rgb(nm.normal.size() * 3);
    for (size_t i = 0; i < nm.normal.size(); ++i)
        for (int c = 0; c < 3; ++c) {
            const float v = std::isfinite(nm.normal[i][c]) ? nm.normal[i][c] : (c == 2 ? 1.f : 0.f);
            rgb[i * 3 + size_t(c)] =
                uint8_t(std::lround(std::clamp((v + 1.0f) * 0.5f, 0.0f, 1.0f) * 255.0f));
        }
    return rgb;
}

ImageF normalMapImage(const NormalMap& nm) {
    ImageF img(nm.width, nm.height, 3);
    for (size_t i = 0; i < nm.normal.size(); ++i)
        for (int c = 0; c < 3; ++c)
            img.data[i * 3 + size_t(c)] = std::clamp((nm.normal[i][c] + 1.0f) * 0.5f, 0.0f, 1.0f);
    return img;
}

Status writeNormalMap(const std::string& path, const NormalMap& nm) {
    if (nm.empty() || nm.width <= 0 || nm.height <= 0)
        return Status::error(ErrorCode::InvalidArgument, "cannot write " + path + ": no normals");
    RawImage raw;
    raw.info = {nm.width, nm.height, 3, SampleFormat::UInt8};
    raw.u8 = normalMapRgb8(nm);
    return writeImage(path, raw);
}

void addSpecular(ImageF& img, const NormalMap& nm, std::span<const Light> lights,
                 const SpecularParams& p) {
    if (img.width != nm.width || img.height != nm.height || img.channels < 3 || nm.empty())
        return;
    const float strength = float(std::max(0.0, p.strength));
    const float exponent = float(std::max(0.0, p.exponent));
    struct Lobe {
        Eigen::Vector3f l, h, rgb;
    };
    std::vector<Lobe> lobes;
    for (const Light& light : lights) {
        const double len = light.dir.norm();
        if (!(len > 0) || !std::isfinite(len))
            continue;
        const Eigen::Vector3f l = (light.dir / len).cast<float>();
        const Eigen::Vector3f h = (l + Eigen::Vector3f(0, 0, 1)).normalized();
        const Eigen::Vector3f rgb = (light.color * light.intensity).cast<float>();
        if (h.allFinite() && rgb.allFinite())
            lobes.push_back({l, h, rgb});
    }
    const int ch = img.channels;
    for (size_t i = 0; i < nm.normal.size(); ++i) {
        if (!nm.valid[i])
            continue;
        const Eigen::Vector3f& n = nm.normal[i];
        float* px = &img.data[i * size_t(ch)];
        for (const Lobe& lobe : lobes) {
            const float nl = n.dot(lobe.l), nh = n.dot(lobe.h);
            if (nl <= 0 || nh <= 0)
                continue;
            const float s = strength * std::pow(nh, exponent) * nl;
            for (int c = 0; c < 3; ++c)
                px[c] += s * lobe.rgb[c];
        }
    }
}

Light rakingLight(double elevationDeg, double azimuthDeg, double intensity) {
    const double e = elevationDeg * std::numbers::pi / 180.0;
    const double a = azimuthDeg * std::numbers::pi / 180.0;
    Light l;
    l.dir = Eigen::Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
    l.intensity = intensity;
    return l;
}

void boostContrast(ImageF& img, double amount) {
    if (img.channels < 3 || amount == 1.0 || !std::isfinite(amount))
        return;
    const size_t pixels = size_t(img.width) * img.height;
    const int ch = img.channels;
    double sum = 0;
    size_t count = 0;
    auto lumOf = [&](size_t i) {
        const float* p = &img.data[i * size_t(ch)];
        return kLumR * p[0] + kLumG * p[1] + kLumB * p[2];
    };
    for (size_t i = 0; i < pixels; ++i) {
        const float y = lumOf(i);
        if (std::isfinite(y) && y > 0) {
            sum += y;
            ++count;
        }
    }
    const double mean = count ? sum / double(count) : 0.0;
    for (size_t i = 0; i < pixels; ++i) {
        const float y = lumOf(i);
        float* p = &img.data[i * size_t(ch)];
        double scale = 0;
        if (mean > 0 && std::isfinite(y) && y > 0)
            scale = std::pow(double(y) / mean, amount - 1.0);
        if (!std::isfinite(scale))
            scale = 0;
        for (int c = 0; c < 3; ++c)
            p[c] = std::isfinite(p[c]) ? float(p[c] * scale) : 0.0f;
    }
}

} // namespace relume
