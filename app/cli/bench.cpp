// relume-cli bench [INPUT...] [--quick] -o DIR: the experiments of the method on one data set (the
// built-in sample scene unless INPUT is given), written as DIR/report.md, DIR/*.csv,
// DIR/bench.json and DIR/*.png. The sweeps themselves live in relume_bench (app/bench).
#include "bench.h"
#include "bench_studio_open.h"

#include "args.h"
#include "bench_large.h"
#include "json.h"

#include "relume/bench_codec.h"
#include "relume/bench_frame.h"
#include "relume/bench_peers.h"
#include "relume/bench_plot.h"
#include "relume/bench_sweeps.h"
#include "relume/bench_table.h"
#include "relume/bundle.h"
#include "relume/color.h"
#include "relume/encoder.h"
#include "relume/file_util.h"
#include "relume/heldout.h"
#include "relume/image_io.h"
#include "relume/light_file.h"
#include "relume/parallel.h"
#include "relume/sample_scene.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace relume::cli {

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string fmt(const char* f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v);
    return buf;
}
std::string num(double v, int d) {
    return fixed(v, d);
}
std::string integer(uint64_t v) {
    return std::to_string(v);
}

// What to run. --quick: a small stack and short sweeps (the CI test); otherwise the paper's
// setting (512 x 512, 30 x 40 lights) and denser sweeps.
struct Plan {
    bool quick = false;
    SampleSceneOptions sample;
    int kMax = 20;
    std::vector<double> ratesEigen, ratesCoeff;
    std::vector<int> rdK;
    std::vector<double> rdRb, rdRa;
    std::vector<int> rdAdaptiveK; // caps of the adaptive-rank grid
    std::vector<std::pair<PcaSolver, std::vector<int>>> solvers;
    std::vector<int> jpegQ, crf;
    std::vector<int> hshOrders, shOrders;
    std::vector<double> basisRates;
    std::vector<int> relightLights{1, 4, 16};
    std::vector<int> frameSizes{512, 2048};
    std::vector<int> frameLights{1, 8};
    SampleSceneOptions goalSample; // the 512^2 set of the goals when the main set is smaller
    int largeSize = 0;             // --large-size: section "large"'s side (0: 4096, 1024 quick)
    int runs = 5;
    // Section 7: Relume's curves and x265's.
    std::vector<double> rdQualities; // Rd profile: nominal PSNR (dB)
    std::vector<double> paperScales; // paper profile: times R_B / R_A / mean = 3 / 4 / 3
    std::vector<int> x265Crf;
    // x265 variants: every preset x tune ("": none) x frame order (NN path, theta-major).
    std::vector<std::string> x265Presets, x265Tunes;
    std::vector<X265Variant> x265Variants() const {
        std::vector<X265Variant> v;
        for (const std::string& p : x265Presets)
            for (const std::string& t : x265Tunes)
                for (bool nn : {true, false})
                    v.push_back({p, nn, t});
        return v;
    }
};

Plan makePlan(bool quick) {
    Plan p;
    p.quick = quick;
    if (quick) {
        p.sample = {128, 128, 8, 12};
        p.ratesEigen = {0.1, 0.5, 1, 2, 3, 4, 5};
        p.ratesCoeff = {0.1, 0.5, 1, 2, 3, 4, 5, 6};
        p.rdK = {3, 6, 9, 12};
        p.rdRb = {1, 2, 4};
        p.rdRa = {2, 5};
        p.rdAdaptiveK = {9};
        p.solvers = {{PcaSolver::Exact, {1, 4, 9, 16}},
                     {PcaSolver::Gram, {1, 4, 9, 16}},
                     {PcaSolver::Randomized, {1, 4, 9, 16}}};
        p.jpegQ = {5, 10, 20, 30, 50, 70, 85, 95};
        p.crf = {12, 22, 32, 42};
        p.hshOrders = {2, 3, 4};
        p.shOrders = {3, 4};
        p.basisRates = {2, 4, 6, 8};
        p.goalSample = {512, 512, 4, 6};
        p.runs = 3;
        p.rdQualities = {32, 38, 44};
        p.paperScales = {0.5, 1, 2};
        p.x265Crf = {12, 24, 36};
        p.x265Presets = {"slow"};
        p.x265Tunes = {""};
    } else {
        p.sample = {512, 512, 30, 40};
        p.ratesEigen = {0.1, 0.5, 1, 2, 3, 4, 5};
        p.ratesCoeff = {0.1, 0.5, 1, 2, 3, 4, 5, 6};
        p.rdK = {4, 9, 16};
        p.rdRb = {1, 2, 3};
        p.rdRa = {2, 4};
        p.rdAdaptiveK = {9};
        p.solvers = {{PcaSolver::Randomized, {1, 3, 6, 9, 12, 16, 20}},
                     {PcaSolver::Gram, {3, 9, 16}},
                     {PcaSolver::Exact, {9}}};
        p.jpegQ = {5, 10, 20, 30, 50, 70, 85, 95};
        p.crf = {12, 20, 28, 36, 44};
        p.hshOrders = {3, 4, 5};
        p.shOrders = {4, 5};
        p.basisRates = {3, 5, 8};
        p.goalSample = p.sample;
        p.runs = 7;
        p.rdQualities = {22, 26, 30, 34, 38, 42, 46, 50};
        p.paperScales = {0.5, 0.75, 1, 1.5, 2, 2.5};
        p.x265Crf = {6, 10, 14, 18, 22, 26, 30, 34, 38, 42};
        p.x265Presets = {"slow"};
        p.x265Tunes = {"", "psnr"};
    }
    return p;
}

struct FrameRow {
    int size = 0, lights = 0;
    double seconds = 0, stream = 0;
    size_t bytes = 0;
};

// Section 7's figures, also the row of the several-inputs summary.
struct CodecSummary {
    bool ran = false;
    std::string dataLabel;
    int images = 0, width = 0, height = 0;
    bool rdHonoursQuality = true;
    std::string defaultCurve, defaultSetting, strongest;
    std::vector<std::string> variants;
    uint64_t defaultBytes = 0, sourceBytes = 0;
    double defaultPsnr = 0, defaultRatio = 0;
    double nnPathDegrees = 0, thetaPathDegrees = 0;
    struct Cmp {
        bool bdOk = false, matched = false;
        double bdPchip = NAN, bdCubic = NAN, bdLinear = NAN, psnrLo = NAN, psnrHi = NAN;
        double refRatio = NAN, gain = NAN;
        std::string note;
    };
    Cmp vsX265, paperVsX265, vsPaper;
};

Json cmpJson(const CodecSummary::Cmp& x) {
    return {{"bd_rate_ok", x.bdOk},
            {"bd_rate_pchip", x.bdOk ? x.bdPchip : 0.0},
            {"bd_rate_cubic", std::isfinite(x.bdCubic) ? x.bdCubic : 0.0},
            {"bd_rate_linear", std::isfinite(x.bdLinear) ? x.bdLinear : 0.0},
            {"psnr_lo", x.bdOk ? x.psnrLo : 0.0},
            {"psnr_hi", x.bdOk ? x.psnrHi : 0.0},
            {"matched", x.matched},
            {"reference_ratio_at_psnr", x.matched ? x.refRatio : 0.0},
            {"ratio_gain", x.matched ? x.gain : 0.0},
            {"note", x.note}};
}

// "profile rd, quality 38, k 9 adaptive" / "profile paper, k 9 fixed, R_B 3, R_A 4, mean 3".
std::string settingsText(const EncodeSettings& s) {
    char buf[160];
    if (s.profile == Profile::Rd)
        std::snprintf(buf, sizeof buf, "profile rd, quality %g, k %d %s", s.quality, s.k,
                      rankModeName(s.rank));
    else
        std::snprintf(buf, sizeof buf, "profile paper, k %d %s, R_B %g, R_A %g, mean %g", s.k,
                      rankModeName(s.rank), s.rates.eigen, s.rates.coeff, s.rates.mean);
    return buf;
}

std::string joinWords(const std::vector<std::string>& v) {
    std::string s;
    for (const std::string& x : v)
        s += (s.empty() ? "" : ", ") + (x.empty() ? std::string("none") : x);
    return s;
}

std::string joinNumbers(const std::vector<double>& v) {
    std::string s;
    for (double x : v) {
        char buf[32];
        std::snprintf(buf, sizeof buf, "%g", x);
        s += (s.empty() ? "" : ", ") + std::string(buf);
    }
    return s;
}

struct Context {
    Plan plan;
    std::string outDir, tmpDir;
    int threads = 0;
    DataSet data;
    std::unique_ptr<SampleScene> scene; // ground truth at any light (sample scene only)
    std::string dataLabel;
    double prepareSeconds = 0;
    EncodeSettings defaults; // the encoder's defaults (profile Rd)
    EncodeSettings paper;    // the published method (profile Paper): sections 1-4 sweep its rates
    EncodeResult relume;     // the method's suggested setting on the data set
    double relumeSeconds = 0;
    std::string relumeBundle;
    std::optional<Model> inputModel; // INPUT was a bundle (section frame_rate only)
    FfmpegInfo ffmpeg;

    std::vector<BenchTable> tables;
    std::vector<std::string> plots;
    std::string report; // Markdown body
    struct Goal {
        std::string name, measured, limit, ratio;
        bool met = false;
        std::string note;
    };
    std::vector<Goal> goals;
    std::map<std::string, double> seconds; // per section
    std::vector<PeerPoint> relumeGrid;     // section 3's settings, for section 5
    std::vector<FrameRow> frameRows;       // section 6's rows, for the goals
    std::vector<FrameTimes> frameTimes;    // section 6's 512^2 synthetic stored-domain frames
    CodecSummary codec;                    // section 7
    std::string x265Cache;                 // --x265-cache DIR

    void section(const std::string& title) {
        report += "\n## " + title + "\n\n";
        std::fprintf(stderr, "bench: %s\n", title.c_str());
    }
    void text(const std::string& t) { report += t + "\n"; }
    void table(const BenchTable& t, const std::string& caption = {}) {
        tables.push_back(t);
        if (!caption.empty())
            report += caption + "\n\n";
        report += t.markdown() + "\n(`" + t.name + ".csv`)\n\n";
    }
    Status plot(const std::string& file, const PlotSpec& spec) {
#ifdef RELUME_BENCH_PLOTS
        RELUME_TRY(writePlotPng((fs::path(outDir) / file).string(), spec));
        plots.push_back(file);
        report += "![" + spec.title + "](" + file + ")\n\n";
#else
        if (!plotsSkipped)
            std::fprintf(stderr,
                         "bench: no PNG figures (%s and the rest): relume-cli was built "
                         "without Qt (RELUME_BUILD_UI=OFF)\n",
                         file.c_str());
        plotsSkipped = true;
        (void)spec;
#endif
        return Status::ok();
    }
    bool plotsSkipped = false;
    double inputBytes() const {
        return double(data.count()) * data.stack.width * data.stack.height * 3;
    }
};

// --- 1. PSNR against k ------------------------------------------------------------------------
Status runComponents(Context& c) {
    c.section("1. PSNR against k, before quantisation (mixed vs separated channels)");
    const int kMax = std::min(c.plan.kMax, c.data.count());
    auto mixed = sweepComponents(c.data, ColorMode::Mixed, kMax, c.defaults.pca, c.threads);
    if (!mixed)
        return mixed.status();
    auto sep = sweepComponents(c.data, ColorMode::Separated, kMax, c.defaults.pca, c.threads);
    if (!sep)
        return sep.status();
    BenchTable t{"psnr_vs_k",
                 {"k", "mixed_psnr_db", "mixed_mse8", "mixed_mse_linear", "separated_psnr_db",
                  "separated_mse8", "separated_mse_linear", "mixed_coeffs_per_block",
                  "separated_coeffs_per_block"},
                 {}};
    PlotSeries a, b;
    for (size_t i = 0; i < mixed->size() && i < sep->size(); ++i) {
        const ComponentRow &x = (*mixed)[i], &y = (*sep)[i];
        t.add({std::to_string(x.k), num(x.psnr, 2), num(x.mse8, 3), fmt("%.3e", x.mseLinear),
               num(y.psnr, 2), num(y.mse8, 3), fmt("%.3e", y.mseLinear), std::to_string(x.k),
               std::to_string(3 * y.k)});
        a.x.push_back(x.k);
        a.y.push_back(x.psnr);
        b.x.push_back(y.k);
        b.y.push_back(y.psnr);
    }
    c.table(t, "PSNR over the stack (8-bit, as `decode` writes it) of the unquantised rank-k "
               "model; MSE in 8-bit units and in linear YCrCb ([0,1]) units. Separated keeps k "
               "components per channel, i.e. 3k coefficients per block and sample.");
    PlotSpec s;
    s.title = "PSNR against k (unquantised PCA)";
    s.xLabel = "k (components per block; separated: per channel)";
    s.yLabel = "PSNR (dB)";
    a.name = "mixed channels (k coefficients)";
    b.name = "separated channels (3k coefficients)";
    s.series = {a, b};
    return c.plot("psnr_vs_k.png", s);
}

