#include "relume/bench_frame.h"

#include "relume/bench_sweeps.h"
#include "relume/relight.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <time.h>

namespace relume {

namespace {

double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double cpuSeconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// The lights of run r: the bench's lights turned about the view axis by a few degrees per run,
// so that every frame is a light change.
std::vector<Light> movedLights(const std::vector<Light>& base, int run) {
    std::vector<Light> out = base;
    const double a = 0.05 * run, c = std::cos(a), s = std::sin(a);
    for (Light& l : out)
        l.dir = Eigen::Vector3d(c * l.dir.x() - s * l.dir.y(), s * l.dir.x() + c * l.dir.y(),
                                l.dir.z());
    return out;
}

} // namespace

std::vector<FrameTimes> measureFrameTimes(const Model& model, int threads, int runs) {
    std::vector<FrameTimes> out;
    for (bool kernel : {false, true}) {
        Model m = model;
        FrameTimes t;
        t.interpolation = kernel ? "kernel" : "piecewise";
        if (!kernel) {
            m.interpolation = InterpolationParams{};
        } else if (m.interpolation.kind != InterpolationParams::Kind::Kernel) {
            m.interpolation.kind = InterpolationParams::Kind::Kernel;
            m.interpolation.trendTerms = 9;
            m.interpolation.width = 0.3;
            m.interpolation.lambda = 1e-3;
            m.interpolation.blend.clear();
        }
        if (kernel) {
            char buf[128];
            std::snprintf(buf, sizeof buf, "width %.3g; ridge %.3g; %d-term trend%s",
                          m.interpolation.width, m.interpolation.lambda, m.interpolation.trendTerms,
                          m.interpolation.blend.empty() ? "" : "; blended");
            t.kernelSetting = buf;
        }
        const RelightEngine engine(std::make_shared<const Model>(std::move(m)));
        t.kernelActive = engine.interpolator().isKernel();
        for (int n : {1, 8}) {
            const std::vector<Light> base = benchLights(engine.model(), n, false, 99);
            ImageF frame;                         // reused from frame to frame, as a viewer does
            engine.relight(base, frame, threads); // warm: pages, tables, the pool's threads
            double best = INFINITY, bestCombine = 0, bestCpu = INFINITY;
            for (int r = 0; r < std::max(1, runs); ++r) {
                const std::vector<Light> lights = movedLights(base, r + 1);
                const double c0 = cpuSeconds();
                const auto t0 = std::chrono::steady_clock::now();
                const LightCombination comb = engine.combine(lights);
                const double combine = secondsSince(t0);
                engine.render(comb, frame, threads);
                const double sec = secondsSince(t0);
                bestCpu = std::min(bestCpu, cpuSeconds() - c0);
                if (sec < best) {
                    best = sec;
                    bestCombine = combine;
                }
            }
            (n == 1 ? t.oneLight : t.eightLights) = best;
            (n == 1 ? t.combineOne : t.combineEight) = bestCombine;
            (n == 1 ? t.cpuOne : t.cpuEight) = bestCpu;
        }
        out.push_back(t);
    }
    return out;
}

std::string frameTimesText(const FrameTimes& t) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "1 light %.3f ms (combine %.3f, cpu %.3f), 8 lights %.3f ms (combine %.3f, cpu "
                  "%.3f), %.3f ms per added light",
                  1e3 * t.oneLight, 1e3 * t.combineOne, 1e3 * t.cpuOne, 1e3 * t.eightLights,
                  1e3 * t.combineEight, 1e3 * t.cpuEight, 1e3 * t.perAddedLight());
    return buf;
}

} // namespace relume
