// Build-time tool: the seed corpora of the fuzz targets, made with the current encoder (so they
// follow the bundle format as it is now).
//   fuzz_make_seeds OUT_DIR   ->  OUT_DIR/bundle/*.relume, OUT_DIR/plane/*, OUT_DIR/coefficients/*
// A plane seed is u16 width, u16 height, then one coded plane (a MEAN or EIGN part); a
// coefficient seed is u16 samples, u16 sources, u16 blocks, then one coded table (a COEF part, or
// the whole COEF payload when it is a single table).
#include "relume/bundle.h"
#include "relume/bundle_format.h"
#include "relume/encoder.h"
#include "relume/file_util.h"
#include "relume/light_grid.h"
#include "relume/sample_scene.h"
#include "util/byte_io.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <set>

using namespace relume;
namespace fs = std::filesystem;

namespace {

void put16(std::vector<uint8_t>& out, int v) {
    out.push_back(uint8_t(v & 0xff));
    out.push_back(uint8_t((v >> 8) & 0xff));
}

bool writeSeed(const fs::path& path, const std::vector<uint8_t>& bytes) {
    Status s = writeFileAtomic(path.string(), bytes);
    if (!s)
        std::fprintf(stderr, "fuzz_make_seeds: %s\n", s.message().c_str());
    return s.isOk();
}

DataSet sample(int w, int h, int theta, int phi) {
    SampleSceneOptions o;
    o.width = w;
    o.height = h;
    o.thetaCount = theta;
    o.phiCount = phi;
    return makeSampleDataSet(o);
}

// m images under scattered lights, stored as format f.
DataSet scattered(int w, int h, int m, SampleFormat f) {
    DataSet d;
    d.source = "synthetic";
    d.stack.allocate(w, h, m, f, f == SampleFormat::Float ? Transfer::Linear : Transfer::SRGB);
    for (int i = 0; i < m; ++i) {
        const double theta = 0.2 + 1.2 * (i + 0.5) / m, phi = 2.4 * i;
        const Eigen::Vector3d dir = anglesToDirection(theta, phi);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                for (int c = 0; c < 3; ++c) {
                    const double v = std::clamp(
                        0.5 + 0.4 * std::sin(0.3 * x + 0.2 * y + c) * dir.z() + 0.1 * dir.x(), 0.0,
                        1.0);
                    const size_t at = (size_t(i) * h * w + size_t(y) * w + x) * 3 + c;
                    if (f == SampleFormat::UInt8)
                        d.stack.u8[at] = uint8_t(std::lround(v * 255));
                    else if (f == SampleFormat::UInt16)
                        d.stack.u16[at] = uint16_t(std::lround(v * 65535));
                    else
                        d.stack.f32[at] = float(v);
                }
        d.names.push_back("img_" + std::to_string(i) +
                          (f == SampleFormat::Float ? ".exr" : ".png"));
        d.directions.push_back(dir);
    }
    d.grid = detectGrid(d.directions);
    return d;
}

struct Seed {
    const char* name;
    std::function<DataSet()> data;
    std::function<void(EncodeSettings&)> settings;
};

} // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: fuzz_make_seeds OUT_DIR\n");
        return 2;
    }
    const fs::path out(argv[1]);
    for (const char* d : {"bundle", "plane", "coefficients"})
        fs::create_directories(out / d);
    const std::vector<Seed> seeds = {
        {"mixed-16px-k2", [] { return sample(16, 16, 2, 3); }, [](auto& s) { s.k = 2; }},
        {"separated-24px-b8-k2", [] { return sample(24, 24, 3, 4); },
         [](auto& s) {
             s.k = 2;
             s.block = 8;
             s.color = ColorMode::Separated;
         }},
        {"mixed-40x24-b32-k3-fixed", [] { return sample(40, 24, 3, 5); },
         [](auto& s) {
             s.k = 3;
             s.block = 32;
             s.rates.eigen = 2;
             s.rates.coeff = 3;
             s.rank = RankMode::Fixed;
         }},
        {"mean-only-k0", [] { return sample(16, 16, 2, 3); }, [](auto& s) { s.k = 0; }},
        {"scattered-u8-k3", [] { return scattered(24, 16, 7, SampleFormat::UInt8); },
         [](auto& s) { s.k = 3; }},
        {"scattered-u16-k2", [] { return scattered(16, 16, 5, SampleFormat::UInt16); },
         [](auto& s) { s.k = 2; }},
        {"scattered-float-k2-sep", [] { return scattered(16, 8, 5, SampleFormat::Float); },
         [](auto& s) {
             s.k = 2;
             s.block = 8;
             s.color = ColorMode::Separated;
         }},
    };
    std::set<std::vector<uint8_t>> seen;
    int bundles = 0, planes = 0, tables = 0;
    for (const Seed& seed : seeds) {
        EncodeSettings s;
        s.evaluate = false;
        s.threads = 1;
        seed.settings(s);
        auto r = encodeDataSet(seed.data(), s);
        if (!r) {
            std::fprintf(stderr, "fuzz_make_seeds: %s: %s\n", seed.name,
                         r.status().message().c_str());
            return 1;
        }
        const std::vector<uint8_t>& bytes = r->bundle;
        if (!writeSeed(out / "bundle" / (std::string(seed.name) + ".relume"), bytes))
            return 1;
        ++bundles;
        auto chunks = readChunks(bytes.data(), bytes.size());
        if (!chunks)
            return 1;
        const Model& h = r->model;
        for (const Chunk& c : *chunks) {
            if (c.tag != bundle::kTagMean && c.tag != bundle::kTagEigen &&
                c.tag != bundle::kTagCoeff)
                continue;
            // A part list (u32 count, count x (u32 size, bytes)) that spans the payload exactly.
            std::vector<std::span<const uint8_t>> parts;
            ByteReader r2(c.payload);
            const uint32_t n = r2.u32();
            for (uint32_t i = 0; i < n && i < 4096 && !r2.failed(); ++i)
                parts.push_back(r2.blob());
            const bool partList = !r2.failed() && r2.remaining() == 0 && parts.size() == n;
            if (!partList)
                parts = {std::span<const uint8_t>(c.payload)};
            for (size_t i = 0; i < parts.size(); ++i) {
                std::vector<uint8_t> data;
                const bool coef = c.tag == bundle::kTagCoeff;
                if (coef) {
                    // Per-component parts cover the blocks that keep the component; give the
                    // full block count (a seed need not decode, only come close).
                    put16(data, h.count);
                    put16(data, partList ? 1 : h.components());
                    put16(data, h.layout.count());
                } else {
                    put16(data, h.layout.paddedWidth);
                    put16(data, h.layout.paddedHeight);
                }
                data.insert(data.end(), parts[i].begin(), parts[i].end());
                if (parts[i].empty() || !seen.insert(data).second)
                    continue;
                const std::string file = std::string(seed.name) + "-" +
                                         (coef                        ? "coef-"
                                          : c.tag == bundle::kTagMean ? "mean-"
                                                                      : "eign-") +
                                         std::to_string(i);
                if (!writeSeed(out / (coef ? "coefficients" : "plane") / file, data))
                    return 1;
                ++(coef ? tables : planes);
            }
        }
    }
    std::printf("fuzz_make_seeds: %d bundles, %d plane and %d coefficient seeds in %s\n", bundles,
                planes, tables, out.string().c_str());
    return 0;
}