// --- 2. error against R_B and R_A ------------------------------------------------------------
Status runStageRates(Context& c) {
    c.section("2. Error against R_B (eigenimages) and R_A (coefficients), other stage exact");
    auto exact = unquantizedModel(c.data, c.paper);
    if (!exact)
        return exact.status();
    auto eig = sweepEigenRate(c.data, *exact, c.plan.ratesEigen, c.threads);
    if (!eig)
        return eig.status();
    auto coe = sweepCoeffRate(c.data, *exact, c.plan.ratesCoeff, c.threads);
    if (!coe)
        return coe.status();
    auto rowsOf = [](const std::string& name, const std::vector<StageRow>& rows,
                     const std::string& what) {
        BenchTable t{
            name, {what, "stage_bytes", "stage_mse", "stage_psnr_db_peak1", "stack_psnr_db"}, {}};
        for (const StageRow& r : rows)
            t.add({num(r.rate, 2), integer(r.bytes), fmt("%.3e", r.stageMse), num(r.stagePsnr, 2),
                   num(r.psnr, 2)});
        return t;
    };
    const int k = exact->k;
    c.table(
        rowsOf("psnr_vs_rb", *eig, "rate_eigen_bits"),
        "k = " + std::to_string(k) +
            ", mean and coefficients unquantised. Stage MSE per "
            "eigenimage-plane pixel; stage PSNR with peak 1 (entries of B mostly lie in [-1, 1]).");
    c.table(rowsOf("psnr_vs_ra", *coe, "rate_coeff_bits"),
            "k = " + std::to_string(k) +
                ", mean and eigenimages unquantised. Stage MSE per "
                "coefficient.");
    for (int which = 0; which < 2; ++which) {
        const auto& rows = which == 0 ? *eig : *coe;
        PlotSeries stack, stage;
        for (const StageRow& r : rows) {
            stack.x.push_back(r.rate);
            stack.y.push_back(r.psnr);
            stage.x.push_back(r.rate);
            stage.y.push_back(r.stagePsnr);
        }
        PlotSpec s;
        s.title = which == 0 ? "PSNR against the eigenimage rate R_B (coefficients exact)"
                             : "PSNR against the coefficient rate R_A (eigenimages exact)";
        s.xLabel = which == 0 ? "R_B (bits per eigenimage pixel)" : "R_A (bits per coefficient)";
        s.yLabel = "PSNR (dB)";
        stack.name = "stack PSNR (8-bit images)";
        stage.name = which == 0 ? "eigenimage PSNR (peak 1)" : "coefficient PSNR (peak 1)";
        s.series = {stack, stage};
        RELUME_TRY(c.plot(which == 0 ? "psnr_vs_rb.png" : "psnr_vs_ra.png", s));
    }
    return Status::ok();
}

// --- 3. rate-distortion -----------------------------------------------------------------------
Status runRateDistortion(Context& c) {
    c.section("3. Rate-distortion of the whole codec over (k, R_B, R_A)");
    std::vector<RdRow> rows;
    EncodeSettings fixedRank = c.paper;
    fixedRank.rank = RankMode::Fixed;
    auto fixedRows = sweepRateDistortion(c.data, c.plan.rdK, c.plan.rdRb, c.plan.rdRa, fixedRank);
    if (!fixedRows)
        return fixedRows.status();
    rows = *fixedRows;
    EncodeSettings adaptiveRank = c.paper;
    adaptiveRank.rank = RankMode::Adaptive;
    auto adaptiveRows =
        sweepRateDistortion(c.data, c.plan.rdAdaptiveK, c.plan.rdRb, c.plan.rdRa, adaptiveRank);
    if (!adaptiveRows)
        return adaptiveRows.status();
    rows.insert(rows.end(), adaptiveRows->begin(), adaptiveRows->end());

    BenchTable t{"rate_distortion",
                 {"k", "rank", "rate_eigen", "rate_coeff", "rate_mean", "mean_rank", "bundle_bytes",
                  "ratio", "psnr_db", "encode_seconds", "on_front"},
                 {}};
    c.relumeGrid.clear();
    for (const RdRow& r : rows) {
        PeerPoint p;
        p.peer = "Relume";
        p.setting = std::string(rankModeName(r.rank)) + " k " + std::to_string(r.k) + " R_B " +
                    num(r.rates.eigen, 1) + " R_A " + num(r.rates.coeff, 1);
        p.bytes = r.bytes;
        p.ratio = r.ratio;
        p.psnr = r.psnr;
        c.relumeGrid.push_back(p);
    }
    const std::vector<PeerPoint> front = paretoFront(c.relumeGrid);
    auto onFront = [&](const PeerPoint& p) {
        for (const auto& f : front)
            if (f.setting == p.setting)
                return true;
        return false;
    };
    for (size_t i = 0; i < rows.size(); ++i) {
        const RdRow& r = rows[i];
        t.add({std::to_string(r.k), rankModeName(r.rank), num(r.rates.eigen, 2),
               num(r.rates.coeff, 2), num(r.rates.mean, 2), num(r.meanRank, 2), integer(r.bytes),
               num(r.ratio, 1), num(r.psnr, 2), secondsText(r.seconds),
               onFront(c.relumeGrid[i]) ? "yes" : ""});
    }
    c.table(t, "Each row is the encoder's own bundle for the setting (one `EncoderSession` per "
               "k: the PCA runs once, the rates vary); PSNR of the decoded bundle over the stack. "
               "`fixed`: k components in every block at exactly the rates given (the paper); "
               "`adaptive`: k is a cap, each block keeps the rank that pays for itself, and the "
               "rates given are a budget the balanced split shares between the mean, the "
               "eigenimages and the coefficients (the encoder's default). `on_front`: "
               "no other row has a higher ratio at a higher PSNR.");
    PlotSpec s;
    s.title = "Rate-distortion of Relume over (k, R_B, R_A)";
    s.xLabel = "PSNR (dB)";
    s.yLabel = "compression ratio (8-bit input : bundle)";
    s.logY = true;
    int group = 0;
    for (RankMode mode : {RankMode::Fixed, RankMode::Adaptive}) {
        const auto& ks = mode == RankMode::Fixed ? c.plan.rdK : c.plan.rdAdaptiveK;
        for (int k : ks) {
            for (size_t ai = 0; ai < c.plan.rdRa.size(); ++ai) {
                const double ra = c.plan.rdRa[ai];
                PlotSeries se;
                se.paletteIndex = group; // colour: k and rank mode; marker: R_A
                se.marker = int(ai);
                se.name = std::string(rankModeName(mode)) + " k " + std::to_string(k) + ", R_A " +
                          num(ra, 0) + " (R_B " + num(c.plan.rdRb.front(), 0) + ".." +
                          num(c.plan.rdRb.back(), 0) + ")";
                for (const RdRow& r : rows)
                    if (r.rank == mode && r.k == k && r.rates.coeff == ra) {
                        se.x.push_back(r.psnr);
                        se.y.push_back(r.ratio);
                    }
                s.series.push_back(se);
            }
            ++group;
        }
    }
    return c.plot("rd_relume.png", s);
}

// --- 5. peers ---------------------------------------------------------------------------------
Status runPeers(Context& c) {
    c.section("5. Peers at matched PSNR");
    std::vector<PeerPoint> points;
    std::vector<std::string> notes;
    const std::string work = (fs::path(c.tmpDir) / "peers").string();
    for (int q : c.plan.jpegQ) {
        auto p = jpegPeer(c.data, q, work, c.threads);
        if (!p)
            return p.status();
        points.push_back(*p);
    }
    for (const char* enc : {"libx264", "libx265"}) {
        const bool have = std::string(enc) == "libx264" ? c.ffmpeg.x264 : c.ffmpeg.x265;
        const std::string name = std::string(enc) == "libx264" ? "H.264" : "H.265";
        if (!c.ffmpeg.found || !have) {
            notes.push_back(name + ": " +
                            (c.ffmpeg.found ? "ffmpeg has no " + std::string(enc) + " encoder"
                                            : std::string("ffmpeg is not installed")) +
                            " (install Debian's ffmpeg package); row skipped.");
            continue;
        }
        for (int crf : c.plan.crf) {
            auto p = videoPeer(c.data, c.ffmpeg, enc, crf, work, c.threads);
            if (!p) {
                notes.push_back(name + " crf " + std::to_string(crf) + ": " + p.status().message());
                continue;
            }
            points.push_back(*p);
        }
    }
    auto basisPeer = [&](BasisKind kind, int order) -> Status {
        auto fit = fitBasis(c.data, kind, order, c.threads);
        if (!fit)
            return fit.status();
        for (double r : c.plan.basisRates) {
            auto p = codeBasisFit(c.data, *fit, r, c.threads);
            if (!p)
                return p.status();
            points.push_back(*p);
        }
        auto f = codeBasisFit(c.data, *fit, -1, c.threads); // the fit's own ceiling
        if (!f)
            return f.status();
        points.push_back(*f);
        return Status::ok();
    };
    for (int o : c.plan.hshOrders)
        RELUME_TRY(basisPeer(BasisKind::HemisphericalHarmonics, o));
    for (int o : c.plan.shOrders)
        RELUME_TRY(basisPeer(BasisKind::SphericalHarmonics, o));
    RELUME_TRY(basisPeer(BasisKind::Ptm, 2));

    BenchTable all{"peers", {"peer", "setting", "bytes", "ratio", "psnr_db", "seconds"}, {}};
    for (const PeerPoint& p : points)
        all.add({p.peer, p.setting, integer(p.bytes), num(p.ratio, 2), num(p.psnr, 2),
                 secondsText(p.seconds)});

    const double target = c.relume.stats.metrics.psnr;
    const double relumeRatio = c.relume.stats.ratio;
    BenchTable m{"matched",
                 {"peer", "target_psnr_db", "found", "ratio_at_target", "relume_ratio",
                  "relume_advantage", "psnr_below_db", "ratio_below", "setting_below",
                  "psnr_above_db", "ratio_above", "setting_above", "note"},
                 {}};
    std::vector<std::string> peerNames;
    for (const PeerPoint& p : points)
        if (std::find(peerNames.begin(), peerNames.end(), p.peer) == peerNames.end())
            peerNames.push_back(p.peer);
    PlotSpec s;
    s.title = "Compression ratio against PSNR: Relume and its peers";
    s.xLabel = "PSNR (dB)";
    s.yLabel = "compression ratio (8-bit input : coded)";
    s.logY = true;
    {
        PlotSeries r;
        r.name = "Relume (best of the section 3 grid)";
        for (const auto& p : paretoFront(c.relumeGrid)) {
            r.x.push_back(p.psnr);
            r.y.push_back(p.ratio);
        }
        PlotSeries d;
        d.name = "Relume default (" + settingsText(c.defaults) + ")";
        d.x = {target};
        d.y = {relumeRatio};
        d.line = false;
        d.color = 0x010101; // 0 would pick the palette
        s.series.push_back(r);
        s.series.push_back(d);
    }
    for (const std::string& name : peerNames) {
        std::vector<PeerPoint> mine;
        for (const PeerPoint& p : points)
            if (p.peer == name && p.quality >= 0) // quantised settings only
                mine.push_back(p);
        const MatchedRatio mr = ratioAtPsnr(mine, target);
        m.add({name, num(target, 2), mr.found ? "yes" : "no", mr.found ? num(mr.ratio, 2) : "",
               num(relumeRatio, 2), mr.found ? num(relumeRatio / mr.ratio, 2) + "x" : "",
               mr.found || mr.below.bytes ? num(mr.below.psnr, 2) : "",
               mr.found || mr.below.bytes ? num(mr.below.ratio, 2) : "", mr.below.setting,
               mr.found || mr.above.bytes ? num(mr.above.psnr, 2) : "",
               mr.found || mr.above.bytes ? num(mr.above.ratio, 2) : "", mr.above.setting,
               mr.note});
        PlotSeries se;
        se.name = name;
        for (const auto& p : paretoFront(mine)) {
            se.x.push_back(p.psnr);
            se.y.push_back(p.ratio);
        }
        s.series.push_back(se);
    }
    s.guides.push_back({true, target, "Relume " + num(target, 1) + " dB"});
    c.text("Relume at the encoder's defaults (" + settingsText(c.defaults) + "): **" +
           num(relumeRatio, 1) + ":1 at " + num(target, 2) + " dB** (" +
           integer(c.relume.stats.bundleBytes) +
           " bytes). Each peer's quality is swept; its "
           "ratio at Relume's PSNR is interpolated (log ratio linear in PSNR) between the two "
           "settings of its Pareto front that bracket the target, never extrapolated: a peer "
           "whose settings do not bracket the target gets no ratio and says why.\n");
    c.table(m, "Peers: JPEG per image (OpenImageIO/libjpeg, 4:2:0), H.264 and H.265 (ffmpeg "
               "libx264/libx265, preset medium, 4:4:4, CRF swept, frames theta-major then phi), "
               "hemispherical and spherical harmonics and PTM (biquadratic, 6 terms per channel) "
               "fitted per pixel in linear YCrCb by least squares and quantised with Relume's "
               "coefficient coder (bit allocation, uniform quantiser, arithmetic coding).");
    for (const std::string& n : notes)
        c.text("- " + n);
    if (!notes.empty())
        c.text("");
    c.table(all, "Every measured peer setting (`float`: the fit unquantised, its ceiling).");
    return c.plot("rd_curves.png", s);
}

