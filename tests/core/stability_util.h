// Helpers for the numerical-stability suite (test_stability.cpp): data sets built in memory or
// written to a temporary folder, the encoder's per-block data matrix rebuilt independently, and
// element-wise comparisons of models.
#pragma once

#include "relume/block_layout.h"
#include "relume/color.h"
#include "relume/dataset.h"
#include "relume/image_io.h"
#include "relume/light_file.h"
#include "relume/light_grid.h"
#include "relume/model.h"
#include "relume/pca.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <unistd.h>
#include <vector>

namespace relume::test {

// Stored value of image i at (x, y), channel c: 0..255 for UInt8, 0..65535 for UInt16 (rounded
// and clamped), as is for Float.
using StoredFn = std::function<double(int i, int x, int y, int c)>;

// m directions spread over the upper hemisphere (a spiral: no grid, no duplicates).
inline std::vector<Eigen::Vector3d> spiralDirections(int m) {
    std::vector<Eigen::Vector3d> d;
    for (int i = 0; i < m; ++i)
        d.push_back(anglesToDirection(0.15 + 1.2 * (i + 0.5) / m, 2.4 * i));
    return d;
}

// A p x q (theta, phi) grid, theta in [0.2, 1.2], phi covering the circle; theta-major.
inline std::vector<Eigen::Vector3d> gridDirections(int p, int q) {
    std::vector<Eigen::Vector3d> d;
    for (int t = 0; t < p; ++t)
        for (int f = 0; f < q; ++f)
            d.push_back(anglesToDirection(0.2 + 1.0 * t / std::max(p - 1, 1), 2.0 * M_PI * f / q));
    return d;
}

inline DataSet makeSet(int w, int h, const std::vector<Eigen::Vector3d>& dirs, SampleFormat f,
                       Transfer t, const StoredFn& fn) {
    DataSet d;
    d.source = "stability";
    const int m = int(dirs.size());
    d.stack.allocate(w, h, m, f, t);
    for (int i = 0; i < m; ++i) {
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                for (int c = 0; c < 3; ++c) {
                    const size_t at = (size_t(y) * w + x) * 3 + size_t(c);
                    const double v = fn(i, x, y, c);
                    if (f == SampleFormat::UInt8)
                        d.stack.u8Image(i)[at] = uint8_t(std::clamp(std::lround(v), 0L, 255L));
                    else if (f == SampleFormat::UInt16)
                        d.stack.u16Image(i)[at] = uint16_t(std::clamp(std::lround(v), 0L, 65535L));
                    else
                        d.stack.f32Image(i)[at] = float(v);
                }
        d.names.push_back("img_" + std::to_string(i) +
                          (f == SampleFormat::Float ? ".exr" : ".png"));
    }
    d.directions = dirs;
    d.grid = detectGrid(d.directions);
    return d;
}

// A Lambertian bumpy surface: linear radiance albedo(x, y, c) * max(n . l, 0) with a smooth
// normal field; rank <= 3 per pixel where no pixel is in shadow.
inline double lambert(int x, int y, int c, int w, int h, const Eigen::Vector3d& l) {
    const double u = (x + 0.5) / w, v = (y + 0.5) / h;
    const Eigen::Vector3d n =
        Eigen::Vector3d(0.5 * std::sin(6.0 * u + 1.0), 0.5 * std::cos(5.0 * v + 0.3), 1.0)
            .normalized();
    const double albedo = 0.35 + 0.25 * std::sin(3.0 * u + 2.0 * v + c) + 0.1 * ((x + y) % 3);
    return albedo * std::max(n.dot(l), 0.0);
}

// Linear radiance of a stored value, computed as the encoder's block decomposition does
// (tables built from float(i / 255.0) and float(i / 65535.0); curve or identity for floats).
inline float encoderLinear(const ImageStack& s, int i, int x, int y, int c) {
    const size_t at = ((size_t(i) * s.height + y) * s.width + x) * 3 + size_t(c);
    auto curve = [&](float v) { return s.transfer == Transfer::SRGB ? srgbToLinear(v) : v; };
    switch (s.format) {
    case SampleFormat::UInt8:
        return curve(float(s.u8[at] / 255.0));
    case SampleFormat::UInt16:
        return curve(float(s.u16[at] / 65535.0));
    default:
        return curve(s.f32[at]);
    }
}

// The mean-removed m x 3B^2 data matrix of block b (columns Y | Cr | Cb of the block, row-major
// inside the block, edge pixels repeated past the image), rebuilt from the documented method.
inline Eigen::MatrixXd blockMatrix(const ImageStack& s, const BlockLayout& L, int b) {
    const int B = L.block, B2 = B * B;
    const int bx = b % L.blocksX, by = b / L.blocksX;
    Eigen::MatrixXd X(s.count, 3 * B2);
    for (int i = 0; i < s.count; ++i)
        for (int yy = 0; yy < B; ++yy)
            for (int xx = 0; xx < B; ++xx) {
                const int x = std::min(bx * B + xx, L.width - 1);
                const int y = std::min(by * B + yy, L.height - 1);
                float ycc[3];
                rgbToYcc(encoderLinear(s, i, x, y, 0), encoderLinear(s, i, x, y, 1),
                         encoderLinear(s, i, x, y, 2), ycc[0], ycc[1], ycc[2]);
                for (int c = 0; c < 3; ++c)
                    X(i, c * B2 + yy * B + xx) = ycc[c];
            }
    const Eigen::RowVectorXd mean = X.colwise().mean();
    X.rowwise() -= mean;
    return X;
}

// ||M - A B||_F^2, summed per column then over columns (as computePca sums its energies).
inline double reconstructionError(const Eigen::MatrixXd& M, const PcaResult& r) {
    if (r.A.cols() == 0)
        return M.colwise().squaredNorm().sum();
    return (M - r.A * r.B).colwise().squaredNorm().sum();
}

// Sum of the squared singular values from index k on.
inline double tailEnergy(const Eigen::VectorXd& s, int k) {
    double e = 0;
    for (Eigen::Index i = k; i < s.size(); ++i)
        e += s(i) * s(i);
    return e;
}

inline bool allFinite(const std::vector<float>& v) {
    return std::all_of(v.begin(), v.end(), [](float x) { return std::isfinite(x); });
}

// First non-finite value's index, or -1.
inline long firstNonFinite(const std::vector<float>& v) {
    for (size_t i = 0; i < v.size(); ++i)
        if (!std::isfinite(v[i]))
            return long(i);
    return -1;
}

// Bitwise equality of float vectors (NaN-safe, -0 != +0).
inline bool sameBits(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](float x, float y) {
               return std::memcmp(&x, &y, sizeof(float)) == 0;
           });
}

