// Build-time tool: cuts the seed corpora of fuzz_plane and fuzz_coefficients out of real bundles.
//   fuzz_make_seeds OUT_DIR BUNDLE...   ->  OUT_DIR/plane/*, OUT_DIR/coefficients/*
// A plane seed is u16 width, u16 height, then one coded plane (a MEAN or EIGN part); a
// coefficient seed is u16 samples, u16 sources, u16 blocks, then the COEF payload.
#include "relume/bundle.h"
#include "relume/bundle_format.h"
#include "relume/byte_io.h"
#include "relume/file_util.h"

#include <cstdio>
#include <filesystem>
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

} // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(stderr, "usage: fuzz_make_seeds OUT_DIR BUNDLE...\n");
        return 2;
    }
    const fs::path out(argv[1]);
    fs::create_directories(out / "plane");
    fs::create_directories(out / "coefficients");
    std::set<std::vector<uint8_t>> seen;
    int planes = 0, tables = 0;
    for (int a = 2; a < argc; ++a) {
        const std::string name = fs::path(argv[a]).stem().string();
        auto bytes = readFile(argv[a]);
        if (!bytes) {
            std::fprintf(stderr, "fuzz_make_seeds: %s\n", bytes.status().message().c_str());
            return 1;
        }
        auto info = readBundleInfo(*bytes);
        auto chunks = readChunks(bytes->data(), bytes->size());
        if (!info || !chunks) {
            std::fprintf(stderr, "fuzz_make_seeds: %s: not a valid bundle\n", argv[a]);
            return 1;
        }
        const Model& h = info->header;
        const int pw = h.layout.paddedWidth, ph = h.layout.paddedHeight;
        for (const Chunk& c : *chunks) {
            if (c.tag == bundle::kTagCoeff) {
                std::vector<uint8_t> seed;
                put16(seed, h.count);
                put16(seed, h.components());
                put16(seed, h.layout.count());
                seed.insert(seed.end(), c.payload.begin(), c.payload.end());
                if (!writeSeed(out / "coefficients" / (name + ".coef"), seed))
                    return 1;
                ++tables;
                continue;
            }
            if (c.tag != bundle::kTagMean && c.tag != bundle::kTagEigen)
                continue;
            ByteReader r(c.payload);
            const uint32_t n = r.u32();
            for (uint32_t i = 0; i < n && !r.failed(); ++i) {
                const auto part = r.blob();
                std::vector<uint8_t> seed;
                put16(seed, pw);
                put16(seed, ph);
                seed.insert(seed.end(), part.begin(), part.end());
                if (r.failed() || !seen.insert(seed).second)
                    continue; // identical planes (e.g. the zero planes of separated mode)
                const std::string file = name + (c.tag == bundle::kTagMean ? "-mean-" : "-eign-") +
                                         std::to_string(i) + ".plane";
                if (!writeSeed(out / "plane" / file, seed))
                    return 1;
                ++planes;
            }
        }
    }
    std::printf("fuzz_make_seeds: %d plane and %d coefficient seeds in %s\n", planes, tables,
                out.string().c_str());
    return 0;
}