// --- 4. error against run time ----------------------------------------------------------------
Status runRunTime(Context& c) {
    c.section("4. Error against run time");
    std::vector<PcaSolver> order;
    BenchTable t{
        "solvers", {"solver", "k", "encode_seconds", "pca_seconds", "psnr_db", "bundle_bytes"}, {}};
    PlotSpec s;
    s.title = "Encode: PSNR against encode time per PCA solver (points labelled by k)";
    s.xLabel = "encode time (s, log)";
    s.yLabel = "PSNR (dB)";
    s.logX = true;
    for (const auto& [solver, ks] : c.plan.solvers) {
        std::vector<int> use;
        for (int k : ks)
            if (k <= c.data.count())
                use.push_back(k);
        EncodeSettings base = c.paper;
        base.rank = RankMode::Fixed; // k means k here
        auto rows = sweepSolvers(c.data, {solver}, use, base);
        if (!rows)
            return rows.status();
        PlotSeries se;
        se.name = pcaSolverName(solver);
        for (const SolverRow& r : *rows) {
            t.add({pcaSolverName(r.solver), std::to_string(r.k), secondsText(r.encodeSeconds),
                   secondsText(r.pcaSeconds), num(r.psnr, 2), integer(r.bytes)});
            se.x.push_back(r.encodeSeconds);
            se.y.push_back(r.psnr);
            se.labels.push_back(std::string("k").append(std::to_string(r.k)));
        }
        s.series.push_back(se);
    }
    c.table(t, "Whole encode (`encodeDataSet` without its evaluation pass: PCA, planes, "
               "coefficients, bundle, the decode check) at fixed rank k, R_B 3, R_A 4, mean 3; " +
                   std::to_string(resolveThreads(c.threads)) + " threads.");
    RELUME_TRY(c.plot("error_vs_time.png", s));

    // Decoding: bundle load, then relighting frames against ground truth.
    const double load =
        bestSeconds([&] { (void)loadBundle(c.relumeBundle, c.threads); }, c.plan.runs);
    auto model = loadBundle(c.relumeBundle, c.threads);
    if (!model)
        return model.status();
    auto shared = std::make_shared<const Model>(std::move(*model));
    RelightEngine engine(shared);
    TruthFn truth;
    std::vector<RelightRow> rows;
    const std::vector<int>& counts = c.plan.relightLights;
    auto onGridTruth = [&](const std::vector<Light>& l) { return truthFromSamples(c.data, l); };
    rows = timeRelighting(engine, counts, true, onGridTruth, c.plan.runs, c.threads);
    if (c.scene) {
        auto rendered = [&](const std::vector<Light>& lights) {
            ImageF sum(c.scene->width(), c.scene->height(), 3);
            for (const Light& l : lights) {
                const ImageF img = c.scene->render(l.dir, c.threads);
                for (size_t v = 0; v < img.data.size(); ++v)
                    sum.data[v] += float(l.intensity * l.color[int(v % 3)]) * img.data[v];
            }
            return sum;
        };
        auto off = timeRelighting(engine, counts, false, rendered, c.plan.runs, c.threads);
        rows.insert(rows.end(), off.begin(), off.end());
    }
    BenchTable d{"decode",
                 {"operation", "lights", "lights_at", "seconds", "combine_seconds", "psnr_db"},
                 {}};
    d.add({"load bundle (read + decode + RGB planes)", "", "", secondsText(load), "", ""});
    PlotSpec rs;
    rs.title = "Relighting one frame: error against time (points labelled by light count)";
    rs.xLabel = "time per frame (ms)";
    rs.yLabel = "PSNR against ground truth (dB)";
    PlotSeries on, offs;
    on.name = "lights at captured directions";
    offs.name = "lights between them (rendered truth)";
    on.line = offs.line = false;
    for (const RelightRow& r : rows) {
        d.add({"relight one frame", std::to_string(r.lights),
               r.onGrid ? "captured directions" : "between samples (rendered truth)",
               secondsText(r.seconds), secondsText(r.combineSeconds),
               r.psnr > 0 ? num(r.psnr, 2) : ""});
        PlotSeries& se = r.onGrid ? on : offs;
        se.x.push_back(r.seconds * 1000);
        se.y.push_back(r.psnr);
        se.labels.push_back(std::to_string(r.lights) + (r.lights == 1 ? " light" : " lights"));
    }
    c.table(d, "Decoding the suggested-setting bundle (" + integer(c.relume.stats.bundleBytes) +
                   " bytes) and relighting one frame " + std::to_string(shared->layout.width) +
                   "x" + std::to_string(shared->layout.height) +
                   " under 1, 4 and 16 white lights (intensities summing to 1), best of " +
                   std::to_string(c.plan.runs) +
                   " runs. Error against the input images (captured directions) or against "
                   "the sample scene rendered at the same lights (between samples: includes "
                   "the bilinear light interpolation).");
    rs.series = {on};
    if (!offs.x.empty())
        rs.series.push_back(offs);
    return c.plot("relight_error_vs_time.png", rs);
}

// --- 6. frame rate ----------------------------------------------------------------------------

// The studio's OpenGL preview benchmark, run as a child process.
struct GlRun {
    std::map<std::pair<int, int>, double> seconds; // (size, lights) -> seconds per frame
    std::string renderer, why;
    bool underXvfb = false;
};

// The studio's preview frame times (`relume --bench-preview`), under Xvfb without a display.
GlRun runStudioPreviewBench(const std::vector<int>& sizes, const std::vector<int>& lights,
                            int frames) {
    GlRun r;
    if (const char* no = std::getenv("RELUME_BENCH_NO_GL"); no && *no && std::string(no) != "0") {
        r.why = "RELUME_BENCH_NO_GL is set";
        return r;
    }
    const StudioLaunch launch = studioLaunch("640x480x24", false);
    if (!launch.why.empty()) {
        r.why = launch.why;
        return r;
    }
    r.underXvfb = launch.underXvfb;
    const std::string &studio = launch.studio, &prefix = launch.prefix;
    std::string counts;
    for (int n : lights)
        counts += (counts.empty() ? "" : ",") + std::to_string(n);
    for (int size : sizes) {
        const std::string cmd = "timeout 600 " + prefix + "'" + studio +
                                "' --bench-preview synthetic:" + std::to_string(size) +
                                " --bench-lights " + counts + " --bench-frames " +
                                std::to_string(frames) + " 2>/dev/null";
        std::FILE* pipe = ::popen(cmd.c_str(), "r");
        if (!pipe) {
            r.why = "cannot start the studio";
            return r;
        }
        char line[1024];
        std::string unavailable;
        while (std::fgets(line, sizeof line, pipe)) {
            const std::string l = line;
            if (l.rfind("preview unavailable: ", 0) == 0)
                unavailable = l.substr(21, l.find_last_not_of("\n") - 20);
            if (l.rfind("preview gl ", 0) != 0)
                continue;
            auto field = [&](const std::string& key) {
                const size_t at = l.find(" " + key + "=");
                return at == std::string::npos
                           ? std::string()
                           : l.substr(at + key.size() + 2,
                                      l.find(' ', at + key.size() + 2) - (at + key.size() + 2));
            };
            const size_t q0 = l.find("renderer=\""), q1 = l.find('"', q0 + 10);
            if (q0 != std::string::npos && q1 != std::string::npos) {
                r.renderer = l.substr(q0 + 10, q1 - q0 - 10);
                if (r.renderer.rfind("OpenGL: ", 0) == 0)
                    r.renderer = r.renderer.substr(8);
                r.renderer = r.renderer.substr(0, r.renderer.find(" ("));
            }
            const int n = std::atoi(field("lights").c_str());
            const double sec = std::atof(field("seconds").c_str());
            if (n > 0 && sec > 0)
                r.seconds[{size, n}] = sec;
        }
        const int rc = ::pclose(pipe);
        if (r.seconds.empty()) {
            r.why = !unavailable.empty() ? unavailable
                                         : "the studio's preview benchmark failed (exit " +
                                               std::to_string(WEXITSTATUS(rc)) + ")";
            return r;
        }
    }
    return r;
}

// One light change (combine + render), 1 and 8 lights, piecewise and kernel interpolation, on
// the 512^2 synthetic model taken as sRGB-encoded (each light rebuilt and taken to linear on its
// own, as a real capture's bundle) and on the input's own bundle (the default encode, or the
// bundle given as INPUT).
Status runFrameTimes(Context& c) {
    BenchTable t{"frame_time",
                 {"model", "size", "samples", "components", "domain", "interpolation",
                  "kernel_used", "ms_1_light", "ms_8_lights", "ms_per_added_light", "ms_combine_1",
                  "ms_combine_8", "cpu_ms_1_light", "cpu_ms_8_lights"},
                 {}};
    auto measure = [&](const std::string& label, const Model& model) {
        const std::string size =
            std::to_string(model.layout.width) + "x" + std::to_string(model.layout.height);
        const std::vector<FrameTimes> times = measureFrameTimes(model, c.threads, c.plan.runs * 3);
        for (const FrameTimes& f : times) {
            const std::string interp =
                f.interpolation + (f.kernelSetting.empty() ? "" : " (" + f.kernelSetting + ")");
            t.add({label, size, std::to_string(model.count), std::to_string(model.components()),
                   codedDomainName(model.domain), interp,
                   f.interpolation == "kernel" ? (f.kernelActive ? "yes" : "no") : "",
                   num(1e3 * f.oneLight, 3), num(1e3 * f.eightLights, 3),
                   num(1e3 * f.perAddedLight(), 3), num(1e3 * f.combineOne, 3),
                   num(1e3 * f.combineEight, 3), num(1e3 * f.cpuOne, 3), num(1e3 * f.cpuEight, 3)});
            std::fprintf(
                stderr, "bench:   frame %s %s, %s%s: %s\n", label.c_str(), size.c_str(),
                f.interpolation.c_str(),
                f.interpolation == "kernel" && !f.kernelActive ? " (not offered: piecewise)" : "",
                frameTimesText(f).c_str());
        }
        return times;
    };
    {
        Model synthetic = syntheticModel(512, 512, 9, 6, 8, 42);
        synthetic.domain = CodedDomain::Stored;
        synthetic.transfer = Transfer::SRGB;
        c.frameTimes = measure("synthetic k 9 6x8 lights stored", synthetic);
    }
    if (c.inputModel) {
        measure("input bundle", *c.inputModel);
    } else {
        auto model = decodeBundle(c.relume.bundle, c.threads);
        if (!model)
            return model.status();
        measure("input at defaults", *model);
    }
    c.table(t, "Frame time of the CPU engine (" + std::to_string(resolveThreads(c.threads)) +
                   " threads): one light change, the lights' weights and coefficients "
                   "(combine) and the frame (render), the lights moved before every frame, best "
                   "of " +
                   std::to_string(c.plan.runs * 3) +
                   " frames. Kernel rows: the bundle's own kernel setting when it has one, "
                   "else a Gaussian RBF of width 0.3, ridge 1e-3 on a 9-term HSH trend; the "
                   "kernel is offered for 8 to " +
                   std::to_string(kMaxKernelSamples) +
                   " samples (kernel_used no: the piecewise interpolation ran). Per added "
                   "light: (8 lights - 1 light) / 7. CPU: the process's CPU time of a frame "
                   "(all threads; best of the same frames), the work itself where other jobs "
                   "share the cores.");
    return Status::ok();
}