// A fresh temporary folder, removed when the object goes.
class TempDir {
public:
    explicit TempDir(const std::string& tag) {
        path_ = std::filesystem::temp_directory_path() /
                ("relume_stability_" + tag + "_" + std::to_string(::getpid()));
        std::filesystem::remove_all(path_);
        std::filesystem::create_directories(path_);
    }
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path_, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    std::string file(const std::string& name) const { return (path_ / name).string(); }

private:
    std::filesystem::path path_;
};

// Writes the stack's images (RGB, stored format) and a lights.lp into dir; returns the .lp.
inline std::string writeDataSet(const DataSet& d, const TempDir& dir, std::string& error) {
    const ImageStack& s = d.stack;
    const size_t n = size_t(s.width) * s.height * 3;
    for (int i = 0; i < s.count; ++i) {
        RawImage raw;
        raw.info = {s.width, s.height, 3, s.format};
        if (s.format == SampleFormat::UInt8)
            raw.u8.assign(s.u8.begin() + long(i * n), s.u8.begin() + long((i + 1) * n));
        else if (s.format == SampleFormat::UInt16)
            raw.u16.assign(s.u16.begin() + long(i * n), s.u16.begin() + long((i + 1) * n));
        else
            raw.f32.assign(s.f32.begin() + long(i * n), s.f32.begin() + long((i + 1) * n));
        const Status st = writeImage(dir.file(d.names[size_t(i)]), raw);
        if (!st) {
            error = st.message();
            return {};
        }
    }
    const std::string lp = dir.file("lights.lp");
    const Status st = writeLightFile(lp, d.names, d.directions);
    if (!st)
        error = st.message();
    return lp;
}

} // namespace relume::test
