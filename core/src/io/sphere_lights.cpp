// Light directions from a reflective sphere (highlight RTI).
//
// Per image: the pixels of the disc (inside rim * r and 1 px in from the silhouette), their
// peak and median (the background); pixels above background + threshold * (peak - background)
// grouped into 8-connected blobs; the blob with the most brightness above the threshold is the
// highlight. Its centre is taken on the sphere, not in the image: the mean of its pixels'
// normals, each weighted by its brightness above the threshold and by 1 / n_z (a pixel's area
// on the sphere), so that a highlight squeezed by the sphere's curvature is not pulled toward
// the centre. Then l = 2 (n.v) n - v with v = +z (an orthographic view).
//
// The sphere, when not given: a gradient Hough transform (each edge pixel votes along its
// gradient, both ways, for centres from 3 px to half the image; each peak's radius is the one
// whose edge pixels, pointing radially, cover most of the circle) on the per-pixel median and
// max of (a sample of at most 48 of) the images, downscaled to at most 640 px a side. Each
// candidate is scored by its edge coverage, the share of the sampled images that hold a
// highlight inside it (minus those whose highlight sits near its rim, as the ring of highlights
// in the max image would), and the darkness of its inside in the median image (the reference is
// a black sphere; a scene's own glossy objects are not). The winner is refined at full
// resolution on the max image: along rays from its centre the steepest step (of the polarity
// most rays agree on) is located to a quarter pixel, and a circle is fitted to those points by
// least squares with outliers dropped.
#include "relume/sphere_lights.h"

#include "relume/color.h"
#include "relume/light_file.h"
#include "relume/parallel.h"

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <numbers>
#include <optional>

namespace fs = std::filesystem;

namespace relume {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kMaxSummarySide = 640; // detection works on images at most this size
constexpr int kMaxChecked = 48;      // images sampled for the median and the highlight check

const std::vector<float>& srgbLut8() {
    static const std::vector<float> lut = [] {
        std::vector<float> t(256);
        for (int i = 0; i < 256; ++i)
            t[size_t(i)] = srgbToLinear(float(i) / 255.0f);
        return t;
    }();
    return lut;
}

const std::vector<float>& srgbLut16() {
    static const std::vector<float> lut = [] {
        std::vector<float> t(65536);
        for (int i = 0; i < 65536; ++i)
            t[size_t(i)] = srgbToLinear(float(i) / 65535.0f);
        return t;
    }();
    return lut;
}

// Luminance of the w x h window at (x0, y0) of an image.
GrayImage luminanceWindow(const RawImage& img, int x0, int y0, int w, int h) {
    GrayImage g;
    const ImageInfo& in = img.info;
    const int ch = in.channels;
    if (w <= 0 || h <= 0 || ch <= 0)
        return g;
    g.width = w;
    g.height = h;
    g.data.assign(size_t(w) * size_t(h), 0.0f);
    const std::vector<float>* lut = in.format == SampleFormat::UInt8    ? &srgbLut8()
                                    : in.format == SampleFormat::UInt16 ? &srgbLut16()
                                                                        : nullptr;
    auto value = [&](size_t i) -> float {
        switch (in.format) {
        case SampleFormat::UInt8:
            return i < img.u8.size() ? (*lut)[img.u8[i]] : 0.0f;
        case SampleFormat::UInt16:
            return i < img.u16.size() ? (*lut)[img.u16[i]] : 0.0f;
        case SampleFormat::Float: {
            const float v = i < img.f32.size() ? img.f32[i] : 0.0f;
            return std::isfinite(v) && v > 0.0f ? v : 0.0f;
        }
        }
        return 0.0f;
    };
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const size_t base = (size_t(y0 + y) * size_t(in.width) + size_t(x0 + x)) * size_t(ch);
            g.data[size_t(y) * size_t(w) + size_t(x)] =
                ch >= 3
                    ? 0.2126f * value(base) + 0.7152f * value(base + 1) + 0.0722f * value(base + 2)
                    : value(base);
        }
    return g;
}

// Box average over s x s blocks (pixel j of the result covers js .. js + s - 1).
GrayImage downscale(const GrayImage& g, int s) {
    if (s <= 1)
        return g;
    GrayImage o;
    o.width = std::max(1, g.width / s);
    o.height = std::max(1, g.height / s);
    o.data.assign(size_t(o.width) * size_t(o.height), 0.0f);
    for (int y = 0; y < o.height; ++y)
        for (int x = 0; x < o.width; ++x) {
            double sum = 0;
            int n = 0;
            for (int dy = 0; dy < s; ++dy)
                for (int dx = 0; dx < s; ++dx) {
                    const int X = x * s + dx, Y = y * s + dy;
                    if (X < g.width && Y < g.height) {
                        sum += g.at(X, Y);
                        ++n;
                    }
                }
            o.data[size_t(y) * size_t(o.width) + size_t(x)] = float(sum / std::max(n, 1));
        }
    return o;
}

double median(std::vector<double> v) {
    if (v.empty())
        return 0.0;
    const size_t mid = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + long(mid), v.end());
    return v[mid];
}

// ---- circles --------------------------------------------------------------------------------

struct Candidate {
    SphereCircle circle;
    double coverage = 0;
    const char* source = "";
    // filled by the check
    int highlights = 0;
    int nearRim = 0;
    double darkness = 0;
    double score = 0;
};

// atan2 to about 1e-5 rad.
float fastAtan2(float y, float x) {
    const float ax = std::abs(x), ay = std::abs(y), mx = std::max(ax, ay);
    if (!(mx > 0))
        return 0.0f;
    const float a = std::min(ax, ay) / mx, q = a * a;
    float r = ((-0.0464964749f * q + 0.15931422f) * q - 0.327622764f) * q * a + a;
    if (ay > ax)
        r = 1.57079637f - r;
    if (x < 0)
        r = 3.14159274f - r;
    return y < 0 ? -r : r;
}

struct Edge {
    float x, y, ux, uy; // position and unit gradient (toward brighter)
};

