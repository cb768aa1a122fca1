// The peers of the benchmark: JPEG per image, H.264/H.265 through ffmpeg, per-pixel SH, HSH and
// PTM fits, and the interpolation of a peer's ratio at a given PSNR.
#include "relume/bench_peers.h"

#include "codec/coefficient_codec.h"
#include "relume/color.h"
#include "relume/image_io.h"
#include "relume/light_grid.h"
#include "relume/metrics.h"
#include "relume/parallel.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <numeric>

namespace fs = std::filesystem;

namespace relume {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double inputBytes(const DataSet& d) {
    return double(d.count()) * d.stack.width * d.stack.height * 3;
}

std::string shellQuote(const std::string& s) {
    std::string q = "'";
    for (char c : s) {
        if (c == '\'')
            q += "'\\''";
        else
            q += c;
    }
    return q + "'";
}

std::string runCapture(const std::string& cmd) {
    std::string out;
    FILE* p = popen(cmd.c_str(), "r");
    if (!p)
        return out;
    char buf[4096];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, p)) > 0)
        out.append(buf, n);
    pclose(p);
    return out;
}

std::string firstLine(const std::string& s) {
    const size_t e = s.find('\n');
    return e == std::string::npos ? s : s.substr(0, e);
}

std::string readSmallFile(const std::string& path) {
    std::string s;
    if (FILE* f = std::fopen(path.c_str(), "rb")) {
        char buf[2048];
        const size_t n = std::fread(buf, 1, sizeof buf, f);
        s.assign(buf, n);
        std::fclose(f);
    }
    while (!s.empty() && (s.back() == '\n' || s.back() == ' '))
        s.pop_back();
    return firstLine(s);
}

// Ignores SIGPIPE while alive: a writer to a child that died gets an error, not a signal.
class IgnoreSigpipe {
public:
    IgnoreSigpipe() {
        struct sigaction sa {};
        sa.sa_handler = SIG_IGN;
        sigemptyset(&sa.sa_mask);
        sigaction(SIGPIPE, &sa, &old_);
    }
    ~IgnoreSigpipe() { sigaction(SIGPIPE, &old_, nullptr); }
    IgnoreSigpipe(const IgnoreSigpipe&) = delete;
    IgnoreSigpipe& operator=(const IgnoreSigpipe&) = delete;

private:
    struct sigaction old_ {};
};

} // namespace

std::vector<PeerPoint> paretoFront(std::vector<PeerPoint> points) {
    points.erase(std::remove_if(points.begin(), points.end(),
                                [](const PeerPoint& p) {
                                    return !std::isfinite(p.psnr) || !std::isfinite(p.ratio) ||
                                           !(p.ratio > 0);
                                }),
                 points.end());
    std::sort(points.begin(), points.end(), [](const PeerPoint& a, const PeerPoint& b) {
        return a.psnr != b.psnr ? a.psnr > b.psnr : a.ratio > b.ratio;
    });
    std::vector<PeerPoint> front;
    double best = 0;
    for (const PeerPoint& p : points)
        if (p.ratio > best) {
            front.push_back(p);
            best = p.ratio;
        }
    std::reverse(front.begin(), front.end());
    return front;
}

MatchedRatio ratioAtPsnr(const std::vector<PeerPoint>& points, double psnr) {
    MatchedRatio r;
    const std::vector<PeerPoint> front = paretoFront(points);
    if (front.empty() || !std::isfinite(psnr)) {
        r.note = "no measured points";
        return r;
    }
    r.minPsnr = front.front().psnr;
    r.maxPsnr = front.back().psnr;
    char buf[160];
    if (psnr > r.maxPsnr) {
        std::snprintf(buf, sizeof buf, "not reached: best %.2f dB (%s: %.1f:1) < %.2f dB",
                      r.maxPsnr, front.back().setting.c_str(), front.back().ratio, psnr);
        r.note = buf;
        r.below = front.back();
        return r;
    }
    if (psnr < r.minPsnr) {
        std::snprintf(buf, sizeof buf,
                      "every setting is above: lowest %.2f dB (%s: %.1f:1) > %.2f dB", r.minPsnr,
                      front.front().setting.c_str(), front.front().ratio, psnr);
        r.note = buf;
        r.above = front.front();
        return r;
    }
    for (size_t i = 0; i < front.size(); ++i) {
        if (front[i].psnr == psnr) {
            r.found = true;
            r.ratio = front[i].ratio;
            r.below = r.above = front[i];
            return r;
        }
        if (i + 1 < front.size() && front[i].psnr < psnr && psnr < front[i + 1].psnr) {
            const PeerPoint &a = front[i], &b = front[i + 1];
            const double t = (psnr - a.psnr) / (b.psnr - a.psnr);
            r.found = true;
            r.ratio = std::exp(std::log(a.ratio) + t * (std::log(b.ratio) - std::log(a.ratio)));
            r.below = a;
            r.above = b;
            return r;
        }
    }
    r.note = "no bracketing points";
    return r;
}