Status runFrameRate(Context& c) {
    c.section("6. Relighting frame rate");
    BenchTable t{"frame_rate",
                 {"engine", "size", "k", "lights", "seconds_per_frame", "fps", "frame_bytes",
                  "memcpy_seconds", "frame_over_memcpy"},
                 {}};
    c.frameRows.clear();
    for (int size : c.plan.frameSizes) {
        auto model = std::make_shared<const Model>(syntheticModel(size, size, 9, 6, 8, 42));
        RelightEngine engine(model);
        const size_t bytes = frameBytes(*model);
        const double stream = streamSeconds(bytes, c.plan.runs, c.threads);
        for (int n : c.plan.frameLights) {
            const auto lights = benchLights(*model, n, false, 99);
            // Large frames are slow and steady: fewer runs in --quick.
            const int runs = c.plan.quick && size > 1024 ? 2 : c.plan.runs;
            ImageF frame; // reused from run to run, as a viewer reuses its frame
            const double sec = bestSeconds([&] { engine.relight(lights, frame, c.threads); }, runs);
            c.frameRows.push_back({size, n, sec, stream, bytes});
            t.add({"CPU (RelightEngine)", std::to_string(size) + "^2", "9", std::to_string(n),
                   secondsText(sec), num(1.0 / sec, 1), integer(bytes), secondsText(stream),
                   num(sec / stream, 2)});
        }
        // The same planes taken as Stored (sRGB-encoded) values: every light rebuilt, clamped
        // and taken to linear on its own. What an added light costs.
        Model storedModel = *model;
        storedModel.domain = CodedDomain::Stored;
        storedModel.transfer = Transfer::SRGB;
        RelightEngine stored(std::make_shared<const Model>(std::move(storedModel)));
        std::map<int, double> perLight;
        for (int n : {1, 8}) {
            const auto lights = benchLights(*model, n, false, 99);
            const int runs = c.plan.quick && size > 1024 ? 2 : c.plan.runs;
            ImageF frame;
            perLight[n] = bestSeconds([&] { stored.relight(lights, frame, c.threads); }, runs);
            t.add({"CPU (RelightEngine, stored domain: per light)", std::to_string(size) + "^2",
                   "9", std::to_string(n), secondsText(perLight[n]), num(1.0 / perLight[n], 1),
                   integer(bytes), secondsText(stream), num(perLight[n] / stream, 2)});
        }
        std::fprintf(stderr,
                     "bench:   stored-domain frame %d^2: 1 light %.3f ms, 8 lights %.3f ms, "
                     "%.3f ms per added light\n",
                     size, 1e3 * perLight[1], 1e3 * perLight[8],
                     1e3 * (perLight[8] - perLight[1]) / 7);
        // The kernel interpolation (INTP chunk): every light weighs all 48 samples (Gaussian
        // RBF on a 9-term HSH trend), then the same frame; stored domain as a real capture's.
        for (bool storedDomain : {false, true}) {
            Model km = *model;
            if (storedDomain) {
                km.domain = CodedDomain::Stored;
                km.transfer = Transfer::SRGB;
            }
            km.interpolation.kind = InterpolationParams::Kind::Kernel;
            km.interpolation.trendTerms = 9;
            km.interpolation.width = 0.3;
            km.interpolation.lambda = 1e-3;
            RelightEngine kernel(std::make_shared<const Model>(std::move(km)));
            const auto lights = benchLights(*model, 1, false, 99);
            const int runs = c.plan.quick && size > 1024 ? 2 : c.plan.runs;
            ImageF frame;
            const double sec = bestSeconds([&] { kernel.relight(lights, frame, c.threads); }, runs);
            t.add({std::string("CPU (RelightEngine, kernel interpolation") +
                       (storedDomain ? ", stored domain)" : ")"),
                   std::to_string(size) + "^2", "9", "1", secondsText(sec), num(1.0 / sec, 1),
                   integer(bytes), secondsText(stream), num(sec / stream, 2)});
        }
    }
    RELUME_TRY(runFrameTimes(c));
    // The OpenGL preview lives in the studio: run `relume --bench-preview synthetic:SIZE` (the
    // same model), under Xvfb when there is no display.
    const GlRun gl =
        runStudioPreviewBench(c.plan.frameSizes, c.plan.frameLights, c.plan.quick ? 8 : 30);
    for (int size : c.plan.frameSizes)
        for (int n : c.plan.frameLights) {
            const auto it = gl.seconds.find({size, n});
            if (it == gl.seconds.end()) {
                t.add({"OpenGL preview", std::to_string(size) + "^2", "9", std::to_string(n),
                       "n/a: " + gl.why, "", "", "", ""});
                continue;
            }
            t.add({"OpenGL preview (" + gl.renderer + ")", std::to_string(size) + "^2", "9",
                   std::to_string(n), secondsText(it->second), num(1.0 / it->second, 1), "", "",
                   ""});
        }
    const std::string glNote =
        gl.seconds.empty()
            ? " The OpenGL rows could not be measured (" + gl.why + ")."
            : " OpenGL rows: the studio's preview (relume --bench-preview) draws the same model "
              "at full size into an offscreen framebuffer, one light change per frame "
              "(combine, coefficient upload, draw, glFinish), median of " +
                  std::to_string(c.plan.quick ? 8 : 30) + " frames" +
                  (gl.underXvfb ? ", under Xvfb (a software renderer: CPU-bound)" : "") + ".";
    c.table(t, "Frame cost of the CPU engine on models of the given size with k = 9 (random "
               "content: the cost does not depend on it), " +
                   std::to_string(resolveThreads(c.threads)) + " threads, best of " +
                   std::to_string(c.plan.runs) +
                   " runs; the memcpy streams the same bytes (RGB eigenimages and mean) over the "
                   "same threads. Stored-domain rows: the same model's values taken as "
                   "sRGB-encoded, so that each light is rebuilt, clamped at 0, taken to linear "
                   "and weighted on its own (light adds in linear light)." +
                   glNote);
    return Status::ok();
}

// --- 8. Held-out lights --------------------------------------------------------------------
// Every 6th light left out, the rest encoded at the encoder's defaults, the bundle relit at the
// held-out directions against those photographs, next to per-pixel PTM and HSH fits of the
// kept lights (relume/heldout.h; the same as `relume-cli eval INPUT --holdout 6`).
Status runHeldout(Context& c) {
    c.section("8. Held-out lights (relighting where no photograph was taken)");
    if (c.data.count() > kMaxKernelSamples) {
        // Dense sets keep the piecewise interpolation, and the per-pixel fits over a thousand
        // kept lights would take most of the run: the section is for sparse captures.
        c.text("Skipped: " + std::to_string(c.data.count()) +
               " lights (the kernel interpolation "
               "is offered up to " +
               std::to_string(kMaxKernelSamples) +
               "; run `relume-cli eval INPUT --holdout 6` to measure anyway).\n");
        return Status::ok();
    }
    HoldoutSettings hs;
    hs.every = 6;
    hs.encode = c.defaults;
    auto r = evaluateHoldout(c.data, hs);
    if (!r)
        return r.status();
    const InterpolationParams& ip = r->interpolation;
    std::string how = "piecewise (bilinear on a grid, barycentric otherwise)";
    if (ip.kind == InterpolationParams::Kind::Kernel)
        how = ip.width > 0
                  ? "Gaussian RBF, width " + num(ip.width, 4) + ", ridge " + num(ip.lambda, 6) +
                        ", on an HSH trend of " + std::to_string(ip.trendTerms) + " terms" +
                        (ip.blend.empty() ? "" : ", blended per sample with barycentric")
                  : "HSH least squares, " + std::to_string(ip.trendTerms) + " terms";
    c.text("Every 6th light held out (" + std::to_string(r->heldOut) + " held out, " +
           std::to_string(r->kept) + " kept), the kept lights encoded at the encoder's defaults (" +
           integer(r->bundleBytes) +
           " bytes). Interpolation chosen by leave-one-out over the kept "
           "lights: " +
           how +
           (ip.looPiecewise > 0 ? " (LOO error " + num(ip.looKernel, 4) + ", piecewise " +
                                      num(ip.looPiecewise, 4) + ")"
                                : std::string()) +
           ". Columns: Relume with its interpolation, the same bundle with the piecewise one, and "
           "per-pixel least-squares fits of the kept photographs, uncompressed (each on the "
           "stored 8-bit values or on linear radiance, whichever is better: PTM " +
           r->ptmDomain + ", HSH9 " + r->hsh9Domain +
           (r->hsh16Domain.empty() ? "" : ", HSH16 " + r->hsh16Domain) + ").\n");
    BenchTable t{
        "heldout",
        {"image", "x", "y", "z", "relume_db", "piecewise_db", "ptm_db", "hsh9_db", "hsh16_db"},
        {}};
    for (const HoldoutImage& im : r->images)
        t.add({im.name, num(im.dir.x(), 4), num(im.dir.y(), 4), num(im.dir.z(), 4),
               num(im.psnr.relume, 2), num(im.psnr.piecewise, 2), num(im.psnr.ptm, 2),
               num(im.psnr.hsh9, 2), im.psnr.hsh16 > 0 ? num(im.psnr.hsh16, 2) : ""});
    t.add({"all held out", "", "", "", num(r->psnr.relume, 2), num(r->psnr.piecewise, 2),
           num(r->psnr.ptm, 2), num(r->psnr.hsh9, 2),
           r->psnr.hsh16 > 0 ? num(r->psnr.hsh16, 2) : ""});
    c.table(t, "PSNR (dB) at each held-out light and over all of them:");
    const double margin = r->psnr.relume - r->psnr.bestFit();
    c.text("Relume against the better fit: " + std::string(margin >= 0 ? "+" : "") +
           num(margin, 2) + " dB (goal: +0.5 dB or more: " + (margin >= 0.5 ? "met" : "NOT met") +
           "). At the kept lights the bundle relights at " + num(r->capturedRelume, 2) +
           " dB through its interpolation and " + num(r->capturedPiecewise, 2) +
           " dB through the piecewise one. Took " + secondsText(r->seconds) + " s.\n");
    return Status::ok();
}

// --- 7. Relume against x265 -------------------------------------------------------------------
constexpr uint32_t kX265Colors[4] = {0x2ca02c, 0xff7f0e, 0x9467bd, 0x8c564b};

std::string pct(double fraction) {
    return std::isfinite(fraction) ? fmt("%+.1f%%", 100 * fraction) : std::string();
}
// The same as a table cell (a number: CSV and bench.json columns named *_pct).
std::string pctCell(double fraction) {
    return std::isfinite(fraction) ? fmt("%+.2f", 100 * fraction) : std::string();
}