std::vector<float> perceptual(const GrayImage& g) {
    std::vector<float> p(g.data.size());
    for (size_t i = 0; i < p.size(); ++i)
        p[i] = linearToSrgb(g.data[i]);
    return p;
}

// Every circle whose edge shows over at least half its circumference, centred on a local
// maximum of the votes.
std::vector<Candidate> houghCircles(const GrayImage& g, const char* source) {
    std::vector<Candidate> out;
    const int w = g.width, h = g.height;
    if (w < 12 || h < 12)
        return out;
    const std::vector<float> p = perceptual(g);
    auto P = [&](int x, int y) { return p[size_t(y) * size_t(w) + size_t(x)]; };
    std::vector<float> gx(p.size(), 0.0f), gy(p.size(), 0.0f), mag(p.size(), 0.0f);
    std::vector<double> mags;
    mags.reserve(p.size());
    for (int y = 1; y < h - 1; ++y)
        for (int x = 1; x < w - 1; ++x) {
            const float sx = (P(x + 1, y - 1) + 2 * P(x + 1, y) + P(x + 1, y + 1) -
                              P(x - 1, y - 1) - 2 * P(x - 1, y) - P(x - 1, y + 1)) /
                             8.0f;
            const float sy = (P(x - 1, y + 1) + 2 * P(x, y + 1) + P(x + 1, y + 1) -
                              P(x - 1, y - 1) - 2 * P(x, y - 1) - P(x + 1, y - 1)) /
                             8.0f;
            const size_t i = size_t(y) * size_t(w) + size_t(x);
            gx[i] = sx;
            gy[i] = sy;
            mag[i] = std::hypot(sx, sy);
            mags.push_back(mag[i]);
        }
    std::sort(mags.begin(), mags.end());
    const double p99 = mags.empty() ? 0.0 : mags[size_t(0.99 * double(mags.size() - 1))];
    const float tau = float(std::max(0.02, 0.2 * p99));
    std::vector<Edge> edges;
    for (int y = 1; y < h - 1; ++y)
        for (int x = 1; x < w - 1; ++x) {
            const size_t i = size_t(y) * size_t(w) + size_t(x);
            const float m = mag[i];
            if (m < tau)
                continue;
            const float ux = gx[i] / m, uy = gy[i] / m;
            const int ox = int(std::lround(ux)), oy = int(std::lround(uy));
            const float a = mag[size_t(y + oy) * size_t(w) + size_t(x + ox)];
            const float b = mag[size_t(y - oy) * size_t(w) + size_t(x - ox)];
            if (m >= a && m >= b) // a ridge of the gradient: the edge itself
                edges.push_back({float(x), float(y), ux, uy});
        }
    if (edges.size() < 16)
        return out;

    const int rmin = std::max(3, std::min(w, h) / 100), rmax = std::min(w, h) / 2;
    std::vector<float> acc(p.size(), 0.0f);
    for (const Edge& e : edges)
        for (int sgn = -1; sgn <= 1; sgn += 2)
            for (int t = rmin; t <= rmax; ++t) {
                const int qx = int(std::lround(e.x + float(sgn * t) * e.ux));
                const int qy = int(std::lround(e.y + float(sgn * t) * e.uy));
                if (qx < 0 || qy < 0 || qx >= w || qy >= h)
                    break;
                acc[size_t(qy) * size_t(w) + size_t(qx)] += 1.0f / float(t);
            }
    std::vector<float> blur(acc.size(), 0.0f);
    for (int y = 1; y < h - 1; ++y)
        for (int x = 1; x < w - 1; ++x) {
            float s = 0;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx)
                    s += acc[size_t(y + dy) * size_t(w) + size_t(x + dx)];
            blur[size_t(y) * size_t(w) + size_t(x)] = s / 9.0f;
        }
    // Local maxima over 5 x 5, strongest first.
    struct Peak {
        float v;
        int x, y;
    };
    std::vector<Peak> peaks;
    const float minVotes = float(0.25 * 2.0 * kPi / 9.0); // a quarter of a circle, blurred
    for (int y = 2; y < h - 2; ++y)
        for (int x = 2; x < w - 2; ++x) {
            const float v = blur[size_t(y) * size_t(w) + size_t(x)];
            if (v < minVotes)
                continue;
            bool top = true;
            for (int dy = -2; dy <= 2 && top; ++dy)
                for (int dx = -2; dx <= 2; ++dx)
                    if ((dx || dy) && blur[size_t(y + dy) * size_t(w) + size_t(x + dx)] > v) {
                        top = false;
                        break;
                    }
            if (top)
                peaks.push_back({v, x, y});
        }
    std::sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) { return a.v > b.v; });

    // Each peak's best radius (in parallel; each thread its own masks), then the peaks kept
    // strongest first, one per 3 px.
    std::vector<Candidate> each(peaks.size());
    const int threads = resolveThreads(0);
    std::vector<std::vector<uint64_t>> masks(size_t(threads) * 2,
                                             std::vector<uint64_t>(size_t(rmax) + 2));
    parallelFor(int(peaks.size()), threads, [&](int k, int slot) {
        const Peak& pk = peaks[size_t(k)];
        std::vector<uint64_t>& inMask = masks[size_t(slot) * 2];
        std::vector<uint64_t>& outMask = masks[size_t(slot) * 2 + 1];
        // The centre to a fraction of a pixel: the vote-weighted mean around the peak.
        double sx = 0, sy = 0, sw = 0;
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                const double v = acc[size_t(pk.y + dy) * size_t(w) + size_t(pk.x + dx)];
                sx += v * (pk.x + dx);
                sy += v * (pk.y + dy);
                sw += v;
            }
        const double cx = sw > 0 ? sx / sw : pk.x, cy = sw > 0 ? sy / sw : pk.y;
        std::fill(inMask.begin(), inMask.end(), 0);
        std::fill(outMask.begin(), outMask.end(), 0);
        const float fcx = float(cx), fcy = float(cy);
        const float lo2 = float((rmin - 1) * (rmin - 1)), hi2 = float((rmax + 1) * (rmax + 1));
        for (const Edge& e : edges) {
            const float dx = e.x - fcx, dy = e.y - fcy, d2 = dx * dx + dy * dy;
            if (d2 < lo2 || d2 > hi2 || !(d2 > 0))
                continue;
            const float dot = dx * e.ux + dy * e.uy; // d * cos(gradient, radius)
            if (dot * dot < 0.81f * d2)
                continue; // not radial within 26 degrees
            const float ang = fastAtan2(dy, dx) + float(kPi);
            const long R = std::lround(std::sqrt(d2));
            for (long r = R - 1; r <= R + 1; ++r) {
                if (r < rmin || r > rmax)
                    continue;
                const int sectors = std::clamp(int(kPi * double(r)), 8, 64);
                const int sector =
                    std::clamp(int(ang / float(2.0 * kPi) * float(sectors)), 0, sectors - 1);
                (dot > 0 ? inMask : outMask)[size_t(r)] |= uint64_t(1) << sector;
            }
        }
        double bestCov = 0, bestTie = -1;
        int bestR = 0;
        for (int r = rmin; r <= rmax; ++r) {
            const int sectors = std::clamp(int(kPi * double(r)), 8, 64);
            for (const auto* mask : {&inMask, &outMask}) {
                const double cov = double(std::popcount((*mask)[size_t(r)])) / sectors;
                const double tie = cov * 4 +
                                   double(std::popcount((*mask)[size_t(r - 1)])) / sectors +
                                   double(std::popcount((*mask)[size_t(r + 1)])) / sectors;
                if (tie > bestTie) {
                    bestTie = tie;
                    bestCov = cov;
                    bestR = r;
                }
            }
        }
        Candidate& c = each[size_t(k)];
        c.circle = {cx, cy, double(bestR)};
        c.coverage = bestR > 0 ? bestCov : 0.0;
        c.source = source;
    });
    for (const Candidate& c : each) {
        if (c.coverage < 0.5)
            continue;
        bool near = false;
        for (const Candidate& o : out)
            near = near || std::hypot(c.circle.cx - o.circle.cx, c.circle.cy - o.circle.cy) < 3.0;
        if (!near)
            out.push_back(c);
    }
    return out;
}

