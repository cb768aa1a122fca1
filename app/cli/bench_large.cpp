#include "bench_large.h"
#include "bench_studio_open.h"

#include "relume/image_io.h"
#include "relume/light_file.h"
#include "relume/parallel.h"
#include "relume/relight.h"
#include "relume/sample_scene.h"
#include "relume/tiled_bundle.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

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

std::string mib(uint64_t b) {
    return fmt("%.1f MiB", double(b) / 1048576.0);
}

} // namespace

Result<LargeCaseResult> runLargeCase(const LargeCaseOptions& o) {
    LargeCaseResult out;
    const std::string dir = (fs::path(o.tmpDir) / "large_input").string();
    SampleSceneOptions so;
    so.width = so.height = o.size;
    so.thetaCount = o.theta;
    so.phiCount = o.phi;
    const auto tr = Clock::now();
    RELUME_TRY(writeSampleDataSet(dir, so));
    const double renderSeconds = since(tr);
    const std::string lp = (fs::path(dir) / "lights.lp").string();
    auto entries = parseLightFile(lp);
    if (!entries)
        return entries.status();
    const int m = int(entries->size());
    const uint64_t stackBytes = uint64_t(m) * o.size * o.size * 3;

    // The floor: decoding every image once (warm cache: the render just wrote them), in
    // parallel, nothing kept.
    double floor = 1e300;
    for (int run = 0; run < 2; ++run) {
        const auto t0 = Clock::now();
        std::vector<Status> st(static_cast<size_t>(m));
        parallelFor(m, o.threads, [&](int i, int) {
            auto img = readImage((*entries)[size_t(i)].path);
            if (!img)
                st[size_t(i)] = img.status();
        });
        for (const Status& s : st)
            RELUME_TRY(s);
        floor = std::min(floor, since(t0));
    }

    const std::string bundle = (fs::path(o.tmpDir) / "large.relume").string();
    const Child enc = runChild({"relume-cli", "encode", lp, "-o", bundle, "--tile",
                                std::to_string(o.tile), "--memory", std::to_string(o.budget),
                                "--threads", std::to_string(resolveThreads(o.threads))},
                               (fs::path(o.tmpDir) / "large_encode.log").string());
    if (!enc.ok)
        return Status::error(ErrorCode::Internal, "large encode failed: " + enc.error);
    const Child idle =
        runChild({"relume-cli", "--version"}, (fs::path(o.tmpDir) / "large_idle.log").string());

    // Open, overview, first relit frame; then one 1920x1080 viewport at full resolution.
    Light light;
    light.dir = Eigen::Vector3d(0.4, 0.3, 0.87).normalized();
    double firstFrame = 1e300, viewport = 1e300, openSeconds = 0, overviewSeconds = 0;
    uint64_t viewportBytes = 0, fileBytes = 0;
    int viewportTiles = 0, ovW = 0, ovH = 0;
    const int vw = std::min(1920, o.size), vh = std::min(1080, o.size);
    const int vx = (o.size - vw) / 2, vy = (o.size - vh) / 2;
    for (int run = 0; run < o.runs; ++run) {
        const auto t0 = Clock::now();
        auto reader = TiledBundleReader::open(bundle);
        if (!reader)
            return reader.status();
        const double opened = since(t0);
        auto ov = (*reader)->overview(o.threads);
        if (!ov)
            return ov.status();
        const double decoded = since(t0);
        ovW = ov->layout.width;
        ovH = ov->layout.height;
        RelightEngine engine(std::make_shared<const Model>(std::move(*ov)));
        ImageF frame;
        engine.relight(std::span<const Light>(&light, 1), frame, o.threads);
        const double first = since(t0);
        if (first < firstFrame) {
            firstFrame = first;
            openSeconds = opened;
            overviewSeconds = decoded - opened;
        }
        const uint64_t before = (*reader)->bytesRead();
        const auto t1 = Clock::now();
        int ox = 0, oy = 0;
        auto region = (*reader)->region(vx, vy, vw, vh, ox, oy, o.threads);
        if (!region)
            return region.status();
        RelightEngine full(std::make_shared<const Model>(std::move(*region)));
        ImageF big;
        full.relight(std::span<const Light>(&light, 1), big, o.threads);
        viewport = std::min(viewport, since(t1));
        viewportBytes = (*reader)->bytesRead() - before;
        viewportTiles = int((*reader)->tilesIn(vx, vy, vw, vh).size());
        fileBytes = (*reader)->index().fileBytes;
    }

    const double ratio = enc.seconds / floor;
    const double overBudget = double(enc.peakBytes) / double(o.budget);
    BenchTable& t = out.table;
    t = {"large", {"figure", "measured", "target", "met", "how"}, {}};
    t.add({"stack",
           std::to_string(m) + " images of " + std::to_string(o.size) + "^2, " + mib(stackBytes) +
               " at 8 bits",
           "", "", "sample scene rendered in " + fmt("%.1f s", renderSeconds)});
    t.add({"encode peak RSS", mib(enc.peakBytes), "<= " + mib(uint64_t(o.budget * 1.1)),
           enc.peakBytes <= uint64_t(o.budget * 1.1) ? "yes" : "NO",
           "--memory " + mib(o.budget) + "; wait4 ru_maxrss of the child; the program alone (" +
               "relume-cli --version) " + mib(idle.peakBytes) + "; " + fmt("%.2f", overBudget) +
               " of the budget"});
    t.add({"encode wall time", fmt("%.2f s", enc.seconds),
           "<= 2x decode " + fmt("%.2f s", 2 * floor), ratio <= 2 ? "yes" : "NO",
           fmt("%.2f", ratio) + " x decoding the PNGs once (" + fmt("%.2f s", floor) +
               ", in parallel, nothing kept); `relume-cli encode --tile " + std::to_string(o.tile) +
               "` in a child process"});
    t.add({"first relit frame (overview)", fmt("%.1f ms", firstFrame * 1000), "<= 100 ms",
           firstFrame <= 0.1 ? "yes" : "NO",
           "open (header + index " + fmt("%.1f ms", openSeconds * 1000) + "), decode the " +
               std::to_string(ovW) + "x" + std::to_string(ovH) + " overview (" +
               fmt("%.1f ms", overviewSeconds * 1000) + "), relight 1 light; best of " +
               std::to_string(o.runs)});
    // The same in the studio: File > Open to the overview relit on screen.
    const StudioOpen open = runStudioOpenBench(bundle, o.runs);
    t.add({"studio: open to first relit frame", open.ok ? fmt("%.1f ms", open.bestMs) : "n/a",
           "<= 100 ms", open.ok ? (open.bestMs <= 100 ? "yes" : "NO") : "",
           open.ok ? "relume --bench-open: openPath in a 1366x768 window to the " + open.shown +
                         " overview relit on screen (" + open.renderer +
                         (open.underXvfb ? ", under Xvfb" : "") + "); first open " +
                         fmt("%.1f ms", open.firstMs) + ", best of " + std::to_string(o.runs)
                   : open.why});
    t.add({"1920x1080 viewport at full resolution", fmt("%.1f ms", viewport * 1000), "", "",
           "read and decode its " + std::to_string(viewportTiles) + " tiles (" +
               mib(viewportBytes) + " of the " + mib(fileBytes) +
               " file), join, relight 1 light; best of " + std::to_string(o.runs)});
    out.text = "A " + std::to_string(o.size) + "^2 sample stack under " + std::to_string(m) +
               " lights, encoded into a tiled bundle (" + std::to_string(o.tile) +
               " px tiles) under --memory " + mib(o.budget) + ", then opened as a viewer would.";
    return out;
}

Child runChild(std::vector<std::string> args, const std::string& logPath) {
    Child r;
    std::vector<char*> argv;
    for (auto& a : args)
        argv.push_back(a.data());
    argv.push_back(nullptr);
    std::fflush(nullptr);
    const auto t0 = Clock::now();
    const pid_t pid = fork();
    if (pid < 0) {
        r.error = "fork failed";
        return r;
    }
    if (pid == 0) {
        FILE* log = std::fopen(logPath.c_str(), "w");
        if (log) {
            dup2(fileno(log), 1);
            dup2(fileno(log), 2);
        }
        execv("/proc/self/exe", argv.data());
        _exit(127);
    }
    int status = 0;
    struct rusage ru {};
    if (wait4(pid, &status, 0, &ru) < 0) {
        r.error = "wait4 failed";
        return r;
    }
    r.seconds = since(t0);
    r.peakBytes = uint64_t(ru.ru_maxrss) * 1024;
    r.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    if (!r.ok)
        r.error =
            "exited with status " + std::to_string(WEXITSTATUS(status)) + " (" + logPath + ")";
    return r;
}

} // namespace relume::cli