Status runCodec(Context& c) {
    c.section("7. Relume against x265 at equal PSNR (RD curves, BD-rate)");
    CodecSummary& cs = c.codec;
    cs = CodecSummary{};
    cs.ran = true;
    const double in = c.inputBytes();

    // Relume, the default profile: quality swept (one session: the PCA is reused).
    auto rd = sweepRelume(c.data, rdProfileSettings(c.defaults, c.plan.rdQualities), "Relume Rd");
    if (!rd)
        return rd.status();
    std::vector<RelumePoint> def = *rd;
    bool honoured = false;
    for (const RelumePoint& p : def)
        honoured = honoured || p.point.bytes != def.front().point.bytes;
    cs.rdHonoursQuality = honoured || def.size() < 2;
    size_t defIndex = 0;
    if (cs.rdHonoursQuality) {
        for (size_t i = 0; i < def.size(); ++i)
            if (def[i].settings.quality == c.defaults.quality)
                defIndex = i;
        cs.defaultCurve = "Relume Rd (quality swept)";
    } else {
        // This encoder ignores `quality` (the Rd codec has not landed): the default curve is the
        // default settings with their three rates scaled together.
        auto sc = sweepRelume(c.data, scaledRateSettings(c.defaults, c.plan.paperScales),
                              "Relume default (rates scaled)");
        if (!sc)
            return sc.status();
        def = *sc;
        for (size_t i = 0; i < def.size(); ++i)
            if (c.plan.paperScales[i] == 1.0)
                defIndex = i;
        cs.defaultCurve = "Relume default (rates scaled; quality not honoured)";
    }
    for (RelumePoint& p : def)
        p.point.peer = cs.defaultCurve;
    // The published method: fixed k, manual split, rates scaled around 3 / 4 / 3.
    auto paper =
        sweepRelume(c.data, paperProfileSettings(c.defaults, c.plan.paperScales), "Relume paper");
    if (!paper)
        return paper.status();
    size_t paperIndex = 0;
    for (size_t i = 0; i < paper->size(); ++i)
        if (c.plan.paperScales[i] == 1.0)
            paperIndex = i;

    // x265, every variant.
    std::vector<std::vector<PeerPoint>> x265;
    std::vector<std::string> notes;
    const std::string work = (fs::path(c.tmpDir) / "x265").string();
    if (!c.ffmpeg.found || !c.ffmpeg.x265) {
        notes.push_back(
            std::string("x265: ") +
            (c.ffmpeg.found ? "ffmpeg has no libx265 encoder" : "ffmpeg is not installed") +
            " (install Debian's ffmpeg package); no x265 curve.");
    } else {
        for (const X265Variant& v : c.plan.x265Variants()) {
            auto pts =
                sweepX265(c.data, c.ffmpeg, v, c.plan.x265Crf, work, c.threads, {}, c.x265Cache);
            if (!pts)
                return pts.status();
            x265.push_back(*pts);
            cs.variants.push_back(v.name());
        }
    }
    const auto nnOrder = nearestNeighbourOrder(c.data.directions);
    const auto thOrder = videoFrameOrder(c.data);
    cs.nnPathDegrees = pathAngle(c.data.directions, nnOrder) * 180 / std::numbers::pi;
    cs.thetaPathDegrees = pathAngle(c.data.directions, thOrder) * 180 / std::numbers::pi;

    // The strongest variant: the lowest BD-rate against the first one over their common range.
    int strongest = x265.empty() ? -1 : 0;
    {
        double best = 0;
        for (size_t v = 1; v < x265.size(); ++v) {
            const BdRate b = bdRate(rdSamples(x265[0]), rdSamples(x265[v]));
            if (b.ok && b.rate < best) {
                best = b.rate;
                strongest = int(v);
            }
        }
    }

    // Every point.
    BenchTable pts{"codec_points",
                   {"codec", "setting", "quality_or_crf", "bytes", "ratio", "psnr_db", "seconds",
                    "mean_rank", "rate_eigen", "rate_coeff", "rate_mean"},
                   {}};
    // The Rd profile codes no R_B / R_A / mean rates (the stats say 0): blank cells.
    auto rate = [](const RelumePoint& p, double r) {
        return p.settings.profile == Profile::Rd && r == 0 ? std::string() : num(r, 2);
    };
    auto addRelume = [&](const std::vector<RelumePoint>& rows) {
        for (const RelumePoint& p : rows)
            pts.add({p.point.peer, p.point.setting, num(p.point.quality, 2), integer(p.point.bytes),
                     num(p.point.ratio, 2), num(p.point.psnr, 2), secondsText(p.point.seconds),
                     num(p.meanRank, 2), rate(p, p.rates.eigen), rate(p, p.rates.coeff),
                     rate(p, p.rates.mean)});
    };
    addRelume(def);
    addRelume(*paper);
    for (const auto& curve : x265)
        for (const PeerPoint& p : curve)
            pts.add({p.peer, p.setting, num(p.quality, 0), integer(p.bytes), num(p.ratio, 2),
                     num(p.psnr, 2), secondsText(p.seconds), "", "", "", ""});

    auto points = [](const std::vector<RelumePoint>& rows) {
        std::vector<PeerPoint> out;
        for (const RelumePoint& p : rows)
            out.push_back(p.point);
        return out;
    };
    const std::vector<PeerPoint> defPts = points(def), paperPts = points(*paper);
    const PeerPoint defPoint = defPts[defIndex], paperPoint = paperPts[paperIndex];
    cs.defaultBytes = defPoint.bytes;
    cs.defaultPsnr = defPoint.psnr;
    cs.defaultRatio = defPoint.ratio;
    cs.defaultSetting = defPoint.setting;

    BenchTable cmp{"codec_compare",
                   {"test", "reference", "bd_rate_pchip_pct", "bd_rate_cubic_pct",
                    "bd_rate_linear_pct", "psnr_lo_db", "psnr_hi_db", "test_psnr_db", "test_ratio",
                    "reference_ratio_at_psnr", "ratio_gain", "note"},
                   {}};
    auto compare = [&](const std::string& testName, const std::vector<PeerPoint>& test,
                       const PeerPoint& at, const std::string& refName,
                       const std::vector<PeerPoint>& ref, CodecSummary::Cmp* out,
                       bool match = true) {
        const auto rs = rdSamples(ref), ts = rdSamples(test);
        const BdRate p = bdRate(rs, ts, RdInterp::Pchip), cu = bdRate(rs, ts, RdInterp::Cubic),
                     li = bdRate(rs, ts, RdInterp::Linear);
        const MatchedGain g = gainAtPsnr(rs, {at.psnr, double(at.bytes)}, RdInterp::Pchip);
        std::string note = p.ok ? "" : p.note;
        if (p.ok && p.psnrHi - p.psnrLo < 1) // a BD-rate over a sliver says little
            note = "narrow overlap: " + num(p.psnrHi - p.psnrLo, 2) + " dB";
        if (!g.found && match)
            note += (note.empty() ? "" : "; ") + std::string("matched: ") + g.note;
        cmp.add({testName, refName, p.ok ? pctCell(p.rate) : "", cu.ok ? pctCell(cu.rate) : "",
                 li.ok ? pctCell(li.rate) : "", p.ok ? num(p.psnrLo, 2) : "",
                 p.ok ? num(p.psnrHi, 2) : "", match ? num(at.psnr, 2) : "",
                 match ? num(at.ratio, 2) : "",
                 g.found && match ? num(in / g.referenceBytes, 2) : "",
                 g.found && match ? num(g.gain, 3) : "", note});
        if (out) {
            out->bdOk = p.ok;
            out->bdPchip = p.rate;
            out->bdCubic = cu.ok ? cu.rate : NAN;
            out->bdLinear = li.ok ? li.rate : NAN;
            out->psnrLo = p.psnrLo;
            out->psnrHi = p.psnrHi;
            out->matched = g.found;
            out->refRatio = g.found ? in / g.referenceBytes : NAN;
            out->gain = g.found ? g.gain : NAN;
            out->note = note;
        }
    };
    if (strongest >= 0) {
        cs.strongest = cs.variants[size_t(strongest)];
        compare(cs.defaultCurve, defPts, defPoint, "x265 (strongest: " + cs.strongest + ")",
                x265[size_t(strongest)], &cs.vsX265);
        compare("Relume paper (k " + std::to_string(c.paper.k) + " fixed; 3/4/3 scaled)", paperPts,
                paperPoint, "x265 (strongest: " + cs.strongest + ")", x265[size_t(strongest)],
                &cs.paperVsX265);
        for (size_t v = 0; v < x265.size(); ++v)
            compare(cs.defaultCurve, defPts, defPoint, cs.variants[v], x265[v], nullptr);
        for (size_t v = 1; v < x265.size(); ++v)
            compare(cs.variants[v], x265[v], x265[v].front(), cs.variants[0], x265[0], nullptr,
                    false);
    }
    compare(cs.defaultCurve, defPts, defPoint, "Relume paper", paperPts, &cs.vsPaper);

    // The capture's own files.
    cs.sourceBytes = sourceFileBytes(c.data);

    // Report.
    c.text("All sizes are whole files (Relume: the bundle; x265: the raw HEVC bitstream), ratio = "
           "8-bit input bytes (m x W x H x 3 = " +
           integer(uint64_t(in)) +
           ") / bytes. PSNR: 8-bit RGB decoded frames against the 8-bit input, peak 255, over "
           "every image and RGB channel (the same figure for every codec).\n");
    c.text("- **" + cs.defaultCurve + "**: " +
           (cs.rdHonoursQuality
                ? "the default profile (Rd) at quality " + joinNumbers(c.plan.rdQualities) +
                      " dB nominal, the rest at the encoder's defaults; default point quality " +
                      num(c.defaults.quality, 1) + "."
                : "this encoder gave the same bundle at every Rd quality (" +
                      joinNumbers(c.plan.rdQualities) +
                      "): it does not honour `quality` yet, so the default curve scales the "
                      "default settings' three rates together (x " +
                      joinNumbers(c.plan.paperScales) + "); default point x 1.") +
           " One EncoderSession: the PCA is reused between points.");
    c.text("- **Relume paper**: Profile::Paper, fixed rank k " + std::to_string(c.paper.k) +
           ", manual split, R_B / R_A / mean = 3 / 4 / 3 x " + joinNumbers(c.plan.paperScales) +
           " (published point x 1).");
    if (!x265.empty())
        c.text("- **x265** through ffmpeg (" + c.ffmpeg.version +
               "): libx265, `-pix_fmt gbrp` (4:4:4 RGB: the 8-bit frames go in unchanged), CRF " +
               joinNumbers(std::vector<double>(c.plan.x265Crf.begin(), c.plan.x265Crf.end())) +
               ", variants: preset (" + joinWords(c.plan.x265Presets) + ") x tune (" +
               joinWords(c.plan.x265Tunes) +
               "; psnr: no psy-rd, psy-rdoq or adaptive quantisation) x frame order. "
               "NN order: start at the light nearest the "
               "zenith, then always the nearest unvisited direction (path " +
               num(cs.nnPathDegrees, 0) +
               " deg in all); theta-major: rings of theta, phi within (" +
               num(cs.thetaPathDegrees, 0) +
               " deg). **x265** below is the strongest variant: the lowest BD-rate against the "
               "first variant (" +
               cs.variants.front() + ") over their common range: **" + cs.strongest + "**." +
               (c.x265Cache.empty() ? std::string()
                                    : " Points measured before for this stack and variant are "
                                      "read from the cache (`--x265-cache " +
                                          c.x265Cache + "`)."));
    c.text("- **BD-rate** (Bjontegaard delta rate) of the test curve against the reference: the "
           "mean difference of log(bytes) over the PSNR range both Pareto fronts cover, as "
           "exp(mean) - 1 (negative: the test needs fewer bytes). Primary: piecewise cubic "
           "Hermite interpolation of log(bytes) against PSNR (PCHIP, Fritsch-Carlson slopes, as "
           "the JVET common test conditions); the original cubic least-squares fit (VCEG-M33) "
           "and piecewise linear beside it. **ratio_gain**: at the PSNR of the test's default "
           "point, the reference's bytes there (PCHIP in log(bytes), never extrapolated) over "
           "the test's bytes (above 1: the test is smaller).\n");
    for (const std::string& n : notes)
        c.text("- " + n);
    if (!notes.empty())
        c.text("");
    auto bdText = [](const CodecSummary::Cmp& x) {
        return x.bdOk ? pct(x.bdPchip) + " (PSNR " + num(x.psnrLo, 1) + ".." + num(x.psnrHi, 1) +
                            " dB)"
                      : "n/a (" + x.note + ")";
    };
    auto gainText = [](const CodecSummary::Cmp& x) {
        return x.matched ? num(x.gain, 2) + "x" : std::string("n/a");
    };
    std::string headline = "Relume default (" + cs.defaultSetting + "): **" +
                           integer(cs.defaultBytes) + " bytes, " + num(cs.defaultRatio, 1) +
                           ":1 at " + num(cs.defaultPsnr, 2) + " dB**.";
    if (strongest >= 0)
        headline += " Against x265 (" + cs.strongest + "): BD-rate **" + bdText(cs.vsX265) +
                    "**, ratio at matched PSNR **" + gainText(cs.vsX265) + "** (x265 " +
                    (cs.vsX265.matched ? num(cs.vsX265.refRatio, 1) + ":1" : std::string("n/a")) +
                    " at " + num(cs.defaultPsnr, 2) + " dB). Paper against x265: BD-rate " +
                    bdText(cs.paperVsX265) + ", ratio at its 3/4/3 point " +
                    gainText(cs.paperVsX265) + ".";
    headline += " Default against paper: BD-rate " + bdText(cs.vsPaper) + ".";
    c.text(headline + "\n");
    c.table(cmp, "Curve against curve (BD-rate of the test against the reference, in %).");
    BenchTable jf{"codec_jpeg_folder",
                  {"source_file_bytes", "bundle_bytes", "bundle_over_files", "target", "met"},
                  {}};
    if (cs.sourceBytes > 0) {
        const double r = double(cs.defaultBytes) / double(cs.sourceBytes);
        jf.add({integer(cs.sourceBytes), integer(cs.defaultBytes), num(r, 4), "0.25",
                r <= 0.25 ? "yes" : "NO"});
        c.table(jf, "The default bundle against the capture's own image files (the .lp's files, "
                    "as captured): the goal is a bundle at most 1/4 of them.");
    } else {
        c.text("The capture's own files: n/a (the sample scene is rendered, it has no files).\n");
    }
    c.table(pts, "Every point (Relume: settings and rates coded; x265: CRF).");

    PlotSpec s;
    s.title = "Relume against x265: compression ratio against PSNR";
    s.xLabel = "PSNR (dB, 8-bit RGB over the stack)";
    s.yLabel = "compression ratio (8-bit input : file)";
    s.logY = true;
    auto series = [](const std::string& name, std::vector<PeerPoint> p, uint32_t color,
                     int marker) {
        PlotSeries se;
        se.name = name;
        se.color = color;
        se.marker = marker;
        std::sort(p.begin(), p.end(),
                  [](const PeerPoint& a, const PeerPoint& b) { return a.psnr < b.psnr; });
        for (const PeerPoint& q : p) {
            se.x.push_back(q.psnr);
            se.y.push_back(q.ratio);
        }
        return se;
    };
    s.series.push_back(series(cs.defaultCurve, defPts, 0xd62728, 0));
    s.series.push_back(series("Relume paper (fixed k, 3/4/3 scaled)", paperPts, 0x1f77b4, 1));
    for (size_t v = 0; v < x265.size(); ++v)
        s.series.push_back(series(cs.variants[v] + (int(v) == strongest ? " (strongest)" : ""),
                                  x265[v], kX265Colors[v % 4], int(v + 2) % 5));
    {
        PlotSeries d;
        d.name = "Relume default point";
        d.x = {defPoint.psnr};
        d.y = {defPoint.ratio};
        d.line = false;
        d.color = 0x010101; // 0 would pick the palette
        s.series.push_back(d);
    }
    s.guides.push_back({true, defPoint.psnr, "default " + num(defPoint.psnr, 1) + " dB"});
    return c.plot("codec_rd.png", s);
}