// Least-squares circle through points: the algebraic fit, then Gauss-Newton on the distances.
std::optional<SphereCircle> fitCircle(const std::vector<Eigen::Vector2d>& pts) {
    if (pts.size() < 6)
        return std::nullopt;
    Eigen::MatrixXd A(pts.size(), 3);
    Eigen::VectorXd b(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) {
        A(long(i), 0) = pts[i].x();
        A(long(i), 1) = pts[i].y();
        A(long(i), 2) = 1.0;
        b(long(i)) = -(pts[i].squaredNorm());
    }
    const Eigen::Vector3d s = A.colPivHouseholderQr().solve(b);
    double cx = -0.5 * s(0), cy = -0.5 * s(1);
    const double r2 = cx * cx + cy * cy - s(2);
    if (!(r2 > 0) || !std::isfinite(r2))
        return std::nullopt;
    double r = std::sqrt(r2);
    for (int it = 0; it < 10; ++it) {
        Eigen::MatrixXd J(pts.size(), 3);
        Eigen::VectorXd res(pts.size());
        for (size_t i = 0; i < pts.size(); ++i) {
            const double dx = pts[i].x() - cx, dy = pts[i].y() - cy, d = std::hypot(dx, dy);
            if (d <= 0)
                return std::nullopt;
            res(long(i)) = d - r;
            J(long(i), 0) = -dx / d;
            J(long(i), 1) = -dy / d;
            J(long(i), 2) = -1.0;
        }
        const Eigen::Vector3d step = J.colPivHouseholderQr().solve(-res);
        cx += step(0);
        cy += step(1);
        r += step(2);
        if (step.norm() < 1e-6)
            break;
    }
    if (!std::isfinite(cx) || !std::isfinite(cy) || !(r > 0))
        return std::nullopt;
    return SphereCircle{cx, cy, r};
}

struct EdgeFit {
    SphereCircle circle;
    double rms = 0;
    int points = 0;
};

