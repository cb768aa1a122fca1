// Cost of the kernel interpolation over light directions at up to 1000 samples: the encode-time
// choice (chooseInterpolation: leave-one-out over widths, ridges and trend sizes) and one light
// change of the CPU engine at 512x512, k = 9, in kernel mode. Not part of the test suite; build
// the libraries (ninja -C build relume_core_tests), then from the repository root:
// clang-format off
//   g++ -std=c++20 -O3 -DNDEBUG -DEIGEN_DONT_PARALLELIZE -Icore/include -Iapp/bench/include -isystem /usr/include/eigen3 tests/core/bench/kernel_interp_bench.cpp build/app/bench/librelume_bench.a build/core/librelume_core.a -lOpenImageIO -lOpenImageIO_Util -lz -pthread -o /tmp/kernel_interp_bench
//   /tmp/kernel_interp_bench choose 100 400 700 1000   # chooseInterpolation, CPU and wall seconds
//   /tmp/kernel_interp_bench frame 1000                # one light change, 512^2, k = 9
//   /tmp/kernel_interp_bench bundle B.relume           # the encoder's choice on B, a light change
// clang-format on
#include "relume/bench_sweeps.h"
#include "relume/bundle.h"
#include "relume/direction_interpolator.h"
#include "relume/light_grid.h"
#include "relume/model.h"
#include "relume/relight.h"

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <time.h>

using namespace relume;

namespace {

double cpuSeconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double wallSeconds() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

// Scattered dome-like directions: uniform over the cap theta < 75 degrees, jittered.
std::vector<Eigen::Vector3d> dome(int n, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    const double maxTheta = 75.0 * std::numbers::pi / 180.0;
    std::vector<Eigen::Vector3d> dirs;
    while (int(dirs.size()) < n) {
        const double z = std::cos(maxTheta) + (1 - std::cos(maxTheta)) * u(rng);
        const double phi = 2 * std::numbers::pi * u(rng);
        const double r = std::sqrt(1 - z * z);
        dirs.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
    }
    return dirs;
}

// A realistic Gram matrix: P random smooth functions of the direction (Gaussian bumps of random
// centres and scales 0.1 .. 0.6, a diffuse lobe each, and a little noise).
Eigen::MatrixXd smoothGram(const std::vector<Eigen::Vector3d>& dirs, int P, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::normal_distribution<double> g(0, 1);
    Eigen::MatrixXd Y(Eigen::Index(dirs.size()), P);
    for (int c = 0; c < P; ++c) {
        const Eigen::Vector3d n =
            Eigen::Vector3d(g(rng), g(rng), 2 + std::abs(g(rng))).normalized();
        const Eigen::Vector3d centre =
            Eigen::Vector3d(g(rng), g(rng), 1.5 + std::abs(g(rng))).normalized();
        const double scale = 0.1 + 0.5 * u(rng), amp = g(rng), diffuse = u(rng);
        for (size_t i = 0; i < dirs.size(); ++i)
            Y(Eigen::Index(i), c) =
                diffuse * std::max(0.0, dirs[i].dot(n)) +
                amp * std::exp(-(dirs[i] - centre).squaredNorm() / (2 * scale * scale)) +
                0.01 * g(rng);
    }
    return Y * Y.transpose();
}

int runChoose(int argc, char** argv) {
    for (int a = 2; a < argc; ++a) {
        const int n = std::atoi(argv[a]);
        const auto dirs = dome(n, 11);
        const Eigen::MatrixXd gram = smoothGram(dirs, 48, 5);
        const double c0 = cpuSeconds(), w0 = wallSeconds();
        const InterpolationParams p = chooseInterpolation(dirs, LightGrid{}, gram);
        const double cpu = cpuSeconds() - c0, wall = wallSeconds() - w0;
        std::printf("choose N=%d: cpu %.3f s, wall %.3f s; kind %s, terms %d, width %.4f, "
                    "ridge %.3g, blend %s, loo kernel %.6g, piecewise %.6g\n",
                    n, cpu, wall, p.kind == InterpolationParams::Kind::Kernel ? "kernel" : "pw",
                    p.trendTerms, p.width, p.lambda, p.blend.empty() ? "no" : "yes", p.looKernel,
                    p.looPiecewise);
        std::fflush(stdout);
    }
    return 0;
}

// A 512^2, k = 9 model over n scattered directions with random coefficients (the frame's cost
// does not depend on the content), as the bench's syntheticModel but scattered.
Model scatteredModel(int size, int n) {
    Model m = syntheticModel(size, size, 9, 1, 1, 42);
    m.count = n;
    m.directions = dome(n, 11);
    m.names.clear();
    for (int i = 0; i < n; ++i)
        m.names.push_back("s" + std::to_string(i) + ".png");
    m.grid = detectGrid(m.directions);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1, 1);
    m.coeff.resize(size_t(m.count) * m.components() * m.layout.count());
    for (float& v : m.coeff)
        v = u(rng);
    return m;
}