// --- performance goals ------------------------------------------------------------------------
// Runs `relume-cli encode` in a child process: its wall time and peak resident memory.
struct ChildRun {
    bool ok = false;
    double seconds = 0;
    double peakBytes = 0;
    std::string error;
};

ChildRun runChildEncode(const std::string& lp, const std::string& bundle,
                        const std::string& logPath, int threads, bool evaluate = false) {
    ChildRun r;
    std::vector<std::string> args = {
        "relume-cli", "encode",    lp,          "-o",
        bundle,       "--no-eval", "--threads", std::to_string(threads)};
    if (evaluate)
        args.erase(args.begin() + 5);
    const Child c = runChild(std::move(args), logPath);
    r.ok = c.ok;
    r.seconds = c.seconds;
    r.peakBytes = double(c.peakBytes);
    if (!c.ok)
        r.error = "encode " + c.error;
    return r;
}

Status writeStack(const DataSet& d, const std::string& dir, int threads) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    std::vector<Status> st(static_cast<size_t>(d.count()));
    std::vector<std::string> files(static_cast<size_t>(d.count()));
    parallelFor(d.count(), threads, [&](int i, int) {
        files[size_t(i)] = "img_" + std::to_string(i) + ".png";
        RawImage raw;
        raw.info = {d.stack.width, d.stack.height, 3, SampleFormat::UInt8};
        raw.u8 = d.stack.display8(i);
        st[size_t(i)] = writeImage((fs::path(dir) / files[size_t(i)]).string(), raw);
    });
    for (const Status& s : st)
        if (!s)
            return s;
    return writeLightFile((fs::path(dir) / "lights.lp").string(), files, d.directions);
}

Status runGoals(Context& c, const std::string& inputLp) {
    c.section("Performance goals");
    // The goals' data: the main set when it is at least 512^2 (or given), else a 512^2 sample.
    std::string lp = inputLp;
    std::string label;
    if (lp.empty()) {
        const bool mainIsBig = c.data.stack.width >= 512 && c.data.stack.height >= 512;
        DataSet goalSet;
        const DataSet* set = &c.data;
        if (!mainIsBig) {
            goalSet = makeSampleDataSet(c.plan.goalSample);
            set = &goalSet;
        }
        const std::string dir = (fs::path(c.tmpDir) / "goal_input").string();
        RELUME_TRY(writeStack(*set, dir, c.threads));
        lp = (fs::path(dir) / "lights.lp").string();
        label = "sample scene " + std::to_string(set->stack.width) + "x" +
                std::to_string(set->stack.height) + ", " + std::to_string(set->count()) +
                " images, written as PNG";
    } else {
        label = "the given data set (" + lp + ")";
    }
    // Reading alone (the floor), warm cache: best of two.
    double read = 1e300, inputBytes = 0;
    for (int i = 0; i < 2; ++i) {
        LoadOptions lo;
        lo.threads = c.threads;
        const auto t0 = Clock::now();
        auto d = loadDataSet(lp, lo);
        read = std::min(read, since(t0));
        if (!d)
            return d.status();
        inputBytes = double(d->count()) * d->stack.width * d->stack.height * 3;
    } // the stack is freed before the encode child runs
    const std::string bundle = (fs::path(c.tmpDir) / "goal.relume").string();
    const ChildRun enc = runChildEncode(
        lp, bundle, (fs::path(c.tmpDir) / "goal_encode.log").string(), resolveThreads(c.threads));
    if (!enc.ok)
        return Status::error(ErrorCode::Internal, "goal encode failed: " + enc.error);
    // The same encode with its evaluation pass (PSNR over the stack), for its share.
    const ChildRun encEval =
        runChildEncode(lp, bundle, (fs::path(c.tmpDir) / "goal_encode_eval.log").string(),
                       resolveThreads(c.threads), true);
    if (!encEval.ok)
        return Status::error(ErrorCode::Internal, "goal encode failed: " + encEval.error);
    const double load = bestSeconds([&] { (void)loadBundle(bundle, c.threads); }, c.plan.runs);
    auto model = loadBundle(bundle, c.threads);
    if (!model)
        return model.status();
    auto shared = std::make_shared<const Model>(std::move(*model));
    RelightEngine engine(shared);
    const size_t bytes = frameBytes(*shared);
    const double stream = streamSeconds(bytes, c.plan.runs, c.threads);
    const auto light1 = benchLights(*shared, 1, false, 5);
    const auto light8 = benchLights(*shared, 8, false, 6);
    ImageF frame; // reused from run to run, as a viewer reuses its frame
    const double f1 = bestSeconds([&] { engine.relight(light1, frame, c.threads); }, c.plan.runs);
    const double f8 = bestSeconds([&] { engine.relight(light8, frame, c.threads); }, c.plan.runs);

    auto goal = [&](const std::string& name, double value, double limit, const std::string& unit,
                    const std::string& note) {
        Context::Goal g;
        g.name = name;
        g.measured = unit == "s" ? secondsText(value) + " s" : num(value / 1048576.0, 1) + " MiB";
        g.limit = unit == "s" ? secondsText(limit) + " s" : num(limit / 1048576.0, 1) + " MiB";
        g.ratio = num(value / limit, 2);
        g.met = value <= limit;
        g.note = note;
        c.goals.push_back(g);
    };
    goal("encode wall time <= 2x reading the input", enc.seconds, 2 * read, "s",
         "`relume-cli encode --no-eval` in a child process (process start, read, PCA, coding, "
         "write) against `loadDataSet` of the same files (read + PNG decode): " +
             secondsText(read) + " s");
    goal("encode with evaluation <= 2x reading the input", encEval.seconds, 2 * read, "s",
         "the same encode without --no-eval: the evaluation pass (every image rebuilt and "
         "compared, streamed over the threads) takes " +
             secondsText(std::max(0.0, encEval.seconds - enc.seconds)) + " s of it");
    const bool is512 = shared->layout.width == 512 && shared->layout.height == 512;
    goal("load a " + std::to_string(shared->layout.width) + "^2 k=" + std::to_string(shared->k) +
             " bundle <= 100 ms",
         load, 0.1, "s",
         std::string(is512 ? "" : "(not 512^2) ") + "loadBundle: read, decode, RGB planes; " +
             std::to_string(shared->count) + " samples; best of " + std::to_string(c.plan.runs));
    // Bundle load to first relit frame: in-process (read, decode into the packed tiles a
    // frame reads, engine, one light), then in the studio (relume --bench-open: File > Open to
    // the frame on screen).
    // At least 10 runs: a 50 ms figure from 3 runs on a shared machine is mostly noise. The
    // goal takes the best run (as every timing here); the note gives the median beside it.
    const int frameRuns = std::max(c.plan.runs, 10);
    std::vector<double> frameTimes;
    for (int r = 0; r < frameRuns; ++r) {
        const auto t0 = Clock::now();
        auto m = loadBundle(bundle, c.threads, ModelPlanes::Packed);
        if (!m)
            return m.status();
        RelightEngine e(std::make_shared<const Model>(std::move(*m)));
        ImageF f;
        e.relight(light1, f, c.threads);
        frameTimes.push_back(since(t0));
    }
    std::sort(frameTimes.begin(), frameTimes.end());
    const double firstFrame = frameTimes.front();
    const double firstFrameMedian = frameTimes[frameTimes.size() / 2];
    goal("first relit frame of a " + std::to_string(shared->layout.width) +
             "^2 k=" + std::to_string(shared->k) + " bundle <= 50 ms",
         firstFrame, 0.05, "s",
         "loadBundle (ModelPlanes::Packed), RelightEngine, one light relit (in process); best "
         "of " +
             std::to_string(frameRuns) + " (median " + secondsText(firstFrameMedian) + " s)");
    const int studioRuns = std::max(c.plan.runs, 7); // as above: a few runs are mostly noise
    const StudioOpen studioOpen = runStudioOpenBench(bundle, studioRuns);
    if (studioOpen.ok)
        goal("studio: bundle load to first relit frame <= 50 ms", studioOpen.bestMs * 1e-3, 0.05,
             "s",
             "relume --bench-open: openPath in a 1366x768 window to the frame on screen (" +
                 studioOpen.renderer + (studioOpen.underXvfb ? ", under Xvfb" : "") +
                 "); first open " + num(studioOpen.firstMs, 1) + " ms, best of " +
                 std::to_string(studioRuns) + "; the other panels updated by " +
                 num(studioOpen.settledMs, 1) + " ms");
    else
        std::printf("  studio first relit frame: n/a (%s)\n", studioOpen.why.c_str());
    goal("encode peak memory <= 1.5x the 8-bit input", enc.peakBytes, 1.5 * inputBytes, "B",
         "peak RSS (wait4 ru_maxrss) of the encode child, including the executable and "
         "libraries; 8-bit input " +
             num(inputBytes / 1048576.0, 1) + " MiB");
    goal("CPU relight, 1 light <= 2x streaming the eigenimages", f1, 2 * stream, "s",
         "memcpy of the " + num(bytes / 1048576.0, 1) +
             " MiB of RGB eigenimages and mean: " + secondsText(stream) + " s");
    goal("CPU relight, 8 lights <= 2x streaming the eigenimages", f8, 2 * stream, "s",
         "lights summed in coefficient space: " + secondsText(f8) + " s vs " + secondsText(f1) +
             " s for one light");
    for (const FrameTimes& f : c.frameTimes)
        goal("CPU relight 512^2, 8 lights, stored domain, " + f.interpolation + " <= 4 ms",
             f.eightLights, 0.004, "s",
             "section 6 (frame_time): one light change, synthetic k 9, 48 samples; CPU time " +
                 num(1e3 * f.cpuEight, 2) + " ms over the threads");
    for (const FrameRow& r : c.frameRows)
        goal("CPU relight " + std::to_string(r.size) + "^2 synthetic, " + std::to_string(r.lights) +
                 " light(s) <= 2x memcpy",
             r.seconds, 2 * r.stream, "s", "section 6");

    BenchTable t{"goals", {"goal", "measured", "limit", "measured_over_limit", "met", "how"}, {}};
    for (const auto& g : c.goals)
        t.add({g.name, g.measured, g.limit, g.ratio, g.met ? "yes" : "NO", g.note});
    c.table(t, "Measured in this run on " + label + ", " +
                   std::to_string(resolveThreads(c.threads)) + " threads.");
    return Status::ok();
}

