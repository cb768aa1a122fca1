// Benchmark of the block PCA solvers: time per block against truncation error.
//
// Builds 1200 x 768 block matrices (30 x 40 lights, 16 x 16 pixels, Y Cr Cb mixed) of three
// kinds and prints, per solver and k, the seconds per block, the relative discarded energy
// ||M - A B||^2 / ||M||^2 summed over the blocks, and the PSNR loss against Exact in dB,
// 10 log10(residual_solver / residual_exact) (positive: worse than Exact), over all blocks and
// for the worst block.
//
// Times are per computePca call: this thread's CPU time and wall time (single thread).
// Usage: pca_solvers [blocks per kind (default 6)]
#include "relume/pca.h"

#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include <time.h>

using namespace relume;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kThetas = 30, kPhis = 40, kSide = 16, kPixels = kSide * kSide;
constexpr int kRows = kThetas * kPhis, kCols = 3 * kPixels;

double gauss(std::mt19937_64& rng) {
    const double u1 = (static_cast<double>(rng() >> 11) + 1) * 0x1.0p-53;
    const double u2 = static_cast<double>(rng() >> 11) * 0x1.0p-53;
    return std::sqrt(-2 * std::log(u1)) * std::cos(2 * kPi * u2);
}

// CPU time of this thread: less disturbed than wall time by other work on the machine.
double threadSeconds() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double squaredNormAccurate(const MatrixXd& X) {
    return X.colwise().squaredNorm().sum();
}

double uniform(std::mt19937_64& rng) {
    return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

void subtractRowMean(MatrixXd& M) {
    M.rowwise() -= M.colwise().mean();
}

// A synthetic relighting block: bumpy surface, textured albedo, Lambert + Blinn-Phong, soft
// horizon self-shadowing plus a hard cast-shadow edge, 8-bit quantised, mean removed.
MatrixXd sceneBlock(uint64_t seed) {
    std::mt19937_64 rng(seed);
    struct Wave {
        double fx, fy, phase, amp;
    };
    std::vector<Wave> waves(4);
    for (Wave& w : waves)
        w = {uniform(rng) * 0.6, uniform(rng) * 0.6, uniform(rng) * 2 * kPi, 0.5 + uniform(rng)};
    const double edgeAngle = uniform(rng) * 2 * kPi, edgeOffset = (uniform(rng) - 0.5) * 8;
    const double rgbBase[3] = {0.3 + 0.5 * uniform(rng), 0.3 + 0.5 * uniform(rng),
                               0.3 + 0.5 * uniform(rng)};
    std::vector<double> nx(kPixels), ny(kPixels), nz(kPixels), horizon(kPixels),
        horizonDir(kPixels), albedo(3 * kPixels);
    std::vector<bool> behindEdge(kPixels);
    for (int y = 0; y < kSide; ++y) {
        for (int x = 0; x < kSide; ++x) {
            const int p = y * kSide + x;
            double gx = 0, gy = 0;
            for (const Wave& w : waves) {
                const double c = w.amp * std::cos(w.fx * x + w.fy * y + w.phase);
                gx += c * w.fx;
                gy += c * w.fy;
            }
            const double norm = std::sqrt(gx * gx + gy * gy + 1);
            nx[p] = -gx / norm;
            ny[p] = -gy / norm;
            nz[p] = 1 / norm;
            horizon[p] = 0.1 + 0.3 * std::sqrt(gx * gx + gy * gy);
            horizonDir[p] = std::atan2(gy, gx);
            behindEdge[p] =
                std::cos(edgeAngle) * (x - 7.5) + std::sin(edgeAngle) * (y - 7.5) > edgeOffset;
            const double texture = 0.8 + 0.2 * uniform(rng);
            for (int c = 0; c < 3; ++c)
                albedo[c * kPixels + p] = rgbBase[c] * texture;
        }
    }
    MatrixXd M(kRows, kCols);
    for (int t = 0; t < kThetas; ++t) {
        const double theta = (t + 0.5) / kThetas * kPi; // from the zenith
        for (int f = 0; f < kPhis; ++f) {
            const double phi = f * 2 * kPi / kPhis;
            const double lx = std::sin(theta) * std::cos(phi), ly = std::sin(theta) * std::sin(phi),
                         lz = std::cos(theta);
            const double elevation = kPi / 2 - theta;
            const double hx = lx, hy = ly, hz = lz + 1, hn = std::sqrt(hx * hx + hy * hy + hz * hz);
            const int row = t * kPhis + f;
            for (int p = 0; p < kPixels; ++p) {
                const double ndotl = nx[p] * lx + ny[p] * ly + nz[p] * lz;
                double light = std::max(ndotl, 0.0);
                const double h = horizon[p] * (0.5 + 0.5 * std::cos(phi - horizonDir[p]));
                const double visible = std::clamp((elevation - h) / 0.05 + 0.5, 0.0, 1.0);
                const bool cast =
                    behindEdge[p] && std::cos(phi - edgeAngle) < -0.3 && elevation < 0.8;
                const double shade = cast ? 0.0 : visible;
                const double ndoth = std::max((nx[p] * hx + ny[p] * hy + nz[p] * hz) / hn, 0.0);
                const double spec = ndotl > 0 ? 0.25 * std::pow(ndoth, 40) : 0.0;
                double rgb[3];
                for (int c = 0; c < 3; ++c) {
                    const double v = shade * (albedo[c * kPixels + p] * light + spec);
                    rgb[c] = std::round(std::clamp(v, 0.0, 1.0) * 255) / 255; // 8-bit capture
                }
                const double Y = 0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2];
                M(row, p) = Y;
                M(row, kPixels + p) = 0.713 * (rgb[0] - Y);
                M(row, 2 * kPixels + p) = 0.564 * (rgb[2] - Y);
            }
        }
    }
    subtractRowMean(M);
    return M;
}