Result<BasisFit> fitBasis(const DataSet& data, BasisKind kind, int order, int threads) {
    const int m = data.count(), W = data.stack.width, H = data.stack.height;
    if (m <= 0 || W <= 0 || H <= 0 || data.directions.size() != size_t(m))
        return Status::error(ErrorCode::BadInput, "the data set holds no images or no lights");
    if (kind != BasisKind::Ptm && (order < 1 || order > 12))
        return Status::error(ErrorCode::InvalidArgument, "harmonics order must be 1..12");
    BasisFit fit;
    fit.kind = kind;
    fit.order = kind == BasisKind::Ptm ? 2 : order;
    fit.terms = basisTerms(kind, order);
    fit.width = W;
    fit.height = H;
    const int T = fit.terms;
    fit.basis.resize(size_t(m) * T);
    Eigen::MatrixXd phi(m, T);
    for (int i = 0; i < m; ++i) {
        evaluateBasis(kind, fit.order, data.directions[size_t(i)], &fit.basis[size_t(i) * T]);
        for (int j = 0; j < T; ++j)
            phi(i, j) = fit.basis[size_t(i) * T + j];
    }
    // Ridge-regularised normal equations: stable when the lights do not pin every term down
    // (SH over one hemisphere, or fewer lights than terms).
    Eigen::MatrixXd g = phi.transpose() * phi;
    const double ridge = 1e-6 * std::max(g.trace() / T, 1e-12);
    g.diagonal().array() += ridge;
    const Eigen::MatrixXd P = g.ldlt().solve(phi.transpose()); // T x m
    if (!P.allFinite())
        return Status::error(ErrorCode::Internal, "basis fit is singular");

    const size_t pixels = size_t(W) * H;
    fit.coeff.assign(size_t(3) * T * pixels, 0.0f);
    parallelFor(H, threads, [&](int y, int) {
        std::vector<double> acc(size_t(3) * T * W, 0.0);
        for (int i = 0; i < m; ++i)
            for (int x = 0; x < W; ++x) {
                float ycc[3];
                rgbToYcc(data.stack.linear(i, x, y, 0), data.stack.linear(i, x, y, 1),
                         data.stack.linear(i, x, y, 2), ycc[0], ycc[1], ycc[2]);
                for (int c = 0; c < 3; ++c)
                    for (int j = 0; j < T; ++j)
                        acc[(size_t(c) * T + j) * W + x] += P(j, i) * ycc[c];
            }
        for (int c = 0; c < 3; ++c)
            for (int j = 0; j < T; ++j)
                for (int x = 0; x < W; ++x)
                    fit.coeff[(size_t(c) * T + j) * pixels + size_t(y) * W + x] =
                        float(acc[(size_t(c) * T + j) * W + x]);
    });
    return fit;
}