// --- output -----------------------------------------------------------------------------------
bool isNumber(const std::string& s) {
    if (s.empty())
        return false;
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    return end && *end == '\0' && std::isfinite(v);
}

std::string benchJson(const Context& c) {
    Json j;
    j["data"] = {{"source", c.dataLabel},       {"images", c.data.count()},
                 {"width", c.data.stack.width}, {"height", c.data.stack.height},
                 {"quick", c.plan.quick},       {"threads", resolveThreads(c.threads)}};
    j["relume"] = {{"profile", profileName(c.defaults.profile)},
                   {"quality", c.defaults.quality},
                   {"k", c.defaults.k},
                   {"rate_eigen", c.defaults.rates.eigen},
                   {"rate_coeff", c.defaults.rates.coeff},
                   {"rate_mean", c.defaults.rates.mean},
                   {"bundle_bytes", c.relume.stats.bundleBytes},
                   {"ratio", c.relume.stats.ratio},
                   {"psnr", c.relume.stats.metrics.psnr},
                   {"encode_seconds", c.relumeSeconds}};
    j["ffmpeg"] = {{"found", c.ffmpeg.found},
                   {"x264", c.ffmpeg.x264},
                   {"x265", c.ffmpeg.x265},
                   {"version", c.ffmpeg.version}};
    if (c.codec.ran) {
        const CodecSummary& s = c.codec;
        Json codec = {{"default_curve", s.defaultCurve},
                      {"rd_honours_quality", s.rdHonoursQuality},
                      {"default_setting", s.defaultSetting},
                      {"default_bytes", s.defaultBytes},
                      {"default_psnr", s.defaultPsnr},
                      {"default_ratio", s.defaultRatio},
                      {"x265_strongest", s.strongest},
                      {"nn_path_degrees", s.nnPathDegrees},
                      {"theta_path_degrees", s.thetaPathDegrees},
                      {"source_file_bytes", s.sourceBytes},
                      {"bundle_over_files",
                       s.sourceBytes ? double(s.defaultBytes) / double(s.sourceBytes) : 0.0}};
        codec["vs_x265"] = cmpJson(s.vsX265);
        codec["paper_vs_x265"] = cmpJson(s.paperVsX265);
        codec["vs_paper"] = cmpJson(s.vsPaper);
        j["codec"] = std::move(codec);
    }
    Json tables = Json::object();
    for (const BenchTable& t : c.tables) {
        Json rows = Json::array();
        for (const auto& r : t.rows) {
            Json row = Json::object();
            for (size_t i = 0; i < t.columns.size() && i < r.size(); ++i) {
                if (isNumber(r[i]))
                    row[t.columns[i]] = std::strtod(r[i].c_str(), nullptr);
                else
                    row[t.columns[i]] = r[i];
            }
            rows.push_back(std::move(row));
        }
        tables[t.name] = std::move(rows);
    }
    j["tables"] = std::move(tables);
    Json& seconds = j["section_seconds"] = Json::object();
    for (const auto& [k, v] : c.seconds)
        seconds[k] = v;
    return jsonText(j);
}

// The 1-minute load average: other jobs on the cores inflate every timing of the run.
std::string loadAverage() {
    std::ifstream f("/proc/loadavg");
    std::string v;
    if (!(f >> v))
        return "unknown";
    return v;
}

int usage(const std::string& m) {
    std::fprintf(stderr, "relume-cli bench: %s (see relume-cli --help)\n", m.c_str());
    return 2;
}

int failure(const Status& s) {
    std::fprintf(stderr, "relume-cli bench: %s\n", s.message().c_str());
    return 1;
}

// One run of the bench: what cmdBench parsed.
struct RunConfig {
    Plan plan;
    int threads = 0;
    std::vector<std::string> only; // empty: every section
    bool keepTemp = false;
    std::string x265Cache; // --x265-cache DIR: x265 points kept between runs
};

// The bench on one data set (INPUT empty or "sample": the sample scene) into outDir. Fills
// `summary` with section 7's figures when it ran. Returns the exit status.
// `bench BUNDLE --only frame_rate`: the frame-time table on the bundle and the synthetic model.
int runBundleFrameTimes(Context& c, bool print) {
    const Model& m = *c.inputModel;
    c.report = "# Relume benchmark\n\nData: " + c.dataLabel + " (" + std::to_string(m.count) +
               " light samples, " + std::to_string(m.layout.width) + "x" +
               std::to_string(m.layout.height) + ", " + std::to_string(m.components()) +
               " components). Threads: " + std::to_string(resolveThreads(c.threads)) + ".\n";
    c.section("6. Relighting frame rate");
    const auto t0 = Clock::now();
    if (Status s = runFrameTimes(c); !s)
        return failure(s);
    c.seconds["frame_rate"] = since(t0);
    for (const BenchTable& t : c.tables)
        if (Status s =
                writeTextFileAtomic((fs::path(c.outDir) / (t.name + ".csv")).string(), t.csv());
            !s)
            return failure(s);
    if (Status s = writeTextFileAtomic((fs::path(c.outDir) / "report.md").string(), c.report); !s)
        return failure(s);
    std::error_code ec;
    fs::remove_all(c.tmpDir, ec);
    if (print) {
        std::fputs(c.report.c_str(), stdout);
        std::printf("\nwrote %s/report.md, %zu CSV tables\n", c.outDir.c_str(), c.tables.size());
    }
    return 0;
}

int runBench(const RunConfig& cfg, const std::string& input, const std::string& outDir, bool print,
             CodecSummary* summary) {
    Context c;
    c.plan = cfg.plan;
    c.threads = cfg.threads;
    c.x265Cache = cfg.x265Cache;
    c.outDir = outDir;
    std::error_code ec;
    fs::create_directories(c.outDir, ec);
    if (ec || !fs::is_directory(c.outDir))
        return failure(Status::error(ErrorCode::IoError, c.outDir + ": cannot create folder"));
    c.tmpDir = (fs::path(c.outDir) / "tmp").string();
    fs::create_directories(c.tmpDir, ec);

    const auto tAll = Clock::now();
    const std::string loadStart = loadAverage();
    auto t0 = Clock::now();
    std::string inputLp;
    // A bundle as INPUT: only the frame time is measured, on it (nothing to encode).
    const bool bundleInput = !input.empty() && fs::path(input).extension() == ".relume";
    if (bundleInput) {
        if (cfg.only != std::vector<std::string>{"frame_rate"})
            return usage("a bundle as INPUT (" + input + ") takes --only frame_rate");
        auto m = loadBundle(input, c.threads);
        if (!m)
            return failure(m.status());
        c.inputModel = std::move(*m);
        c.dataLabel = "bundle " + input;
    } else if (!input.empty() && input != "sample") {
        auto lp = findLightFile(input);
        if (!lp)
            return failure(lp.status());
        inputLp = *lp;
        LoadOptions lo;
        lo.threads = c.threads;
        auto d = loadDataSet(inputLp, lo);
        if (!d)
            return failure(d.status());
        c.data = std::move(*d);
        c.dataLabel = inputLp;
    } else {
        c.data = makeSampleDataSet(c.plan.sample);
        c.scene = std::make_unique<SampleScene>(c.plan.sample.width, c.plan.sample.height);
        c.dataLabel = "sample scene " + std::to_string(c.plan.sample.width) + "x" +
                      std::to_string(c.plan.sample.height) + ", " +
                      std::to_string(c.plan.sample.thetaCount) + " x " +
                      std::to_string(c.plan.sample.phiCount) + " lights";
    }
    c.prepareSeconds = since(t0);
    if (bundleInput)
        return runBundleFrameTimes(c, print);
    if (c.data.count() < 2)
        return failure(Status::error(ErrorCode::BadInput, "the bench needs at least 2 images"));
    c.defaults.threads = c.threads;
    c.paper = c.defaults;
    c.paper.profile = Profile::Paper;
    c.paper.k = 9; // the method's suggestion (the Rd default is a cap of 32)
    c.ffmpeg = probeFfmpeg();

    // The method's suggested setting: the reference every section compares with.
    t0 = Clock::now();
    auto enc = encodeDataSet(c.data, c.defaults);
    if (!enc)
        return failure(enc.status());
    c.relume = std::move(*enc);
    c.relumeSeconds = since(t0);
    c.relumeBundle = (fs::path(c.tmpDir) / "relume.relume").string();
    if (Status s = writeFileAtomic(c.relumeBundle, c.relume.bundle); !s)
        return failure(s);

    c.report = "# Relume benchmark\n\n";
    c.report += "Data: " + c.dataLabel + " (" + std::to_string(c.data.count()) + " images, " +
                std::to_string(c.data.stack.width) + "x" + std::to_string(c.data.stack.height) +
                ", " + num(c.inputBytes() / 1048576.0, 1) +
                " MiB at 8 bits). Mode: " + (c.plan.quick ? "--quick" : "full") +
                ". Threads: " + std::to_string(resolveThreads(c.threads)) +
                ". ffmpeg: " + (c.ffmpeg.found ? c.ffmpeg.version : std::string("not found")) +
                ".\n\n";
    c.report += "Relume at the encoder's defaults (" + settingsText(c.defaults) + ", mean rank " +
                num(c.relume.stats.meanRank, 2) + "): " + integer(c.relume.stats.bundleBytes) +
                " bytes, ratio " + num(c.relume.stats.ratio, 1) + ":1, PSNR " +
                num(c.relume.stats.metrics.psnr, 2) + " dB, encode " +
                secondsText(c.relumeSeconds) +
                " s (with evaluation). PSNR everywhere: 8-bit "
                "images against the 8-bit input, peak 255, over all images and RGB channels.\n";

    struct Step {
        const char* name;
        std::function<Status()> run;
    };
    const std::vector<Step> steps = {
        {"components", [&] { return runComponents(c); }},
        {"stage_rates", [&] { return runStageRates(c); }},
        {"rate_distortion", [&] { return runRateDistortion(c); }},
        {"run_time", [&] { return runRunTime(c); }},
        {"peers", [&] { return runPeers(c); }},
        {"frame_rate", [&] { return runFrameRate(c); }},
        {"codec", [&] { return runCodec(c); }},
        {"heldout", [&] { return runHeldout(c); }},
        {"goals", [&] { return runGoals(c, inputLp); }},
        {"large",
         [&]() -> Status { // app/cli/bench_large.cpp; only with --only large
             LargeCaseOptions lo;
             lo.size = c.plan.largeSize > 0 ? c.plan.largeSize : c.plan.quick ? 1024 : 4096;
             lo.budget = lo.size >= 2048 ? uint64_t(2) << 30 : uint64_t(256) << 20;
             lo.tmpDir = c.tmpDir;
             lo.threads = c.threads;
             lo.runs = c.plan.quick ? 2 : 3;
             auto r = runLargeCase(lo);
             if (!r)
                 return r.status();
             c.section("Large case: out-of-core encode and a tiled bundle");
             c.table(r->table, r->text);
             return Status::ok();
         }},
    };
    // Everything measured so far is written after each section: a long run that fails late
    // (or is stopped) keeps its figures.
    auto writeOutputs = [&](const std::string& report) -> Status {
        for (const BenchTable& t : c.tables)
            RELUME_TRY(
                writeTextFileAtomic((fs::path(c.outDir) / (t.name + ".csv")).string(), t.csv()));
        RELUME_TRY(writeTextFileAtomic((fs::path(c.outDir) / "bench.json").string(), benchJson(c)));
        return writeTextFileAtomic((fs::path(c.outDir) / "report.md").string(), report);
    };
    std::vector<Step> run;
    for (const Step& s : steps)
        if ((cfg.only.empty() && std::string(s.name) != "large") ||
            std::find(cfg.only.begin(), cfg.only.end(), s.name) != cfg.only.end())
            run.push_back(s);
    for (size_t i = 0; i < run.size(); ++i) {
        const Step& s = run[i];
        t0 = Clock::now();
        Status st = s.run();
        c.seconds[s.name] = since(t0);
        std::fprintf(stderr, "bench:   %s took %.1f s\n", s.name, c.seconds[s.name]);
        if (!st)
            return failure(st);
        if (i + 1 < run.size())
            if (Status w = writeOutputs(c.report + "\n(incomplete: the run continues with " +
                                        run[i + 1].name + ")\n");
                !w)
                return failure(w);
    }
    c.seconds["total"] = since(tAll);
    c.report += "\n## Run\n\nLoad average (1 min) at the start " + loadStart + ", at the end " +
                loadAverage() + " on " + std::to_string(hardwareThreads()) +
                " cores: above the core count, other jobs shared the cores and every time above "
                "is inflated by about that factor.\n\nSections took (s): ";
    for (const auto& [k, v] : c.seconds)
        c.report += k + " " + secondsText(v) + ", ";
    c.report += "data preparation " + secondsText(c.prepareSeconds) + ".\n";
    if (Status w = writeOutputs(c.report); !w)
        return failure(w);
    if (!cfg.keepTemp)
        fs::remove_all(c.tmpDir, ec);
    if (summary) {
        *summary = c.codec;
        summary->dataLabel = c.dataLabel;
        summary->images = c.data.count();
        summary->width = c.data.stack.width;
        summary->height = c.data.stack.height;
    }
    if (print) {
        std::fputs(c.report.c_str(), stdout);
        std::printf("\nwrote %s/report.md, %zu CSV tables, %zu plots, bench.json in %.1f s\n",
                    c.outDir.c_str(), c.tables.size(), c.plots.size(), c.seconds["total"]);
    }
    return 0;
}