// The silhouette near `guess` (within +-window px), on full-resolution linear luminance (where
// a pixel straddling the edge is the mix of the two sides by its coverage, so that the steepest
// step is at the edge itself).
std::optional<EdgeFit> refineOnEdges(const GrayImage& g, const SphereCircle& guess, double window) {
    const int w = g.width, h = g.height;
    const int x0 = std::max(0, int(std::floor(guess.cx - guess.radius - window - 2)));
    const int y0 = std::max(0, int(std::floor(guess.cy - guess.radius - window - 2)));
    const int x1 = std::min(w - 1, int(std::ceil(guess.cx + guess.radius + window + 2)));
    const int y1 = std::min(h - 1, int(std::ceil(guess.cy + guess.radius + window + 2)));
    if (x1 - x0 < 4 || y1 - y0 < 4)
        return std::nullopt;
    const int cw = x1 - x0 + 1, chh = y1 - y0 + 1;
    std::vector<float> p(size_t(cw) * size_t(chh));
    for (int y = 0; y < chh; ++y)
        for (int x = 0; x < cw; ++x)
            p[size_t(y) * size_t(cw) + size_t(x)] = g.at(x0 + x, y0 + y);
    auto sample = [&](double X, double Y, float& v) {
        X -= x0;
        Y -= y0;
        if (!(X >= 0 && Y >= 0 && X <= cw - 1.001 && Y <= chh - 1.001))
            return false;
        const int ix = int(X), iy = int(Y);
        const float fx = float(X - ix), fy = float(Y - iy);
        const float* r0 = &p[size_t(iy) * size_t(cw) + size_t(ix)];
        const float* r1 = r0 + cw;
        v = (r0[0] * (1 - fx) + r0[1] * fx) * (1 - fy) + (r1[0] * (1 - fx) + r1[1] * fx) * fy;
        return true;
    };
    const int rays = std::clamp(int(2.0 * kPi * guess.radius), 64, 720);
    const double step = 0.25;
    const int n = int(2.0 * window / step) + 1;
    struct Ray {
        double tPos = 0, vPos = 0, tNeg = 0, vNeg = 0; // steepest rise and fall outward
        double ux = 0, uy = 0;
        bool ok = false;
    };
    std::vector<Ray> rs(static_cast<size_t>(rays));
    std::vector<float> f(static_cast<size_t>(n));
    for (int k = 0; k < rays; ++k) {
        Ray& ray = rs[size_t(k)];
        const double a = 2.0 * kPi * (k + 0.5) / rays;
        ray.ux = std::cos(a);
        ray.uy = std::sin(a);
        bool inside = true;
        for (int i = 0; i < n && inside; ++i) {
            const double t = guess.radius - window + i * step;
            inside = sample(guess.cx + t * ray.ux, guess.cy + t * ray.uy, f[size_t(i)]);
        }
        if (!inside)
            continue;
        // Difference over one pixel (+-2 steps), its extremes to a fraction of a step.
        int iPos = -1, iNeg = -1;
        double dPos = 0, dNeg = 0;
        std::vector<double> d(static_cast<size_t>(n), 0.0);
        for (int i = 2; i + 2 < n; ++i) {
            d[size_t(i)] = double(f[size_t(i + 2)]) - double(f[size_t(i - 2)]);
            if (d[size_t(i)] > dPos) {
                dPos = d[size_t(i)];
                iPos = i;
            }
            if (d[size_t(i)] < dNeg) {
                dNeg = d[size_t(i)];
                iNeg = i;
            }
        }
        auto vertex = [&](int i) {
            if (i <= 2 || i + 3 >= n)
                return double(i);
            const double a0 = d[size_t(i - 1)], a1 = d[size_t(i)], a2 = d[size_t(i + 1)];
            const double den = a0 - 2 * a1 + a2;
            return std::abs(den) > 1e-12 ? i + std::clamp(0.5 * (a0 - a2) / den, -0.5, 0.5)
                                         : double(i);
        };
        if (iPos >= 0) {
            ray.tPos = guess.radius - window + vertex(iPos) * step;
            ray.vPos = dPos;
        }
        if (iNeg >= 0) {
            ray.tNeg = guess.radius - window + vertex(iNeg) * step;
            ray.vNeg = -dNeg;
        }
        ray.ok = true;
    }
    double sumPos = 0, sumNeg = 0;
    for (const Ray& r : rs)
        if (r.ok) {
            sumPos += r.vPos;
            sumNeg += r.vNeg;
        }
    const bool rise = sumPos >= sumNeg; // brighter outside: a dark sphere
    std::vector<double> strengths;
    for (const Ray& r : rs)
        if (r.ok)
            strengths.push_back(rise ? r.vPos : r.vNeg);
    if (strengths.size() < 16)
        return std::nullopt;
    const double minStrength = std::max(0.005, 0.3 * median(strengths));
    std::vector<Eigen::Vector2d> pts;
    for (const Ray& r : rs) {
        if (!r.ok || (rise ? r.vPos : r.vNeg) < minStrength)
            continue;
        const double t = rise ? r.tPos : r.tNeg;
        pts.emplace_back(guess.cx + t * r.ux, guess.cy + t * r.uy);
    }
    if (pts.size() < std::max<size_t>(16, size_t(rays) / 3))
        return std::nullopt;
    std::optional<SphereCircle> c;
    for (int it = 0; it < 4; ++it) {
        c = fitCircle(pts);
        if (!c)
            return std::nullopt;
        std::vector<double> res;
        for (const auto& q : pts)
            res.push_back(std::abs(std::hypot(q.x() - c->cx, q.y() - c->cy) - c->radius));
        const double limit = std::max(2.5 * 1.4826 * median(res), 0.25);
        std::vector<Eigen::Vector2d> keep;
        for (size_t i = 0; i < pts.size(); ++i)
            if (res[i] <= limit)
                keep.push_back(pts[i]);
        if (keep.size() == pts.size() || keep.size() < size_t(rays) / 3)
            break;
        pts.swap(keep);
    }
    c = fitCircle(pts);
    if (!c)
        return std::nullopt;
    double ss = 0;
    for (const auto& q : pts) {
        const double r = std::hypot(q.x() - c->cx, q.y() - c->cy) - c->radius;
        ss += r * r;
    }
    return EdgeFit{*c, std::sqrt(ss / double(pts.size())), int(pts.size())};
}

// What detection works on: the full-resolution max image, and downscaled copies of the max
// and of a sample of the images.
struct StackSummary {
    int width = 0, height = 0, scale = 1;
    GrayImage maxFull, maxSmall;
    std::vector<GrayImage> checked; // downscaled, at most kMaxChecked
};

int summaryScale(int w, int h) {
    return std::max(1, (std::max(w, h) + kMaxSummarySide - 1) / kMaxSummarySide);
}

bool isChecked(int index, int count) {
    const int k = std::min(count, kMaxChecked);
    return (int64_t(index) * k) % count < k;
}

void mergeMax(GrayImage& into, const GrayImage& g) {
    if (into.data.empty()) {
        into = g;
        return;
    }
    for (size_t i = 0; i < into.data.size() && i < g.data.size(); ++i)
        into.data[i] = std::max(into.data[i], g.data[i]);
}

GrayImage medianImage(const std::vector<GrayImage>& images) {
    GrayImage m;
    if (images.empty())
        return m;
    m.width = images[0].width;
    m.height = images[0].height;
    m.data.assign(images[0].data.size(), 0.0f);
    std::vector<float> v(images.size());
    for (size_t i = 0; i < m.data.size(); ++i) {
        for (size_t k = 0; k < images.size(); ++k)
            v[k] = images[k].data[i];
        std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
        m.data[i] = v[v.size() / 2];
    }
    return m;
}

SphereCircle toFull(const SphereCircle& c, int s) {
    return {c.cx * s + 0.5 * (s - 1), c.cy * s + 0.5 * (s - 1), c.radius * s};
}