Result<PeerPoint> codeBasisFit(const DataSet& data, const BasisFit& fit, double rate, int threads) {
    const auto t0 = std::chrono::steady_clock::now();
    const int m = data.count(), T = fit.terms, W = fit.width, H = fit.height;
    if (W != data.stack.width || H != data.stack.height || fit.basis.size() != size_t(m) * T)
        return Status::error(ErrorCode::InvalidArgument, "the fit does not match the data set");
    const size_t pixels = size_t(W) * H;
    std::vector<float> recon;
    uint64_t bytes = 16; // kind, order, size: what a file of this peer would need besides data
    if (rate >= 0) {
        ByteWriter out;
        CoefficientStats st;
        RELUME_TRY(
            encodeCoefficients(fit.coeff, 1, 3 * T, int(pixels), rate, threads, out, &recon, &st));
        bytes += out.size();
    } else {
        recon = fit.coeff;
        bytes += fit.coeff.size() * sizeof(float);
    }
    if (recon.size() != fit.coeff.size())
        return Status::error(ErrorCode::Internal, "coefficient coder returned no reconstruction");
    std::vector<double> sse(static_cast<size_t>(m), 0.0);
    const bool srgb = data.stack.transfer == Transfer::SRGB;
    parallelFor(m, threads, [&](int i, int) {
        const std::vector<uint8_t> ref = data.stack.display8(i);
        const double* b = &fit.basis[size_t(i) * T];
        double s = 0;
        for (size_t p = 0; p < pixels; ++p) {
            float ycc[3];
            for (int c = 0; c < 3; ++c) {
                double v = 0;
                for (int j = 0; j < T; ++j)
                    v += b[j] * recon[(size_t(c) * T + j) * pixels + p];
                ycc[c] = float(v);
            }
            float rgb[3];
            yccToRgb(ycc[0], ycc[1], ycc[2], rgb[0], rgb[1], rgb[2]);
            for (int c = 0; c < 3; ++c) {
                const double d = double(ref[p * 3 + c]) -
                                 double(srgb ? linearToSrgb8(rgb[c]) : linearTo8(rgb[c]));
                s += d * d;
            }
        }
        sse[size_t(i)] = s;
    });
    PeerPoint pt;
    pt.peer = basisName(fit.kind);
    char buf[96];
    if (fit.kind == BasisKind::Ptm)
        std::snprintf(buf, sizeof buf, rate >= 0 ? "6 terms at %.2g bits" : "6 terms as float",
                      rate);
    else
        std::snprintf(buf, sizeof buf,
                      rate >= 0 ? "order %d (%d terms) at %.2g bits"
                                : "order %d (%d terms) as float",
                      fit.order, T, rate);
    pt.setting = buf;
    pt.quality = rate;
    pt.bytes = bytes;
    pt.ratio = inputBytes(data) / double(bytes);
    pt.psnr = psnrFromMse(std::accumulate(sse.begin(), sse.end(), 0.0) / (double(pixels) * 3 * m));
    pt.seconds = secondsSince(t0);
    return pt;
}

Result<PeerPoint> jpegPeer(const DataSet& data, int quality, const std::string& workDir,
                           int threads) {
    const auto t0 = std::chrono::steady_clock::now();
    const int m = data.count(), W = data.stack.width, H = data.stack.height;
    std::error_code ec;
    fs::create_directories(workDir, ec);
    if (ec)
        return Status::error(ErrorCode::IoError,
                             workDir + ": cannot create folder: " + ec.message());
    const int slots = resolveThreads(threads);
    std::vector<uint64_t> bytes(static_cast<size_t>(m), 0);
    std::vector<double> sse(static_cast<size_t>(m), 0.0);
    std::vector<Status> status(static_cast<size_t>(m));
    parallelFor(m, slots, [&](int i, int slot) {
        const std::string path =
            (fs::path(workDir) / ("peer_jpeg_" + std::to_string(slot) + ".jpg")).string();
        RawImage raw;
        raw.info = {W, H, 3, SampleFormat::UInt8};
        raw.u8 = data.stack.display8(i);
        WriteOptions opt;
        opt.quality = std::clamp(quality, 1, 100);
        Status s = writeImage(path, raw, opt);
        if (!s) {
            status[size_t(i)] = s;
            return;
        }
        std::error_code e;
        bytes[size_t(i)] = uint64_t(fs::file_size(path, e));
        auto back = readImage(path);
        if (!back || back->info.width != W || back->info.height != H ||
            back->info.format != SampleFormat::UInt8 || back->info.channels < 3) {
            status[size_t(i)] = Status::error(ErrorCode::Internal,
                                              "JPEG written to " + path + " does not read back");
            return;
        }
        const int ch = back->info.channels;
        double e2 = 0;
        for (size_t p = 0; p < size_t(W) * H; ++p)
            for (int c = 0; c < 3; ++c) {
                const double d = double(raw.u8[p * 3 + c]) - double(back->u8[p * ch + c]);
                e2 += d * d;
            }
        sse[size_t(i)] = e2;
    });
    for (int s = 0; s < slots; ++s)
        fs::remove(fs::path(workDir) / ("peer_jpeg_" + std::to_string(s) + ".jpg"), ec);
    for (const Status& s : status)
        if (!s)
            return s;
    PeerPoint pt;
    pt.peer = "JPEG";
    pt.setting = "q " + std::to_string(quality);
    pt.quality = quality;
    pt.bytes = std::accumulate(bytes.begin(), bytes.end(), uint64_t(0));
    pt.ratio = pt.bytes ? inputBytes(data) / double(pt.bytes) : 0;
    pt.psnr = psnrFromMse(std::accumulate(sse.begin(), sse.end(), 0.0) / (double(W) * H * 3 * m));
    pt.seconds = secondsSince(t0);
    return pt;
}