// A folder name for an input of a several-inputs run: the capture's folder, or "sample".
std::string inputSlug(const std::string& input) {
    if (input.empty() || input == "sample")
        return "sample";
    fs::path p = fs::path(input).lexically_normal();
    if (p.filename().empty())
        p = p.parent_path();
    std::error_code ec;
    if (fs::is_regular_file(p, ec))
        p = p.parent_path().filename().empty() ? p.stem() : p.parent_path();
    std::string s = p.filename().string();
    for (char& ch : s)
        if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-' && ch != '_' && ch != '.')
            ch = '_';
    return s.empty() || s == "." || s == ".." ? "input" : s;
}

// The several-inputs summary: section 7's headline figures, one row per data set.
int writeSummary(const std::string& outDir, const std::vector<std::string>& slugs,
                 const std::vector<CodecSummary>& rows, bool quick, double seconds) {
    BenchTable t{"codec_summary",
                 {"data", "images", "size", "default_bytes", "default_psnr_db", "default_ratio",
                  "x265_strongest", "x265_ratio_at_psnr", "ratio_gain", "bd_rate_pchip_pct",
                  "bd_rate_cubic_pct", "bd_psnr_range_db", "paper_bd_rate_vs_x265_pct",
                  "default_bd_rate_vs_paper_pct", "source_file_bytes", "bundle_over_files",
                  "quarter_of_files_met", "default_curve"},
                 {}};
    Json j;
    j["quick"] = quick;
    Json datasets = Json::array();
    for (size_t i = 0; i < rows.size(); ++i) {
        const CodecSummary& r = rows[i];
        const bool files = r.sourceBytes > 0;
        const double overFiles = files ? double(r.defaultBytes) / double(r.sourceBytes) : NAN;
        t.add({slugs[i], std::to_string(r.images),
               std::to_string(r.width) + "x" + std::to_string(r.height), integer(r.defaultBytes),
               num(r.defaultPsnr, 2), num(r.defaultRatio, 2), r.strongest,
               r.vsX265.matched ? num(r.vsX265.refRatio, 2) : "",
               r.vsX265.matched ? num(r.vsX265.gain, 3) : "",
               r.vsX265.bdOk ? pctCell(r.vsX265.bdPchip) : "", pctCell(r.vsX265.bdCubic),
               r.vsX265.bdOk ? num(r.vsX265.psnrLo, 1) + ".." + num(r.vsX265.psnrHi, 1) : "",
               r.paperVsX265.bdOk ? pctCell(r.paperVsX265.bdPchip) : "",
               r.vsPaper.bdOk ? pctCell(r.vsPaper.bdPchip) : "",
               files ? integer(r.sourceBytes) : "", files ? num(overFiles, 4) : "",
               files ? (overFiles <= 0.25 ? "yes" : "NO") : "", r.defaultCurve});
        Json d = {{"name", slugs[i]},
                  {"source", r.dataLabel},
                  {"images", r.images},
                  {"width", r.width},
                  {"height", r.height},
                  {"codec_ran", r.ran},
                  {"default_curve", r.defaultCurve},
                  {"default_setting", r.defaultSetting},
                  {"default_bytes", r.defaultBytes},
                  {"default_psnr", r.defaultPsnr},
                  {"default_ratio", r.defaultRatio},
                  {"x265_strongest", r.strongest},
                  {"source_file_bytes", r.sourceBytes},
                  {"bundle_over_files", files ? overFiles : 0.0}};
        d["vs_x265"] = cmpJson(r.vsX265);
        d["paper_vs_x265"] = cmpJson(r.paperVsX265);
        d["vs_paper"] = cmpJson(r.vsPaper);
        datasets.push_back(std::move(d));
    }
    j["datasets"] = std::move(datasets);
    j["seconds"] = seconds;
    std::string md = "# Relume benchmark: several data sets\n\n";
    md += std::string("Mode: ") + (quick ? "--quick" : "full") +
          ". Each data set's own report, tables and plots are in its folder (`" +
          (slugs.empty() ? std::string("NAME") : slugs.front()) +
          "/report.md`, section 7 and `codec_rd.png`). Figures of the default Relume setting "
          "against the strongest x265 variant (4:4:4 RGB, CRF swept): BD-rate (PCHIP of "
          "log(bytes) against PSNR over the common PSNR range; negative: Relume needs fewer "
          "bytes), ratio_gain = x265's bytes at Relume's default PSNR over Relume's bytes "
          "(above 1: Relume is smaller), and the default bundle against the capture's own image "
          "files (goal: at most 1/4).\n\n";
    md += t.markdown() + "\n(`codec_summary.csv`)\n\n";
    for (const std::string& s : slugs)
        md += "![" + s + "](" + s + "/codec_rd.png)\n\n";
    md += "Took " + secondsText(seconds) + " s.\n";
    Status st = writeTextFileAtomic((fs::path(outDir) / "codec_summary.csv").string(), t.csv());
    if (st)
        st = writeTextFileAtomic((fs::path(outDir) / "bench.json").string(), jsonText(j));
    if (st)
        st = writeTextFileAtomic((fs::path(outDir) / "report.md").string(), md);
    if (!st)
        return failure(st);
    std::fputs(md.c_str(), stdout);
    return 0;
}

} // namespace

int cmdBench(const std::vector<std::string>& argv) {
    Args a(argv, {"--quick", "--keep-temp"},
           {"-o", "--output", "--threads", "--size", "--theta", "--phi", "--only", "--x265-presets",
            "--x265-tunes", "--x265-cache", "--large-size"});
    RunConfig cfg;
    cfg.plan = makePlan(a.has("--quick"));
    cfg.keepTemp = a.has("--keep-temp");
    cfg.x265Cache = a.get("--x265-cache");
    int size = cfg.plan.sample.width;
    if (!a.ok() || !a.getInt("--threads", cfg.threads, 0, 256) ||
        !a.getInt("--size", size, 16, 8192) ||
        !a.getInt("--theta", cfg.plan.sample.thetaCount, 2, 200) ||
        !a.getInt("--phi", cfg.plan.sample.phiCount, 2, 200) ||
        !a.getInt("--large-size", cfg.plan.largeSize, 256, 8192))
        return usage(a.error());
    cfg.plan.sample.width = cfg.plan.sample.height = size;
    auto splitList = [](const std::string& list) {
        std::vector<std::string> items;
        std::string item;
        for (size_t p = 0; p <= list.size(); ++p) {
            if (p == list.size() || list[p] == ',') {
                items.push_back(item);
                item.clear();
            } else {
                item += list[p];
            }
        }
        return items;
    };
    // --only a,b: run only these sections (for long runs and development).
    const std::vector<std::string> sectionNames = {
        "components", "stage_rates", "rate_distortion", "run_time", "peers",
        "frame_rate", "codec",       "heldout",         "goals",    "large"};
    if (a.has("--only")) {
        for (const std::string& item : splitList(a.get("--only"))) {
            if (std::find(sectionNames.begin(), sectionNames.end(), item) == sectionNames.end())
                return usage("--only takes sections among components, stage_rates, "
                             "rate_distortion, run_time, peers, frame_rate, codec, heldout, "
                             "goals, large; got '" +
                             item + "'");
            cfg.only.push_back(item);
        }
    }
    // --x265-presets slow,medium and --x265-tunes none,psnr: section 7's x265 variants (each in
    // both frame orders).
    static const char* kPresets[] = {"ultrafast", "superfast", "veryfast", "faster",  "fast",
                                     "medium",    "slow",      "slower",   "veryslow"};
    if (a.has("--x265-presets")) {
        cfg.plan.x265Presets.clear();
        for (const std::string& p : splitList(a.get("--x265-presets"))) {
            if (std::find_if(std::begin(kPresets), std::end(kPresets),
                             [&](const char* k) { return p == k; }) == std::end(kPresets))
                return usage("--x265-presets takes x265 presets (slow, medium, ...); got '" + p +
                             "'");
            cfg.plan.x265Presets.push_back(p);
        }
    }
    if (a.has("--x265-tunes")) {
        cfg.plan.x265Tunes.clear();
        for (const std::string& t : splitList(a.get("--x265-tunes"))) {
            if (t != "none" && t != "psnr" && t != "ssim" && t != "grain")
                return usage("--x265-tunes takes none, psnr, ssim or grain; got '" + t + "'");
            cfg.plan.x265Tunes.push_back(t == "none" ? std::string() : t);
        }
    }
    // The default quality is a point of the Rd curve.
    if (std::find(cfg.plan.rdQualities.begin(), cfg.plan.rdQualities.end(),
                  EncodeSettings{}.quality) == cfg.plan.rdQualities.end()) {
        cfg.plan.rdQualities.push_back(EncodeSettings{}.quality);
        std::sort(cfg.plan.rdQualities.begin(), cfg.plan.rdQualities.end());
    }
    const std::string outDir = a.get("-o", a.get("--output"));
    if (outDir.empty())
        return usage("missing -o DIR");
    const std::vector<std::string>& inputs = a.positional();
    if (inputs.size() <= 1)
        return runBench(cfg, inputs.empty() ? std::string() : inputs[0], outDir, true, nullptr);

    // Several inputs ("sample" is the sample scene): one folder each, then the summary.
    const auto t0 = Clock::now();
    std::vector<std::string> slugs;
    for (const std::string& in : inputs) {
        std::string s = inputSlug(in), base = s;
        for (int n = 2; std::find(slugs.begin(), slugs.end(), s) != slugs.end(); ++n)
            s = base + "_" + std::to_string(n);
        slugs.push_back(s);
    }
    std::error_code ec;
    fs::create_directories(outDir, ec);
    if (ec || !fs::is_directory(outDir))
        return failure(Status::error(ErrorCode::IoError, outDir + ": cannot create folder"));
    std::vector<CodecSummary> rows(inputs.size());
    for (size_t i = 0; i < inputs.size(); ++i) {
        std::fprintf(stderr, "bench: data set %zu of %zu: %s -> %s/%s\n", i + 1, inputs.size(),
                     inputs[i].c_str(), outDir.c_str(), slugs[i].c_str());
        const int rc =
            runBench(cfg, inputs[i], (fs::path(outDir) / slugs[i]).string(), false, &rows[i]);
        if (rc != 0)
            return rc;
    }
    return writeSummary(outDir, slugs, rows, cfg.plan.quick, since(t0));
}

} // namespace relume::cli
