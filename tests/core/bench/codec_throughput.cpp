// Throughput of the plane and coefficient codecs on synthetic data of the paper's sizes: one
// 512x512 plane, and 9 coefficient sources of 1200 samples (a 30 x 40 light grid) x 1024 blocks.
// Not part of the test suite; build and run from the repository root with
// clang-format off
//   g++ -std=c++20 -O2 -Icore/include -Icore/src core/src/{range_coder,dct,quantizers,bit_allocation,plane_codec,plane_codebook,exp_golomb_model,coefficient_codec,signed_index_coder,parallel}.cpp tests/core/bench/codec_throughput.cpp -o /tmp/codec_throughput -pthread
//   /tmp/codec_throughput
// clang-format on
#include "codec/coefficient_codec.h"
#include "codec/plane_codec.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

using namespace relume;

namespace {

double seconds(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Smooth shading, two discs with edges, a filtered-noise texture.
std::vector<float> scenePlane(int w, int h) {
    std::mt19937 rng(7);
    std::normal_distribution<float> g(0, 1);
    std::vector<float> tex(size_t(w) * h), p(tex.size());
    for (float& v : tex)
        v = g(rng);
    for (int pass = 0; pass < 2; ++pass)
        for (int y = 1; y < h - 1; ++y)
            for (int x = 1; x < w - 1; ++x) {
                const size_t i = size_t(y) * w + x;
                tex[i] = 0.2f * (tex[i] + tex[i - 1] + tex[i + 1] + tex[i - w] + tex[i + w]);
            }
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double u = double(x) / w, v = double(y) / h;
            double s =
                0.5 * std::sin(6.1 * u + 1.3) * std::cos(4.3 * v) + 0.3 * std::cos(9.7 * u * v);
            if (std::hypot(u - 0.3, v - 0.4) < 0.15)
                s = 0.8 - 20 * (u - 0.3) * (u - 0.3);
            if (std::hypot(u - 0.7, v - 0.6) < 0.2)
                s = -0.3 + (u - 0.7);
            p[size_t(y) * w + x] = float(s + 0.15 * tex[size_t(y) * w + x]);
        }
    return p;
}

} // namespace

int main() {
    const int w = 512, h = 512;
    const std::vector<float> plane = scenePlane(w, h);
    for (double rate : {3.0, 6.0}) {
        ByteWriter out;
        PlaneStats stats;
        auto t0 = std::chrono::steady_clock::now();
        if (!encodePlane(plane.data(), w, h, rate, out, nullptr, &stats).isOk())
            return 1;
        const double enc = seconds(t0);
        const std::vector<uint8_t> bytes = out.take();
        std::vector<float> decoded(plane.size());
        double best = 1e9;
        for (int r = 0; r < 5; ++r) {
            ByteReader in(bytes.data(), bytes.size());
            t0 = std::chrono::steady_clock::now();
            if (!decodePlane(in, w, h, decoded.data()).isOk())
                return 1;
            best = std::min(best, seconds(t0));
        }
        std::printf("plane 512x512 rate %.0f: %zu bytes (%.2f bpp), %d sources, encode %.3f s, "
                    "decode %.4f s = %.1f Mpixel/s, %.1f MB/s of floats\n",
                    rate, bytes.size(), 8.0 * bytes.size() / (w * h), stats.sourcesSent, enc, best,
                    w * h / best / 1e6, w * h * 4 / best / 1e6);
    }

    const int rows = 30, row = 40, samples = rows * row, sources = 9, blocks = 1024;
    std::vector<float> coeff(size_t(samples) * sources * blocks);
    std::mt19937 rng(1);
    std::exponential_distribution<double> e(1.0);
    std::uniform_real_distribution<double> u(0, 2 * std::numbers::pi);
    std::normal_distribution<double> g(0, 1);
    for (int j = 0; j < sources; ++j)
        for (int b = 0; b < blocks; ++b) {
            const double amp = e(rng) / (1 + j), p1 = u(rng), p2 = u(rng);
            for (int s = 0; s < samples; ++s) {
                const double th = double(s / row) / rows * std::numbers::pi;
                const double ph = double(s % row) / row * 2 * std::numbers::pi;
                coeff[(size_t(s) * sources + j) * blocks + b] =
                    float(amp * std::sin((1 + j % 3) * ph + p1) * std::cos((1 + j % 2) * th + p2) +
                          0.003 * g(rng));
            }
        }
    for (int gridRow : {0, row})
        for (int threads : {1, 2}) {
            ByteWriter out;
            auto t0 = std::chrono::steady_clock::now();
            if (!encodeCoefficients(coeff, samples, sources, blocks, 4.0, threads, out, nullptr,
                                    nullptr, gridRow)
                     .isOk())
                return 1;
            const double enc = seconds(t0);
            const std::vector<uint8_t> bytes = out.take();
            double best = 1e9;
            std::vector<float> decoded;
            for (int r = 0; r < 3; ++r) {
                ByteReader in(bytes.data(), bytes.size());
                t0 = std::chrono::steady_clock::now();
                if (!decodeCoefficients(in, samples, sources, blocks, threads, decoded).isOk())
                    return 1;
                best = std::min(best, seconds(t0));
            }
            std::printf("coefficients 9 x 1.2M rate 4 rowLength %d threads %d: %zu bytes "
                        "(%.3f bits/value), encode %.2f s, decode %.3f s = %.1f Mvalues/s\n",
                        gridRow, threads, bytes.size(), 8.0 * bytes.size() / coeff.size(), enc,
                        best, coeff.size() / best / 1e6);
        }
}