std::string circleText(const SphereCircle& c) {
    char b[96];
    std::snprintf(b, sizeof b, "%.1f,%.1f radius %.1f", c.cx, c.cy, c.radius);
    return b;
}

Result<SphereDetection> detectFromSummary(const StackSummary& s) {
    const GrayImage med = medianImage(s.checked);
    // Darkness of a circle's inside in the median image (perceptual), over the inner 80%, on a
    // grid of at most ~400 points.
    auto darkness = [&](const SphereCircle& c) {
        std::vector<double> inside;
        const double r = 0.8 * c.radius, step = std::max(1.0, r / 10.0);
        for (double y = c.cy - r; y <= c.cy + r; y += step)
            for (double x = c.cx - r; x <= c.cx + r; x += step) {
                const int X = int(std::lround(x)), Y = int(std::lround(y));
                if (X >= 0 && Y >= 0 && X < med.width && Y < med.height &&
                    std::hypot(x - c.cx, y - c.cy) <= r)
                    inside.push_back(linearToSrgb(med.at(X, Y)));
            }
        return std::clamp(1.0 - 2.0 * median(inside), 0.0, 1.0);
    };
    // The circles of both images, the likeliest (edge seen, dark inside) checked for highlights.
    std::vector<Candidate> cands;
    for (const auto* src : {&med, &s.maxSmall}) {
        std::vector<Candidate> found =
            houghCircles(*src, src == &med ? "median image" : "max image");
        for (Candidate& c : found)
            c.darkness = darkness(c.circle);
        std::sort(found.begin(), found.end(), [](const Candidate& a, const Candidate& b) {
            return a.coverage * a.darkness > b.coverage * b.darkness;
        });
        for (size_t k = 0; k < found.size() && k < 24; ++k)
            if (found[k].darkness > 0.2)
                cands.push_back(found[k]);
    }
    if (cands.empty())
        return Status::error(ErrorCode::BadInput, "no dark circle found in the images: give the "
                                                  "sphere as X,Y,R");
    const int checked = int(s.checked.size());
    for (Candidate& c : cands) {
        for (const GrayImage& g : s.checked) {
            const Highlight hl = findHighlight(g, c.circle);
            if (!hl.found)
                continue;
            ++c.highlights;
            if (std::hypot(hl.normal.x(), hl.normal.y()) > 0.8)
                ++c.nearRim;
        }
        const double hfrac = checked > 0 ? double(c.highlights) / checked : 0.0;
        const double rimFrac = c.highlights > 0 ? double(c.nearRim) / c.highlights : 0.0;
        c.score = hfrac >= 0.2 ? c.coverage * (0.25 + hfrac) * (1.0 - rimFrac) * c.darkness : 0.0;
    }
    const Candidate* best = &cands[0];
    for (const Candidate& c : cands)
        if (c.score > best->score)
            best = &c;
    if (!(best->score > 0)) {
        const Candidate* most = &cands[0];
        for (const Candidate& c : cands)
            if (c.highlights > most->highlights)
                most = &c;
        char b[256];
        std::snprintf(b, sizeof b,
                      "no dark reflective sphere found in the images (the likeliest circle, %s, "
                      "holds a highlight in %d of %d images): give the sphere as X,Y,R",
                      circleText(toFull(most->circle, s.scale)).c_str(), most->highlights, checked);
        return Status::error(ErrorCode::BadInput, b);
    }
    SphereDetection d;
    d.circle = toFull(best->circle, s.scale);
    d.edgeCoverage = best->coverage;
    d.highlightImages = best->highlights;
    d.checkedImages = checked;
    d.source = best->source;
    // Sub-pixel refinement at full resolution, twice (the second in a narrower window).
    double window = std::max(2.0 * s.scale + 1.5, 0.08 * d.circle.radius);
    for (int pass = 0; pass < 2; ++pass) {
        const auto fit = refineOnEdges(s.maxFull, d.circle, window);
        if (!fit)
            break;
        const double moved =
            std::hypot(fit->circle.cx - d.circle.cx, fit->circle.cy - d.circle.cy) +
            std::abs(fit->circle.radius - d.circle.radius);
        if (moved > 2.0 * window || fit->rms > 0.1 * d.circle.radius)
            break;
        d.circle = fit->circle;
        d.fitRmsPixels = fit->rms;
        d.edgePoints = fit->points;
        window = std::max(2.0, 0.03 * d.circle.radius);
    }
    return d;
}

} // namespace

GrayImage linearLuminance(const RawImage& image) {
    return luminanceWindow(image, 0, 0, image.info.width, image.info.height);
}

Eigen::Vector3d sphereNormalAt(const SphereCircle& c, double x, double y) {
    if (!(c.radius > 0))
        return Eigen::Vector3d::UnitZ();
    double nx = (x - c.cx) / c.radius, ny = -(y - c.cy) / c.radius;
    const double q = nx * nx + ny * ny;
    if (q >= 1.0) {
        const double s = 1.0 / std::sqrt(q);
        return {nx * s, ny * s, 0.0};
    }
    return {nx, ny, std::sqrt(1.0 - q)};
}

Eigen::Vector3d mirrorLight(const Eigen::Vector3d& n) {
    const Eigen::Vector3d v(0, 0, 1);
    Eigen::Vector3d l = 2.0 * n.dot(v) * n - v;
    const double len = l.norm();
    return len > 0 ? Eigen::Vector3d(l / len) : v;
}

bool highlightPoint(const SphereCircle& c, const Eigen::Vector3d& light, double& x, double& y) {
    const double len = light.norm();
    if (!(len > 0) || !std::isfinite(len))
        return false;
    const Eigen::Vector3d hv = light / len + Eigen::Vector3d(0, 0, 1);
    if (hv.norm() < 1e-9)
        return false;
    const Eigen::Vector3d n = hv.normalized();
    x = c.cx + c.radius * n.x();
    y = c.cy - c.radius * n.y();
    return true;
}

double elevationDeg(const Eigen::Vector3d& d) {
    const double len = d.norm();
    return len > 0 ? std::asin(std::clamp(d.z() / len, -1.0, 1.0)) * 180.0 / kPi : 0.0;
}