FfmpegInfo probeFfmpeg() {
    FfmpegInfo info;
    std::string path = runCapture("command -v ffmpeg 2>/dev/null");
    path = firstLine(path);
    if (path.empty())
        return info;
    info.found = true;
    info.path = path;
    // One start of ffmpeg (it loads many libraries): the banner's first line is the version.
    const std::string enc = runCapture(shellQuote(path) + " -encoders 2>&1");
    info.version = firstLine(enc);
    if (const size_t cut = info.version.find(" Copyright"); cut != std::string::npos)
        info.version.resize(cut);
    info.x264 = enc.find(" libx264 ") != std::string::npos;
    info.x265 = enc.find(" libx265 ") != std::string::npos;
    return info;
}

std::vector<int> videoFrameOrder(const DataSet& data) {
    std::vector<int> order;
    const LightGrid& g = data.grid;
    if (g.isGrid && g.sampleAt.size() == size_t(data.count())) {
        for (int t = 0; t < g.p(); ++t)
            for (int p = 0; p < g.q(); ++p)
                order.push_back(g.sampleAt[size_t(t) * g.q() + p]);
        return order;
    }
    std::vector<std::array<double, 2>> ang(static_cast<size_t>(data.count()));
    for (int i = 0; i < data.count(); ++i) {
        directionToAngles(data.directions[size_t(i)], ang[size_t(i)][0], ang[size_t(i)][1]);
        order.push_back(i);
    }
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return ang[size_t(a)] < ang[size_t(b)]; });
    return order;
}

Result<PeerPoint> videoPeer(const DataSet& data, const FfmpegInfo& ff, const std::string& encoder,
                            int crf, const std::string& workDir, int threads) {
    VideoOptions o;
    o.encoder = encoder;
    return videoPeer(data, ff, o, crf, workDir, threads);
}

