// Helpers shared by the core suites: small data sets built in memory.
#pragma once

#include "relume/bundle.h"
#include "relume/dataset.h"
#include "relume/encoder.h"
#include "relume/file_util.h"
#include "relume/light_grid.h"
#include "relume/sample_scene.h"
#include "relume/tiled_bundle.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <numbers>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>

namespace relume::test {

// m unit directions drawn uniformly over the cap within maxTheta of the zenith (a light dome),
// the same ones for the same seed.
inline std::vector<Eigen::Vector3d> randomDome(int m, double maxTheta, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<Eigen::Vector3d> dirs;
    while (int(dirs.size()) < m) {
        const double z = std::cos(maxTheta) + (1 - std::cos(maxTheta)) * u(rng);
        const double phi = 2 * std::numbers::pi * u(rng);
        const double r = std::sqrt(1 - z * z);
        dirs.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
    }
    return dirs;
}

// The settings that were the defaults before the rd profile: the published method's codec
// (profile paper) with k 9, an adaptive rank and the balanced split. Suites that test those
// mechanisms start from here.
inline EncodeSettings paperDefaults() {
    EncodeSettings s;
    s.profile = Profile::Paper;
    s.k = 9;
    return s;
}

// A small sample scene data set (8-bit sRGB stack), as `relume-cli sample` would write it.
inline DataSet smallSample(int size = 64, int theta = 6, int phi = 8) {
    SampleSceneOptions o;
    o.width = o.height = size;
    o.thetaCount = theta;
    o.phiCount = phi;
    return makeSampleDataSet(o);
}

// An 80 x 72 sample under 4 x 6 lights encoded tiled (tiles of 32: 3 x 3, the last column 16 px,
// the last row 8) at `quality` into dir/t.relume; returns the path ("" if the encode failed).
inline std::string encodeSmallTiled(const std::string& dir, double quality) {
    DataSet data = smallSample(80, 4, 6);
    ImageStack cut;
    cut.allocate(80, 72, data.stack.count, data.stack.format, data.stack.transfer);
    for (int i = 0; i < data.stack.count; ++i)
        std::copy_n(data.stack.u8Image(i), size_t(80) * 72 * 3, cut.u8Image(i));
    data.stack = std::move(cut);
    EncodeSettings s;
    s.threads = 2;
    s.quality = quality;
    TiledOptions o;
    o.tileSize = 32;
    const std::string path = dir + "/t.relume";
    return encodeTiled(data, s, o, path) ? path : std::string();
}

// m images of w x h, 8-bit, pixel value from fn(image, x, y, channel) in [0, 255].
inline DataSet syntheticU8(int w, int h, int m, const std::function<int(int, int, int, int)>& fn,
                           Transfer transfer = Transfer::SRGB) {
    DataSet d;
    d.source = "synthetic";
    d.stack.allocate(w, h, m, SampleFormat::UInt8, transfer);
    for (int i = 0; i < m; ++i) {
        uint8_t* img = d.stack.u8Image(i);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                for (int c = 0; c < 3; ++c)
                    img[(size_t(y) * w + x) * 3 + c] = uint8_t(fn(i, x, y, c));
        d.names.push_back("img_" + std::to_string(i) + ".png");
        const double theta = 0.2 + 1.2 * (i + 0.5) / m, phi = 2.4 * i;
        d.directions.push_back(anglesToDirection(theta, phi));
    }
    d.grid = detectGrid(d.directions);
    return d;
}

// A fresh folder under the system's temporary one, removed with everything in it at the end:
// relume-test-<suite>-<tag>-<pid>.
struct TempDir {
    std::filesystem::path path;
    TempDir(const std::string& suite, const std::string& tag) {
        path = std::filesystem::temp_directory_path() /
               ("relume-test-" + suite + "-" + tag + "-" + std::to_string(::getpid()));
        std::filesystem::remove_all(path);
        std::filesystem::create_directories(path);
    }
    ~TempDir() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    std::string file(const std::string& name) const { return (path / name).string(); }
};

// Rebuilds a bundle with the payload of each chunk tagged `tag` edited (checksums correct);
// empty when the bundle's chunks do not read.
inline std::vector<uint8_t> withPayload(const std::vector<uint8_t>& bundle, uint32_t tag,
                                        const std::function<void(std::vector<uint8_t>&)>& edit) {
    auto chunks = readChunks(bundle.data(), bundle.size());
    if (!chunks)
        return {};
    for (Chunk& c : *chunks)
        if (c.tag == tag)
            edit(c.payload);
    return writeChunks(*chunks);
}

#ifdef RELUME_TEST_DATA_DIR
// A bundle kept in tests/data/bundles (written by an older build: see the README there), or
// empty when it does not read.
inline std::vector<uint8_t> storedBundle(const std::string& name) {
    auto bytes =
        readFile((std::filesystem::path(RELUME_TEST_DATA_DIR) / "bundles" / name).string());
    return bytes ? std::move(*bytes) : std::vector<uint8_t>{};
}
#endif

// The first chunk with this tag, or nullptr.
inline const Chunk* chunkOf(const std::vector<Chunk>& chunks, uint32_t tag) {
    for (const Chunk& c : chunks)
        if (c.tag == tag)
            return &c;
    return nullptr;
}

} // namespace relume::test