Highlight findHighlight(const GrayImage& img, const SphereCircle& c, const HighlightOptions& o) {
    Highlight hl;
    char b[256];
    if (!(c.radius >= 2.0) || !std::isfinite(c.cx) || !std::isfinite(c.cy)) {
        hl.reason = "the sphere is too small (radius under 2 pixels)";
        return hl;
    }
    const double rs = std::min(o.rim * c.radius, c.radius - 1.0);
    if (!(std::abs(c.cx) < 1e7 && std::abs(c.cy) < 1e7 && c.radius < 1e7) || c.cx + rs < 0 ||
        c.cy + rs < 0 || c.cx - rs > img.width - 1 || c.cy - rs > img.height - 1) {
        hl.reason = "the sphere lies outside the image";
        return hl;
    }
    const int bx0 = std::max(0, int(std::ceil(c.cx - rs))),
              by0 = std::max(0, int(std::ceil(c.cy - rs)));
    const int bx1 = std::min(img.width - 1, int(std::floor(c.cx + rs)));
    const int by1 = std::min(img.height - 1, int(std::floor(c.cy + rs)));
    if (bx1 < bx0 || by1 < by0) {
        hl.reason = "the sphere lies outside the image";
        return hl;
    }
    const int bw = bx1 - bx0 + 1, bh = by1 - by0 + 1;
    // -2: outside the disc; -1: inside, not yet labelled.
    std::vector<int> label(size_t(bw) * size_t(bh), -2);
    std::vector<double> values;
    for (int y = by0; y <= by1; ++y)
        for (int x = bx0; x <= bx1; ++x)
            if ((x - c.cx) * (x - c.cx) + (y - c.cy) * (y - c.cy) <= rs * rs) {
                label[size_t(y - by0) * size_t(bw) + size_t(x - bx0)] = -1;
                values.push_back(img.at(x, y));
            }
    if (values.size() < 12) {
        hl.reason = "the sphere holds too few pixels";
        return hl;
    }
    hl.peak = *std::max_element(values.begin(), values.end());
    hl.background = median(values);
    if (!(hl.peak >= o.minPeak)) {
        std::snprintf(b, sizeof b, "no bright spot on the sphere (brightest %.3f, needs %.3f)",
                      hl.peak, o.minPeak);
        hl.reason = b;
        return hl;
    }
    if (!(hl.peak >= o.minContrast * hl.background)) {
        std::snprintf(b, sizeof b,
                      "nothing stands out on the sphere (brightest %.3f is %.1f times its median "
                      "%.3f, needs %.1f)",
                      hl.peak, hl.peak / std::max(hl.background, 1e-9), hl.background,
                      o.minContrast);
        hl.reason = b;
        return hl;
    }
    const double T = hl.background + o.threshold * (hl.peak - hl.background);
    struct Blob {
        double mass = 0;
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        int pixels = 0;
        bool rim = false;
        std::vector<int> members;
    };
    std::vector<Blob> blobs;
    std::vector<int> stack;
    for (int y = by0; y <= by1; ++y)
        for (int x = bx0; x <= bx1; ++x) {
            const size_t li = size_t(y - by0) * size_t(bw) + size_t(x - bx0);
            if (label[li] != -1 || !(img.at(x, y) > T))
                continue;
            const int id = int(blobs.size());
            blobs.emplace_back();
            Blob& bl = blobs.back();
            label[li] = id;
            stack.assign(1, int(li));
            while (!stack.empty()) {
                const int cur = stack.back();
                stack.pop_back();
                const int X = cur % bw + bx0, Y = cur / bw + by0;
                const double v = img.at(X, Y);
                const Eigen::Vector3d n = sphereNormalAt(c, X, Y);
                const double wgt = (v - T) / std::max(n.z(), 0.15);
                bl.mass += v - T;
                bl.sum += wgt * n;
                ++bl.pixels;
                bl.members.push_back(cur);
                if (std::hypot(X - c.cx, Y - c.cy) > rs - 1.0)
                    bl.rim = true;
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx) {
                        const int nx = X + dx - bx0, ny = Y + dy - by0;
                        if ((!dx && !dy) || nx < 0 || ny < 0 || nx >= bw || ny >= bh)
                            continue;
                        const size_t ni = size_t(ny) * size_t(bw) + size_t(nx);
                        if (label[ni] == -1 && img.at(X + dx, Y + dy) > T) {
                            label[ni] = id;
                            stack.push_back(int(ni));
                        }
                    }
            }
        }
    if (blobs.empty()) { // a flat top at the peak: every pixel equal (T == peak)
        hl.reason = "no highlight on the sphere (it is uniformly lit)";
        return hl;
    }
    size_t mainIdx = 0;
    double total = 0;
    for (size_t i = 0; i < blobs.size(); ++i) {
        total += blobs[i].mass;
        if (blobs[i].mass > blobs[mainIdx].mass)
            mainIdx = i;
    }
    const Blob& main = blobs[mainIdx];
    for (const Blob& bl : blobs)
        if (bl.mass >= 0.05 * main.mass)
            ++hl.blobs;
    Eigen::Vector3d n =
        main.sum.norm() > 0 ? Eigen::Vector3d(main.sum.normalized()) : Eigen::Vector3d::UnitZ();
    double sw = 0, sa = 0;
    for (int cur : main.members) {
        const int X = cur % bw + bx0, Y = cur / bw + by0;
        const Eigen::Vector3d m = sphereNormalAt(c, X, Y);
        const double wgt = (img.at(X, Y) - T) / std::max(m.z(), 0.15);
        const double a = std::acos(std::clamp(m.dot(n), -1.0, 1.0));
        sw += wgt;
        sa += wgt * a * a;
    }
    hl.spreadDeg = sw > 0 ? std::sqrt(sa / sw) * 180.0 / kPi : 0.0;
    hl.pixels = main.pixels;
    // The centre over the blob grown down to the lower threshold (its tails make the centre
    // exact to a small fraction of a pixel), within a few radii of the core.
    const double Tf =
        hl.background + std::min(o.fineThreshold, o.threshold) * (hl.peak - hl.background);
    const double ccx = c.cx + c.radius * n.x(), ccy = c.cy - c.radius * n.y();
    const double reach = 2.0 * std::sqrt(double(main.pixels) / kPi) + 2.0;
    std::vector<char> fine(label.size(), 0);
    stack = main.members;
    for (int cur : stack)
        fine[size_t(cur)] = 1;
    Eigen::Vector3d fineSum = Eigen::Vector3d::Zero();
    while (!stack.empty()) {
        const int cur = stack.back();
        stack.pop_back();
        const int X = cur % bw + bx0, Y = cur / bw + by0;
        const Eigen::Vector3d m = sphereNormalAt(c, X, Y);
        fineSum += (img.at(X, Y) - Tf) / std::max(m.z(), 0.15) * m;
        for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
                const int nx = X + dx - bx0, ny = Y + dy - by0;
                if ((!dx && !dy) || nx < 0 || ny < 0 || nx >= bw || ny >= bh)
                    continue;
                const size_t ni = size_t(ny) * size_t(bw) + size_t(nx);
                if (label[ni] == -2 || fine[ni] || !(img.at(X + dx, Y + dy) > Tf) ||
                    std::hypot(X + dx - ccx, Y + dy - ccy) > reach)
                    continue;
                fine[ni] = 1;
                stack.push_back(int(ni));
            }
    }
    if (fineSum.norm() > 0)
        n = fineSum.normalized();
    hl.normal = n;
    hl.direction = mirrorLight(n);
    hl.x = c.cx + c.radius * n.x();
    hl.y = c.cy - c.radius * n.y();
    if (hl.spreadDeg > o.maxSpreadDeg) {
        std::snprintf(b, sizeof b,
                      "the brightest spot is too spread out for a light's highlight (%d pixels, "
                      "RMS %.1f degrees on the sphere, at most %.1f)",
                      hl.pixels, hl.spreadDeg, o.maxSpreadDeg);
        hl.reason = b;
        return hl;
    }
    hl.found = true;
    const double strength = std::clamp((hl.peak - hl.background) / (3.0 * o.minPeak), 0.0, 1.0);
    const double q = hl.spreadDeg / o.maxSpreadDeg;
    const double compact = std::clamp(1.0 - q * q, 0.0, 1.0);
    const double unique = total > 0 ? main.mass / total : 1.0;
    const double geometry = std::clamp(n.z() / std::cos(kPi / 4), 0.0, 1.0);
    hl.confidence = strength * compact * unique * geometry * (main.rim ? 0.5 : 1.0);
    return hl;
}

