// The codec comparison: RD curve math (fronts, interpolation, BD-rate, matched gain), the frame
// orders of the video peers, the x265 sweep and Relume's own sweeps.
#include "relume/bench_codec.h"

#include "relume/bench_sweeps.h"
#include "relume/light_file.h"
#include "util/serial_progress.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>

namespace fs = std::filesystem;

namespace relume {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Status cancelled() {
    return Status::error(ErrorCode::Cancelled, "benchmark cancelled");
}

// log(bytes) against PSNR as a function: piecewise cubic (Hermite segments with end slopes in
// log-bytes per dB), or one polynomial. Defined on [xs.front(), xs.back()].
struct Interpolant {
    std::vector<double> x, y;   // the front: PSNR, log(bytes)
    std::vector<double> s0, s1; // per segment: slope at its start and at its end
    bool poly = false;
    double centre = 0, scale = 1;
    Eigen::VectorXd c; // polynomial in u = (psnr - centre) / scale, ascending powers

    bool valid() const { return x.size() >= 2; }
    double lo() const { return x.front(); }
    double hi() const { return x.back(); }

    double value(double at) const {
        if (poly) {
            const double u = (at - centre) / scale;
            double v = 0;
            for (int i = int(c.size()) - 1; i >= 0; --i)
                v = v * u + c(i);
            return v;
        }
        const size_t k = segment(at);
        const double h = x[k + 1] - x[k], t = (at - x[k]) / h;
        const double t2 = t * t, t3 = t2 * t;
        return y[k] * (2 * t3 - 3 * t2 + 1) + h * s0[k] * (t3 - 2 * t2 + t) +
               y[k + 1] * (-2 * t3 + 3 * t2) + h * s1[k] * (t3 - t2);
    }