Result<PeerPoint> videoPeer(const DataSet& data, const FfmpegInfo& ff, const VideoOptions& vo,
                            int crf, const std::string& workDir, int threads) {
    const std::string& encoder = vo.encoder;
    if (!ff.found)
        return Status::error(ErrorCode::Unsupported, "ffmpeg is not installed");
    const bool h265 = encoder == "libx265";
    if (!h265 && encoder != "libx264")
        return Status::error(ErrorCode::InvalidArgument,
                             "video encoder must be libx264 or libx265");
    if ((h265 && !ff.x265) || (!h265 && !ff.x264))
        return Status::error(ErrorCode::Unsupported, "ffmpeg has no " + encoder + " encoder");
    const auto t0 = std::chrono::steady_clock::now();
    const int W = data.stack.width, H = data.stack.height, m = data.count();
    std::error_code ec;
    fs::create_directories(workDir, ec);
    const std::string stream = (fs::path(workDir) / ("peer_" + encoder + "_" + std::to_string(crf) +
                                                     (h265 ? ".hevc" : ".h264")))
                                   .string();
    const std::string log = (fs::path(workDir) / "peer_ffmpeg.log").string();
    const std::string size = std::to_string(W) + "x" + std::to_string(H);
    const std::string ffq = shellQuote(ff.path);
    const std::string sws = " -sws_flags accurate_rnd+full_chroma_int";
    const std::string t = std::to_string(resolveThreads(threads));
    const std::vector<int> order = vo.order.empty() ? videoFrameOrder(data) : vo.order;
    {
        std::vector<char> seen(size_t(m), 0);
        bool perm = order.size() == size_t(m);
        for (int i : order) {
            perm = perm && i >= 0 && i < m && !seen[size_t(i)];
            if (perm)
                seen[size_t(i)] = 1;
        }
        if (!perm)
            return Status::error(ErrorCode::InvalidArgument,
                                 "video frame order is not a permutation of the images");
    }
    auto safe = [](const std::string& v) {
        return !v.empty() && std::all_of(v.begin(), v.end(), [](char ch) {
            return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_';
        });
    };
    if (!safe(vo.preset) || !safe(vo.pixFmt) || (!vo.tune.empty() && !safe(vo.tune)))
        return Status::error(ErrorCode::InvalidArgument, "bad video preset or pixel format");
    if (vo.pixFmt == "gbrp" && !h265)
        return Status::error(ErrorCode::InvalidArgument, "gbrp needs libx265");
    IgnoreSigpipe guard;

    std::string enc = ffq + " -hide_banner -loglevel error -y -f rawvideo -pix_fmt rgb24 -s " +
                      size + " -r 25 -i -" + sws + " -c:v " + encoder + " -preset " + vo.preset +
                      (vo.tune.empty() ? std::string() : " -tune " + vo.tune) + " -crf " +
                      std::to_string(crf) + " -pix_fmt " + vo.pixFmt + " -threads " + t +
                      (h265 ? " -x265-params log-level=error:pools=" + t : std::string()) +
                      (h265 ? " -f hevc " : " -f h264 ") + shellQuote(stream) + " 2>" +
                      shellQuote(log);
    FILE* in = popen(enc.c_str(), "w");
    if (!in)
        return Status::error(ErrorCode::IoError, "cannot start ffmpeg");
    bool writeFailed = false;
    for (int f = 0; f < m && !writeFailed; ++f) {
        const std::vector<uint8_t> frame = data.stack.display8(order[size_t(f)]);
        writeFailed = std::fwrite(frame.data(), 1, frame.size(), in) != frame.size();
    }
    const int rc = pclose(in);
    if (writeFailed || rc != 0) {
        fs::remove(stream, ec);
        return Status::error(ErrorCode::IoError,
                             "ffmpeg " + encoder + " failed: " + readSmallFile(log));
    }
    PeerPoint pt;
    pt.peer = h265 ? "H.265" : "H.264";
    pt.setting = "crf " + std::to_string(crf);
    if (vo.preset != "medium" || vo.pixFmt != "yuv444p" || !vo.tune.empty())
        pt.setting += " " + vo.preset + " " + vo.pixFmt;
    if (!vo.tune.empty())
        pt.setting += " tune " + vo.tune;
    pt.quality = crf;
    pt.bytes = uint64_t(fs::file_size(stream, ec));

    const std::string dec = ffq + " -hide_banner -loglevel error -i " + shellQuote(stream) + sws +
                            " -f rawvideo -pix_fmt rgb24 - 2>" + shellQuote(log);
    FILE* out = popen(dec.c_str(), "r");
    if (!out)
        return Status::error(ErrorCode::IoError, "cannot start ffmpeg to decode");
    std::vector<uint8_t> frame(size_t(W) * H * 3);
    double sse = 0;
    int frames = 0;
    while (frames < m && std::fread(frame.data(), 1, frame.size(), out) == frame.size()) {
        const std::vector<uint8_t> ref = data.stack.display8(order[size_t(frames)]);
        for (size_t v = 0; v < frame.size(); ++v) {
            const double d = double(ref[v]) - double(frame[v]);
            sse += d * d;
        }
        ++frames;
    }
    // Drain anything left so that ffmpeg can exit.
    while (std::fread(frame.data(), 1, frame.size(), out) > 0) {
    }
    const int rc2 = pclose(out);
    fs::remove(stream, ec);
    if (rc2 != 0 || frames != m)
        return Status::error(ErrorCode::IoError, "ffmpeg decoded " + std::to_string(frames) +
                                                     " of " + std::to_string(m) +
                                                     " frames: " + readSmallFile(log));
    fs::remove(log, ec);
    pt.ratio = pt.bytes ? inputBytes(data) / double(pt.bytes) : 0;
    pt.psnr = psnrFromMse(sse / (double(W) * H * 3 * m));
    pt.seconds = secondsSince(t0);
    return pt;
}

} // namespace relume