std::string SphereDetection::describe() const {
    char b[320];
    std::snprintf(b, sizeof b,
                  "%.2f,%.2f radius %.2f (found on the %s: %.0f%% of its edge seen, a highlight in "
                  "%d of %d images checked",
                  circle.cx, circle.cy, circle.radius, source.c_str(), 100.0 * edgeCoverage,
                  highlightImages, checkedImages);
    std::string s = b;
    if (edgePoints > 0) {
        std::snprintf(b, sizeof b, "; edge fitted to %d points, RMS %.2f px)", edgePoints,
                      fitRmsPixels);
        s += b;
    } else {
        s += "; not refined)";
    }
    return s;
}

Result<SphereDetection> detectSphere(const std::vector<GrayImage>& images) {
    if (images.empty())
        return Status::error(ErrorCode::InvalidArgument, "no images to find the sphere in");
    StackSummary s;
    s.width = images[0].width;
    s.height = images[0].height;
    s.scale = summaryScale(s.width, s.height);
    const int n = int(images.size());
    for (int i = 0; i < n; ++i) {
        const GrayImage& g = images[size_t(i)];
        if (g.width != s.width || g.height != s.height || g.data.size() != images[0].data.size())
            return Status::error(ErrorCode::BadInput,
                                 "image " + std::to_string(i + 1) + " is " +
                                     std::to_string(g.width) + "x" + std::to_string(g.height) +
                                     ", the first is " + std::to_string(s.width) + "x" +
                                     std::to_string(s.height));
        mergeMax(s.maxFull, g);
        const GrayImage small = downscale(g, s.scale);
        mergeMax(s.maxSmall, small);
        if (isChecked(i, n))
            s.checked.push_back(small);
    }
    return detectFromSummary(s);
}

int SphereLightsResult::found() const {
    return int(std::count_if(highlights.begin(), highlights.end(),
                             [](const Highlight& h) { return h.found; }));
}