    // The integral of value() over [a, b] (inside [lo, hi]), exact for both forms.
    double integral(double a, double b) const {
        if (poly) {
            auto prim = [&](double at) {
                const double u = (at - centre) / scale;
                double v = 0;
                for (int i = int(c.size()) - 1; i >= 0; --i)
                    v = v * u + c(i) / (i + 1);
                return v * u * scale;
            };
            return prim(b) - prim(a);
        }
        double sum = 0;
        for (size_t k = 0; k + 1 < x.size(); ++k) {
            const double l = std::max(a, x[k]), r = std::min(b, x[k + 1]);
            if (!(r > l))
                continue;
            const double h = x[k + 1] - x[k];
            auto prim = [&](double at) { // antiderivative of the Hermite basis, times h
                const double t = (at - x[k]) / h, t2 = t * t, t3 = t2 * t, t4 = t3 * t;
                return h * (y[k] * (t4 / 2 - t3 + t) + h * s0[k] * (t4 / 4 - 2 * t3 / 3 + t2 / 2) +
                            y[k + 1] * (-t4 / 2 + t3) + h * s1[k] * (t4 / 4 - t3 / 3));
            };
            sum += prim(r) - prim(l);
        }
        return sum;
    }

private:
    size_t segment(double at) const {
        size_t k = size_t(std::upper_bound(x.begin(), x.end(), at) - x.begin());
        k = k == 0 ? 0 : k - 1;
        return std::min(k, x.size() - 2);
    }
};

Interpolant makeInterpolant(const std::vector<RdSample>& points, RdInterp method) {
    Interpolant f;
    for (const RdSample& p : rdFront(points)) {
        f.x.push_back(p.psnr);
        f.y.push_back(std::log(p.bytes));
    }
    const size_t n = f.x.size();
    if (n < 2)
        return f;
    std::vector<double> h(n - 1), d(n - 1);
    for (size_t k = 0; k + 1 < n; ++k) {
        h[k] = f.x[k + 1] - f.x[k];
        d[k] = (f.y[k + 1] - f.y[k]) / h[k];
    }
    if (method == RdInterp::Cubic) {
        f.poly = true;
        f.centre = 0.5 * (f.x.front() + f.x.back());
        f.scale = std::max(0.5 * (f.x.back() - f.x.front()), 1e-9);
        const int deg = int(std::min<size_t>(3, n - 1));
        Eigen::MatrixXd v(int(n), deg + 1);
        Eigen::VectorXd b(static_cast<Eigen::Index>(n));
        for (size_t i = 0; i < n; ++i) {
            const double u = (f.x[i] - f.centre) / f.scale;
            double pw = 1;
            for (int j = 0; j <= deg; ++j, pw *= u)
                v(int(i), j) = pw;
            b(int(i)) = f.y[i];
        }
        f.c = v.colPivHouseholderQr().solve(b);
        return f;
    }
    f.s0.resize(n - 1);
    f.s1.resize(n - 1);
    if (method == RdInterp::Linear || n == 2) {
        for (size_t k = 0; k + 1 < n; ++k)
            f.s0[k] = f.s1[k] = d[k];
        return f;
    }
    // Fritsch-Carlson (as scipy's PchipInterpolator): weighted harmonic mean of the secants
    // inside, a one-sided three-point estimate at the ends, zero at a change of direction.
    std::vector<double> m(n, 0.0);
    auto sign = [](double v) { return (v > 0) - (v < 0); };
    for (size_t k = 1; k + 1 < n; ++k) {
        if (sign(d[k - 1]) * sign(d[k]) <= 0)
            continue;
        const double w1 = 2 * h[k] + h[k - 1], w2 = h[k] + 2 * h[k - 1];
        m[k] = (w1 + w2) / (w1 / d[k - 1] + w2 / d[k]);
    }
    auto endSlope = [&](double h0, double h1, double d0, double d1) {
        double s = ((2 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if (sign(s) != sign(d0))
            s = 0;
        else if (sign(d0) != sign(d1) && std::abs(s) > 3 * std::abs(d0))
            s = 3 * d0;
        return s;
    };
    m[0] = endSlope(h[0], h[1], d[0], d[1]);
    m[n - 1] = endSlope(h[n - 2], h[n - 3], d[n - 2], d[n - 3]);
    for (size_t k = 0; k + 1 < n; ++k) {
        f.s0[k] = m[k];
        f.s1[k] = m[k + 1];
    }
    return f;
}

std::string dB(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.2f dB", v);
    return b;
}

} // namespace

std::vector<RdSample> rdSamples(const std::vector<PeerPoint>& points) {
    std::vector<RdSample> out;
    out.reserve(points.size());
    for (const PeerPoint& p : points)
        out.push_back({p.psnr, double(p.bytes)});
    return out;
}

std::vector<RdSample> rdFront(std::vector<RdSample> points) {
    points.erase(std::remove_if(points.begin(), points.end(),
                                [](const RdSample& p) {
                                    return !std::isfinite(p.psnr) || !std::isfinite(p.bytes) ||
                                           !(p.bytes > 0);
                                }),
                 points.end());
    std::sort(points.begin(), points.end(), [](const RdSample& a, const RdSample& b) {
        return a.psnr != b.psnr ? a.psnr > b.psnr : a.bytes < b.bytes;
    });
    std::vector<RdSample> front;
    double best = std::numeric_limits<double>::infinity();
    for (const RdSample& p : points)
        if (p.bytes < best) {
            front.push_back(p);
            best = p.bytes;
        }
    std::reverse(front.begin(), front.end());
    return front;
}

const char* rdInterpName(RdInterp m) {
    switch (m) {
    case RdInterp::Cubic:
        return "cubic";
    case RdInterp::Linear:
        return "linear";
    default:
        return "pchip";
    }
}

bool logBytesAt(const std::vector<RdSample>& curve, double psnr, RdInterp method, double& out) {
    const Interpolant f = makeInterpolant(curve, method);
    if (!std::isfinite(psnr) || f.x.empty())
        return false;
    if (f.x.size() == 1) { // a single point: only its own PSNR
        if (psnr != f.x[0])
            return false;
        out = f.y[0];
        return true;
    }
    if (psnr < f.lo() || psnr > f.hi())
        return false;
    out = f.value(psnr);
    return true;
}

BdRate bdRate(const std::vector<RdSample>& reference, const std::vector<RdSample>& test,
              RdInterp method) {
    BdRate r;
    const Interpolant a = makeInterpolant(reference, method), b = makeInterpolant(test, method);
    if (!a.valid() || !b.valid()) {
        r.note = std::string(!a.valid() ? "reference" : "test") + " has fewer than 2 points";
        return r;
    }
    r.psnrLo = std::max(a.lo(), b.lo());
    r.psnrHi = std::min(a.hi(), b.hi());
    if (!(r.psnrHi > r.psnrLo)) {
        r.note = "PSNR ranges do not overlap (reference " + dB(a.lo()) + ".." + dB(a.hi()) +
                 ", test " + dB(b.lo()) + ".." + dB(b.hi()) + ")";
        return r;
    }
    const double mean =
        (b.integral(r.psnrLo, r.psnrHi) - a.integral(r.psnrLo, r.psnrHi)) / (r.psnrHi - r.psnrLo);
    r.rate = std::expm1(mean);
    r.ok = std::isfinite(r.rate);
    if (!r.ok)
        r.note = "not finite";
    return r;
}

MatchedGain gainAtPsnr(const std::vector<RdSample>& reference, const RdSample& at,
                       RdInterp method) {
    MatchedGain g;
    g.psnr = at.psnr;
    if (!(at.bytes > 0) || !std::isfinite(at.psnr)) {
        g.note = "no point to match";
        return g;
    }
    double lb = 0;
    if (!logBytesAt(reference, at.psnr, method, lb)) {
        const std::vector<RdSample> f = rdFront(reference);
        g.note = f.empty() ? "reference has no points"
                           : "reference spans " + dB(f.front().psnr) + ".." + dB(f.back().psnr) +
                                 ", not " + dB(at.psnr);
        return g;
    }
    g.found = true;
    g.referenceBytes = std::exp(lb);
    g.gain = g.referenceBytes / at.bytes;
    return g;
}

std::vector<int> nearestNeighbourOrder(const std::vector<Eigen::Vector3d>& dirs) {
    const int n = int(dirs.size());
    std::vector<Eigen::Vector3d> u(dirs.size());
    for (int i = 0; i < n; ++i) {
        const Eigen::Vector3d& d = dirs[size_t(i)];
        u[size_t(i)] = d.norm() > 0 && d.allFinite() ? Eigen::Vector3d(d.normalized())
                                                     : Eigen::Vector3d(0, 0, 1);
    }
    std::vector<int> order;
    if (n == 0)
        return order;
    order.reserve(size_t(n));
    std::vector<char> used(size_t(n), 0);
    int cur = 0; // nearest the zenith: the largest z of the unit vectors
    for (int i = 1; i < n; ++i)
        if (u[size_t(i)].z() > u[size_t(cur)].z())
            cur = i;
    for (;;) {
        order.push_back(cur);
        used[size_t(cur)] = 1;
        if (int(order.size()) == n)
            break;
        int next = -1;
        double best = -2; // the largest cosine: the smallest angle
        for (int j = 0; j < n; ++j) {
            if (used[size_t(j)])
                continue;
            const double c = u[size_t(cur)].dot(u[size_t(j)]);
            if (c > best) {
                best = c;
                next = j;
            }
        }
        cur = next;
    }
    return order;
}

double pathAngle(const std::vector<Eigen::Vector3d>& dirs, const std::vector<int>& order) {
    double sum = 0;
    for (size_t f = 1; f < order.size(); ++f) {
        const Eigen::Vector3d a = dirs[size_t(order[f - 1])].normalized(),
                              b = dirs[size_t(order[f])].normalized();
        sum += std::atan2(a.cross(b).norm(), a.dot(b));
    }
    return sum;
}

uint64_t stackHash(const DataSet& data) {
    uint64_t h = 0xcbf29ce484222325ull; // FNV-1a, 64 bits
    auto mix = [&](const void* p, size_t n) {
        const auto* b = static_cast<const unsigned char*>(p);
        for (size_t i = 0; i < n; ++i)
            h = (h ^ b[i]) * 0x100000001b3ull;
    };
    const int dims[3] = {data.count(), data.stack.width, data.stack.height};
    mix(dims, sizeof dims);
    for (int i = 0; i < data.count(); ++i) {
        const std::vector<uint8_t> img = data.stack.display8(i);
        mix(img.data(), img.size());
        const double d[3] = {data.directions[size_t(i)].x(), data.directions[size_t(i)].y(),
                             data.directions[size_t(i)].z()};
        mix(d, sizeof d);
    }
    return h;
}

std::string X265Variant::name() const {
    return "x265 " + preset + (tune.empty() ? "" : " tune-" + tune) + " " +
           (nearestNeighbour ? "NN-order" : "theta-major");
}

Result<std::vector<PeerPoint>> sweepX265(const DataSet& data, const FfmpegInfo& ffmpeg,
                                         const X265Variant& variant, const std::vector<int>& crfs,
                                         const std::string& workDir, int threads,
                                         const ProgressFn& progress, const std::string& cacheDir) {
    detail::SerialProgress rep(progress);
    VideoOptions o;
    o.encoder = "libx265";
    o.preset = variant.preset;
    o.pixFmt = "gbrp";
    o.tune = variant.tune;
    o.order =
        variant.nearestNeighbour ? nearestNeighbourOrder(data.directions) : videoFrameOrder(data);
    // The cache: one file per stack and protocol (ffmpeg version, preset, tune, order), one line
    // per CRF: "crf bytes psnr seconds".
    std::string cacheFile;
    std::map<int, PeerPoint> cached;
    if (!cacheDir.empty()) {
        uint64_t h = stackHash(data);
        const std::string protocol = ffmpeg.version + "|libx265|gbrp|" + variant.preset + "|" +
                                     variant.tune + "|" + (variant.nearestNeighbour ? "nn" : "th");
        for (unsigned char ch : protocol)
            h = (h ^ ch) * 0x100000001b3ull;
        char name[48];
        std::snprintf(name, sizeof name, "x265_%016llx.txt", (unsigned long long)h);
        cacheFile = (fs::path(cacheDir) / name).string();
        std::ifstream in(cacheFile);
        int crf = 0;
        unsigned long long bytes = 0;
        double psnr = 0, sec = 0;
        while (in >> crf >> bytes >> psnr >> sec) {
            PeerPoint p;
            p.bytes = bytes;
            p.psnr = psnr;
            p.seconds = sec;
            p.ratio = bytes ? double(data.count()) * data.stack.width * data.stack.height * 3 /
                                  double(bytes)
                            : 0;
            cached[crf] = p;
        }
    }
    std::vector<PeerPoint> out;
    for (size_t i = 0; i < crfs.size(); ++i) {
        Result<PeerPoint> p = PeerPoint{};
        if (const auto it = cached.find(crfs[i]); it != cached.end()) {
            p = it->second;
        } else {
            p = videoPeer(data, ffmpeg, o, crfs[i], workDir, threads);
            if (!p)
                return p.status();
            if (!cacheFile.empty()) {
                std::error_code ec;
                fs::create_directories(cacheDir, ec);
                std::ofstream app(cacheFile, std::ios::app);
                char line[128];
                std::snprintf(line, sizeof line, "%d %llu %.17g %.6g\n", crfs[i],
                              (unsigned long long)p->bytes, p->psnr, p->seconds);
                app << line;
            }
        }
        p->peer = variant.name();
        p->setting = "crf " + std::to_string(crfs[i]);
        p->quality = crfs[i];
        out.push_back(*p);
        if (!rep(variant.name(), double(i + 1) / double(crfs.size())))
            return cancelled();
    }
    return out;
}

Result<std::vector<RelumePoint>> sweepRelume(const DataSet& data,
                                             const std::vector<EncodeSettings>& settings,
                                             const std::string& curve, const ProgressFn& progress) {
    detail::SerialProgress rep(progress);
    EncoderSession session(data);
    std::vector<RelumePoint> out;
    char buf[160];
    for (size_t i = 0; i < settings.size(); ++i) {
        EncodeSettings s = settings[i];
        s.evaluate = false; // stackError gives evaluateModel's figure, cheaper
        const auto t0 = std::chrono::steady_clock::now();
        auto r = session.encode(s);
        const double seconds = secondsSince(t0);
        if (!r)
            return r.status();
        auto err = stackError(data, r->model, s.threads);
        if (!err)
            return err.status();
        RelumePoint p;
        p.settings = settings[i];
        p.point.peer = curve;
        if (s.profile == Profile::Rd)
            std::snprintf(buf, sizeof buf, "quality %g; k %d %s", s.quality, s.k,
                          rankModeName(s.rank));
        else
            std::snprintf(buf, sizeof buf, "R_B %.2f R_A %.2f mean %.2f; k %d %s", s.rates.eigen,
                          s.rates.coeff, s.rates.mean, s.k, rankModeName(s.rank));
        p.point.setting = buf;
        p.point.quality = s.profile == Profile::Rd ? s.quality : s.rates.coeff;
        p.point.bytes = r->stats.bundleBytes;
        p.point.ratio = r->stats.ratio;
        p.point.psnr = err->psnr;
        p.point.seconds = seconds;
        p.meanRank = r->stats.meanRank;
        p.rates = r->stats.rates;
        p.pcaReused = r->stats.pcaReused;
        out.push_back(p);
        if (!rep(curve, double(i + 1) / double(settings.size())))
            return cancelled();
    }
    return out;
}

std::vector<EncodeSettings> rdProfileSettings(const EncodeSettings& base,
                                              const std::vector<double>& qualities) {
    std::vector<EncodeSettings> out;
    for (double q : qualities) {
        EncodeSettings s = base;
        s.profile = Profile::Rd;
        s.quality = q;
        out.push_back(s);
    }
    return out;
}

std::vector<EncodeSettings> paperProfileSettings(const EncodeSettings& base,
                                                 const std::vector<double>& scales, int k) {
    std::vector<EncodeSettings> out;
    for (double f : scales) {
        EncodeSettings s = base;
        s.profile = Profile::Paper;
        s.k = k;
        s.rank = RankMode::Fixed;
        s.split = RateSplit::Manual;
        s.rates.eigen = std::clamp(3.0 * f, 0.0, 16.0);
        s.rates.coeff = std::clamp(4.0 * f, 0.0, 16.0);
        s.rates.mean = std::clamp(3.0 * f, 0.0, 16.0);
        out.push_back(s);
    }
    return out;
}

std::vector<EncodeSettings> scaledRateSettings(const EncodeSettings& base,
                                               const std::vector<double>& scales) {
    std::vector<EncodeSettings> out;
    for (double f : scales) {
        EncodeSettings s = base;
        s.rates.eigen = std::clamp(base.rates.eigen * f, 0.0, 16.0);
        s.rates.coeff = std::clamp(base.rates.coeff * f, 0.0, 16.0);
        s.rates.mean = std::clamp(base.rates.mean * f, 0.0, 16.0);
        out.push_back(s);
    }
    return out;
}

uint64_t sourceFileBytes(const DataSet& data) {
    std::error_code ec;
    if (data.source.empty() || !fs::is_regular_file(data.source, ec))
        return 0;
    auto entries = parseLightFile(data.source);
    if (!entries)
        return 0;
    uint64_t sum = 0;
    for (const LightEntry& e : *entries) {
        const auto n = fs::file_size(e.path, ec);
        if (ec)
            return 0;
        sum += uint64_t(n);
    }
    return sum;
}

} // namespace relume