// One light change (combine + render), best of `runs`, the light moved before each.
void measure(const RelightEngine& engine, int runs, const char* what) {
    ImageF frame;
    std::vector<Light> lights(1);
    lights[0].dir = Eigen::Vector3d(0.3, 0.2, 0.9).normalized();
    engine.relight(lights, frame); // warm
    double bestWall = INFINITY, bestCpu = INFINITY, bestCombine = INFINITY, bestWeights = INFINITY;
    size_t entries = 0;
    for (int r = 0; r < runs; ++r) {
        const double a = 0.05 * (r + 1);
        lights[0].dir = Eigen::Vector3d(0.3 * std::cos(a) - 0.2 * std::sin(a),
                                        0.3 * std::sin(a) + 0.2 * std::cos(a), 0.9)
                            .normalized();
        const double w0 = wallSeconds(), c1 = cpuSeconds();
        const LightCombination comb = engine.combine(lights);
        const double wc = wallSeconds();
        engine.render(comb, frame);
        bestWall = std::min(bestWall, wallSeconds() - w0);
        bestCpu = std::min(bestCpu, cpuSeconds() - c1);
        bestCombine = std::min(bestCombine, wc - w0);
        const double t0 = wallSeconds();
        entries = engine.interpolator().weights(lights[0].dir).size();
        bestWeights = std::min(bestWeights, wallSeconds() - t0);
    }
    std::printf("%s: N=%d %dx%d, kernel %d, best of %d: light change %.3f ms wall (combine %.3f "
                "ms, weights alone %.3f ms, %zu entries), %.3f ms cpu (all threads)\n",
                what, engine.model().count, engine.model().layout.width,
                engine.model().layout.height, int(engine.interpolator().isKernel()), runs,
                1e3 * bestWall, 1e3 * bestCombine, 1e3 * bestWeights, entries, 1e3 * bestCpu);
    std::fflush(stdout);
}

void printSetting(const InterpolationParams& p, double cpu) {
    std::printf("setting (chosen in %.2f s cpu): kind %d terms %d width %.4f ridge %.3g blend %s, "
                "loo kernel %.6g piecewise %.6g\n",
                cpu, int(p.kind), p.trendTerms, p.width, p.lambda, p.blend.empty() ? "no" : "yes",
                p.looKernel, p.looPiecewise);
    std::fflush(stdout);
}

int runFrame(int argc, char** argv) {
    const int n = argc > 2 ? std::atoi(argv[2]) : 1000;
    const int runs = argc > 3 ? std::atoi(argv[3]) : 20;
    Model m = scatteredModel(512, n);
    // The kernel setting: what chooseInterpolation picks on a smooth gram over these directions.
    const Eigen::MatrixXd gram = smoothGram(m.directions, 48, 5);
    const double c0 = cpuSeconds();
    InterpolationParams p = chooseInterpolation(m.directions, m.grid, gram);
    printSetting(p, cpuSeconds() - c0);
    p.kind = InterpolationParams::Kind::Kernel;
    Model pm = m;
    pm.interpolation = InterpolationParams{};
    m.interpolation = p;
    measure(RelightEngine(std::make_shared<const Model>(std::move(m))), runs, "kernel");
    measure(RelightEngine(std::make_shared<const Model>(std::move(pm))), runs, "piecewise");
    return 0;
}

// A bundle (e.g. relume-cli sample --theta 25 --phi 40, encoded): the choice as the encoder
// makes it on its decoded model, then one light change with that choice (or forced kernel
// parameters when it chose piecewise: width 2.3 x the median spacing is typical) and piecewise.
int runBundle(int argc, char** argv) {
    if (argc < 3)
        return 2;
    const int runs = argc > 3 ? std::atoi(argv[3]) : 20;
    auto model = loadBundle(argv[2]);
    if (!model) {
        std::fprintf(stderr, "%s\n", model.status().message().c_str());
        return 1;
    }
    std::printf("bundle: %d lights, grid %d, k %d, components %d, domain %d\n", model->count,
                int(model->grid.isGrid), model->k, model->components(), int(model->domain));
    std::printf("bundle's own INTP: kind %d terms %d width %.4f ridge %.3g\n",
                int(model->interpolation.kind), model->interpolation.trendTerms,
                model->interpolation.width, model->interpolation.lambda);
    const double c0 = cpuSeconds(), w0 = wallSeconds();
    InterpolationParams p = chooseInterpolation(*model);
    printSetting(p, cpuSeconds() - c0);
    std::printf("choice wall %.2f s\n", wallSeconds() - w0);
    if (p.kind != InterpolationParams::Kind::Kernel || p.width <= 0) {
        p = InterpolationParams{};
        p.kind = InterpolationParams::Kind::Kernel;
        p.trendTerms = 9;
        p.width = 0.16;
        p.lambda = 1e-3;
        std::printf("forced: kernel, 9 terms, width 0.16, ridge 1e-3\n");
    }
    Model km = *model, pm = *model;
    km.interpolation = p;
    pm.interpolation = InterpolationParams{};
    measure(RelightEngine(std::make_shared<const Model>(std::move(km))), runs, "kernel");
    measure(RelightEngine(std::make_shared<const Model>(std::move(pm))), runs, "piecewise");
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    if (argc >= 2 && std::strcmp(argv[1], "choose") == 0)
        return runChoose(argc, argv);
    if (argc >= 2 && std::strcmp(argv[1], "frame") == 0)
        return runFrame(argc, argv);
    if (argc >= 2 && std::strcmp(argv[1], "bundle") == 0)
        return runBundle(argc, argv);
    std::fprintf(stderr, "usage: %s choose N... | frame [N] [runs] | bundle PATH [runs]\n",
                 argv[0]);
    return 2;
}