Result<SphereLightsResult> lightsFromSphere(const std::vector<std::string>& paths,
                                            const SphereLightsOptions& options,
                                            const ProgressFn& progress) {
    if (paths.empty())
        return Status::error(ErrorCode::InvalidArgument, "no images given");
    auto info = readImageInfo(paths[0]);
    if (!info)
        return info.status();
    SphereLightsResult out;
    out.paths = paths;
    out.width = info->width;
    out.height = info->height;
    const int n = int(paths.size()), w = out.width, h = out.height;
    if (!options.autoDetect) {
        const SphereCircle& c = options.circle;
        if (!(c.radius >= 3.0) || !std::isfinite(c.cx) || !std::isfinite(c.cy) ||
            c.cx - c.radius < -1.0 || c.cy - c.radius < -1.0 || c.cx + c.radius > w ||
            c.cy + c.radius > h)
            return Status::error(ErrorCode::InvalidArgument,
                                 "the sphere " + circleText(c) + " does not fit in the " +
                                     std::to_string(w) + "x" + std::to_string(h) + " images (" +
                                     paths[0] +
                                     "): it needs a radius of 3 pixels or more "
                                     "and the whole circle inside the image");
        out.circle = c;
    }
    std::mutex mutex;
    std::vector<Status> errors(static_cast<size_t>(n));
    std::atomic<bool> stop{false};
    // Image i, read and checked against the first one's size; on failure its error is kept and
    // every worker stops.
    auto readSameSize = [&](int i) {
        auto raw = readImage(paths[size_t(i)]);
        if (raw && (raw->info.width != w || raw->info.height != h))
            raw = Status::error(
                ErrorCode::BadInput,
                paths[size_t(i)] + ": the image is " + std::to_string(raw->info.width) + "x" +
                    std::to_string(raw->info.height) + ", the others are " + std::to_string(w) +
                    "x" + std::to_string(h) + " (as " + paths[0] + ")");
        if (!raw) {
            errors[size_t(i)] = raw.status();
            stop.store(true);
        }
        return raw;
    };
    int done = 0;
    const double readShare = options.autoDetect ? 0.5 : 0.0;
    auto report = [&](const char* stage, double base, double share) {
        // called under the mutex
        ++done;
        if (progress && !progress(stage, base + share * double(done) / n))
            stop.store(true);
    };
    std::vector<GrayImage> kept; // full images, when they are few and small enough to keep
    if (options.autoDetect) {
        StackSummary s;
        s.width = w;
        s.height = h;
        s.scale = summaryScale(w, h);
        const bool keep = double(w) * double(h) * 4.0 * n <= 512.0 * 1024 * 1024;
        if (keep)
            kept.resize(size_t(n));
        std::vector<GrayImage> checked(static_cast<size_t>(n));
        parallelFor(n, options.threads, [&](int i, int) {
            if (stop.load())
                return;
            auto raw = readSameSize(i);
            if (!raw)
                return;
            GrayImage g = linearLuminance(*raw);
            GrayImage small = downscale(g, s.scale);
            std::lock_guard<std::mutex> lock(mutex);
            mergeMax(s.maxFull, g);
            mergeMax(s.maxSmall, small);
            if (isChecked(i, n))
                checked[size_t(i)] = std::move(small);
            if (keep)
                kept[size_t(i)] = std::move(g);
            report("read", 0.0, readShare);
        });
        for (const Status& e : errors)
            if (!e)
                return e;
        if (stop.load())
            return Status::error(ErrorCode::Cancelled, "finding the lights was cancelled");
        for (GrayImage& g : checked)
            if (!g.data.empty())
                s.checked.push_back(std::move(g));
        auto det = detectFromSummary(s);
        if (!det)
            return det.status();
        out.detected = true;
        out.detection = *det;
        out.circle = det->circle;
    }
    out.highlights.assign(size_t(n), Highlight{});
    done = 0;
    const SphereCircle c = out.circle;
    const int x0 = std::max(0, int(std::floor(c.cx - c.radius - 2)));
    const int y0 = std::max(0, int(std::floor(c.cy - c.radius - 2)));
    const int x1 = std::min(w - 1, int(std::ceil(c.cx + c.radius + 2)));
    const int y1 = std::min(h - 1, int(std::ceil(c.cy + c.radius + 2)));
    parallelFor(n, options.threads, [&](int i, int) {
        if (stop.load())
            return;
        Highlight hl;
        if (!kept.empty()) {
            hl = findHighlight(kept[size_t(i)], c, options.highlight);
        } else {
            auto raw = readSameSize(i);
            if (!raw)
                return;
            const GrayImage crop = luminanceWindow(*raw, x0, y0, x1 - x0 + 1, y1 - y0 + 1);
            hl = findHighlight(crop, {c.cx - x0, c.cy - y0, c.radius}, options.highlight);
            hl.x += x0;
            hl.y += y0;
        }
        std::lock_guard<std::mutex> lock(mutex);
        out.highlights[size_t(i)] = std::move(hl);
        report("highlights", readShare, 1.0 - readShare);
    });
    for (const Status& e : errors)
        if (!e)
            return e;
    if (stop.load())
        return Status::error(ErrorCode::Cancelled, "finding the lights was cancelled");
    return out;
}

Result<std::vector<std::string>> listImageFiles(const std::string& folder) {
    static const char* kExt[] = {".png", ".jpg", ".jpeg", ".tif", ".tiff",
                                 ".exr", ".bmp", ".tga",  ".hdr"};
    std::error_code ec;
    std::vector<std::string> files;
    fs::directory_iterator it(folder, ec), end;
    if (ec)
        return Status::error(ErrorCode::BadInput,
                             "cannot read the folder " + folder + ": " + ec.message());
    for (; it != end; it.increment(ec)) {
        if (ec)
            return Status::error(ErrorCode::BadInput,
                                 "cannot read the folder " + folder + ": " + ec.message());
        const fs::path p = it->path();
        const std::string name = p.filename().string();
        if (name.empty() || name[0] == '.' || !it->is_regular_file(ec))
            continue;
        std::string ext = p.extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(),
                       [](unsigned char ch) { return char(std::tolower(ch)); });
        if (std::find(std::begin(kExt), std::end(kExt), ext) != std::end(kExt))
            files.push_back(p.string());
    }
    if (files.empty())
        return Status::error(ErrorCode::BadInput,
                             folder + " holds no image files (png, jpg, tif, exr, ...)");
    std::sort(files.begin(), files.end());
    return files;
}

Status writeSphereLightFile(const std::string& lpPath, const SphereLightsResult& result,
                            double minConfidence, int* written) {
    std::vector<std::string> names;
    std::vector<Eigen::Vector3d> dirs;
    std::error_code ec;
    const fs::path base = fs::absolute(fs::path(lpPath), ec).parent_path().lexically_normal();
    for (size_t i = 0; i < result.paths.size() && i < result.highlights.size(); ++i) {
        const Highlight& hl = result.highlights[i];
        if (!hl.found || hl.confidence < minConfidence)
            continue;
        const fs::path abs = fs::absolute(fs::path(result.paths[i]), ec).lexically_normal();
        fs::path rel = abs.lexically_proximate(base);
        names.push_back(rel.empty() ? abs.generic_string() : rel.generic_string());
        dirs.push_back(hl.direction);
    }
    if (written)
        *written = int(names.size());
    if (names.empty())
        return Status::error(ErrorCode::BadInput,
                             "no image has a usable highlight: nothing to write to " + lpPath);
    return writeLightFile(lpPath, names, dirs);
}

} // namespace relume