// sum_j sigma_j x_j y_j^T with random unit factors, plus Gaussian noise, mean removed.
MatrixXd spectrumBlock(const VectorXd& sigma, double noise, uint64_t seed) {
    std::mt19937_64 rng(seed);
    const int r = static_cast<int>(sigma.size());
    MatrixXd X(kRows, r), Y(kCols, r);
    for (int j = 0; j < r; ++j) {
        for (int i = 0; i < kRows; ++i)
            X(i, j) = gauss(rng);
        for (int i = 0; i < kCols; ++i)
            Y(i, j) = gauss(rng);
        X.col(j).normalize();
        Y.col(j).normalize();
    }
    MatrixXd M = X * sigma.asDiagonal() * Y.transpose();
    if (noise > 0)
        for (int j = 0; j < kCols; ++j)
            for (int i = 0; i < kRows; ++i)
                M(i, j) += noise * gauss(rng);
    subtractRowMean(M);
    return M;
}

// A few strong components, then a power-law tail, then white noise.
MatrixXd powerLawBlock(uint64_t seed) {
    VectorXd sigma(300);
    sigma(0) = 40, sigma(1) = 15, sigma(2) = 8;
    for (int j = 3; j < sigma.size(); ++j)
        sigma(j) = 8 * std::pow(j / 2.0, -1.5);
    return spectrumBlock(sigma, 2e-3, seed);
}

// A geometric spectrum from 1 down to 1e-16: condition number beyond double precision.
MatrixXd illConditionedBlock(uint64_t seed) {
    VectorXd sigma(64);
    for (int j = 0; j < sigma.size(); ++j)
        sigma(j) = std::pow(10.0, -j / 4.0);
    return spectrumBlock(sigma, 0, seed);
}

struct Config {
    std::string name;
    PcaOptions options;
};

struct Tally {
    double seconds = 0, cpuSeconds = 0, residual = 0, energy = 0, worstLossDb = 0;
    double worstMismatch = 0; // | ||M - AB||^2 - discardedEnergy | / ||M||^2
};

} // namespace

int main(int argc, char** argv) {
    const int blocks = argc > 1 ? std::max(1, std::atoi(argv[1])) : 6;
    std::vector<Config> configs;
    configs.push_back({"exact", {PcaSolver::Exact}});
    configs.push_back({"gram", {PcaSolver::Gram}});
    for (int q : {0, 1, 2, 3}) {
        for (int p : {4, 8, 16}) {
            PcaOptions o;
            o.solver = PcaSolver::Randomized;
            o.powerIterations = q;
            o.oversampling = p;
            configs.push_back({"rand q=" + std::to_string(q) + " p=" + std::to_string(p), o});
        }
    }
    struct Kind {
        const char* name;
        MatrixXd (*make)(uint64_t);
    };
    const Kind kinds[] = {
        {"scene", sceneBlock}, {"powerlaw", powerLawBlock}, {"illcond", illConditionedBlock}};
    const int ks[] = {4, 9, 16};

    std::printf("%d blocks of %d x %d per kind; loss = 10 log10(resid/resid_exact), dB\n", blocks,
                kRows, kCols);
    for (const Kind& kind : kinds) {
        std::vector<MatrixXd> mats;
        for (int b = 0; b < blocks; ++b)
            mats.push_back(kind.make(1000 + b));
        std::printf("\n== %s\n%-16s %3s %9s %9s %12s %10s %10s %9s\n", kind.name, "solver", "k",
                    "cpu s/blk", "wall s/blk", "rel.disc", "loss dB", "worst dB", "mismatch");
        for (int k : ks) {
            std::vector<double> exactResidual(blocks);
            for (const Config& c : configs) {
                Tally t;
                for (int b = 0; b < blocks; ++b) {
                    const MatrixXd& M = mats[b];
                    const auto start = std::chrono::steady_clock::now();
                    const double cpuStart = threadSeconds();
                    const PcaResult r = computePca(M, k, c.options);
                    t.cpuSeconds += threadSeconds() - cpuStart;
                    const auto stop = std::chrono::steady_clock::now();
                    t.seconds += std::chrono::duration<double>(stop - start).count();
                    const double residual = squaredNormAccurate(M - r.A * r.B);
                    if (c.options.solver == PcaSolver::Exact)
                        exactResidual[b] = residual;
                    t.residual += residual;
                    t.energy += r.totalEnergy;
                    t.worstLossDb =
                        std::max(t.worstLossDb, 10 * std::log10(residual / exactResidual[b]));
                    t.worstMismatch = std::max(
                        t.worstMismatch, std::abs(residual - r.discardedEnergy) / r.totalEnergy);
                }
                double exactTotal = 0;
                for (double e : exactResidual)
                    exactTotal += e;
                std::printf("%-16s %3d %9.4f %9.4f %12.4e %10.5f %10.5f %9.1e\n", c.name.c_str(), k,
                            t.cpuSeconds / blocks, t.seconds / blocks, t.residual / t.energy,
                            10 * std::log10(t.residual / exactTotal), t.worstLossDb,
                            t.worstMismatch);
            }
        }
    }
    return 0;
}
