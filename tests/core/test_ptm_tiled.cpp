// A PTM written from a tiled bundle tile by tile (exportPtmTiled): the file a reader evaluates
// against the whole image's relighting (the deblocking filter across the tile seams, as an
// untiled relight) at the PSNR the export reported, rows where they belong, the same fit as the
// untiled export of the same relighting, and bad bundles refused by name with nothing left
// behind.
#include "relume/file_util.h"
#include "relume/tiled_bundle.h"
#include "relume/web_export.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace fs = std::filesystem;
using namespace relume;

namespace {

// The tiles' relighting at the captured lights, each tile relit on its own, as one reference.
WebReference tilesReference(const std::string& path) {
    auto reader = TiledBundleReader::open(path);
    EXPECT_TRUE(reader);
    const TiledIndex& ix = (*reader)->index();
    WebReference whole;
    whole.width = ix.width;
    whole.height = ix.height;
    for (const TileEntry& t : ix.tiles) {
        auto m = (*reader)->tile(t.x / ix.tileSize, t.y / ix.tileSize);
        EXPECT_TRUE(m);
        const WebReference part = webReference(*m);
        if (whole.count == 0) {
            whole.count = part.count;
            whole.directions = part.directions;
            whole.rgb.assign(whole.pixels() * size_t(whole.count) * 3, 0);
        }
        for (int l = 0; l < part.count; ++l)
            for (int y = 0; y < part.height; ++y)
                std::copy_n(
                    &part.rgb[((size_t(l) * part.height + y) * part.width) * 3],
                    size_t(part.width) * 3,
                    &whole.rgb[((size_t(l) * whole.height + t.y + y) * whole.width + t.x) * 3]);
    }
    return whole;
}

// The whole image relit as one (the tiles joined: the deblocking filter across the seams).
WebReference wholeReference(const std::string& path) {
    auto reader = TiledBundleReader::open(path);
    EXPECT_TRUE(reader);
    const TiledIndex& ix = (*reader)->index();
    int ox = 0, oy = 0;
    auto whole = (*reader)->region(0, 0, ix.width, ix.height, ox, oy, 2);
    EXPECT_TRUE(whole);
    return webReference(*whole);
}

} // namespace

TEST(PtmTiled, TheFileIsTheTilesFitAndReadsBackAtTheReportedPsnr) {
    const test::TempDir tmp("ptm_tiled", "roundtrip");
    const std::string dir = tmp.path.string();
    const std::string bundle = test::encodeSmallTiled(dir, EncodeSettings{}.quality);
    ASSERT_FALSE(bundle.empty());
    std::vector<std::string> stages;
    auto r = exportPtmTiled(bundle, dir + "/t.ptm", true, 2, [&](std::string_view stage, double) {
        if (stages.empty() || stages.back() != stage)
            stages.emplace_back(stage);
        return true;
    });
    ASSERT_TRUE(r) << r.status().message();
    EXPECT_EQ(r->width, 80);
    EXPECT_EQ(r->height, 72);
    EXPECT_EQ(stages, (std::vector<std::string>{"fit", "write"}));
    EXPECT_EQ(fs::file_size(dir + "/t.ptm"), r->bytes);
    EXPECT_GT(r->bytes, uint64_t(80) * 72 * 9);

    // A reader's evaluation of the file against the whole image's relighting: the export's own
    // figure, and no row out of place (a flipped or shifted row would cost many dB).
    const WebReference ref = wholeReference(bundle);
    auto read = evaluatePtm(dir + "/t.ptm", ref);
    ASSERT_TRUE(read) << read.status().message();
    EXPECT_NEAR(*read, r->exportPsnr, 0.01);
    EXPECT_GT(*read, 20.0);
    EXPECT_LE(r->exportPsnr, r->modelPsnr + 0.05);

    // The untiled export of the same relighting: the same per-pixel fit and the same ranges
    // (every pixel sampled at this size), so the same file.
    auto plain = exportPtm(ref, dir + "/plain.ptm");
    ASSERT_TRUE(plain) << plain.status().message();
    EXPECT_NEAR(plain->modelPsnr, r->modelPsnr, 1e-9);
    auto a = readFile(dir + "/t.ptm"), b = readFile(dir + "/plain.ptm");
    ASSERT_TRUE(a && b);
    EXPECT_TRUE(*a == *b) << "the tiled export differs from the untiled one of the same images";

    // The tiles relit each alone differ from the whole image at the seams (the filter there
    // has the neighbour's pixels only in the whole image): a PTM of those is another file, so
    // the comparison above sees the seams.
    const WebReference alone = tilesReference(bundle);
    ASSERT_EQ(alone.rgb.size(), ref.rgb.size());
    size_t moved = 0, movedInside = 0;
    for (int l = 0; l < ref.count; ++l)
        for (int y = 0; y < ref.height; ++y)
            for (int x = 0; x < ref.width; ++x)
                for (int c = 0; c < 3; ++c) {
                    const size_t i = ((size_t(l) * ref.height + y) * ref.width + x) * 3 + c;
                    if (alone.rgb[i] == ref.rgb[i])
                        continue;
                    ++moved;
                    const bool seam = x % 32 == 31 || (x % 32 == 0 && x > 0) || y % 32 == 31 ||
                                      (y % 32 == 0 && y > 0);
                    movedInside += !seam;
                }
    EXPECT_GT(moved, 50u) << "the seams' filter changed no 8-bit value: nothing to compare";
    EXPECT_EQ(movedInside, 0u);
    auto before = exportPtm(alone, dir + "/alone.ptm");
    ASSERT_TRUE(before) << before.status().message();
    auto c = readFile(dir + "/alone.ptm");
    ASSERT_TRUE(c);
    EXPECT_FALSE(*c == *a);
    auto beforePsnr = evaluatePtm(dir + "/alone.ptm", ref);
    ASSERT_TRUE(beforePsnr);
    std::printf("PTM against the whole image's relighting: %.4f dB from tiles relit alone, "
                "%.4f dB with the seams (%zu 8-bit values differ at seams)\n",
                *beforePsnr, *read, moved);
}

TEST(PtmTiled, BadBundlesAreRefusedByNameAndLeaveNoFile) {
    const test::TempDir tmp("ptm_tiled", "bad");
    const std::string dir = tmp.path.string();
    const std::string bundle = test::encodeSmallTiled(dir, EncodeSettings{}.quality);
    ASSERT_FALSE(bundle.empty());
    auto bytes = readFile(bundle);
    ASSERT_TRUE(bytes);
    // A flipped byte inside a tile: that tile's error, naming the file; nothing written.
    auto reader = TiledBundleReader::open(bundle);
    ASSERT_TRUE(reader);
    const TileEntry t = (*reader)->index().tile(2, 2);
    std::vector<uint8_t> bad = *bytes;
    bad[t.offset + t.size / 2] ^= 0x01;
    ASSERT_TRUE(writeFileAtomic(dir + "/tile.relume", bad));
    auto r = exportPtmTiled(dir + "/tile.relume", dir + "/out.ptm", true, 2);
    ASSERT_FALSE(r);
    EXPECT_NE(r.status().message().find("tile.relume"), std::string::npos) << r.status().message();
    // Cut short: refused on open.
    std::vector<uint8_t> cut(bytes->begin(), bytes->begin() + ptrdiff_t(bytes->size() / 2));
    ASSERT_TRUE(writeFileAtomic(dir + "/cut.relume", cut));
    r = exportPtmTiled(dir + "/cut.relume", dir + "/out.ptm", true, 2);
    ASSERT_FALSE(r);
    EXPECT_NE(r.status().message().find("cut.relume"), std::string::npos) << r.status().message();
    // Cancelled half way through writing: no output, no temporary file.
    r = exportPtmTiled(bundle, dir + "/out.ptm", true, 2,
                       [](std::string_view stage, double) { return stage != "write"; });
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), ErrorCode::Cancelled);
    size_t left = 0;
    for (const auto& e : fs::directory_iterator(dir))
        left += e.path().filename().string().find("out.ptm") != std::string::npos;
    EXPECT_EQ(left, 0u) << "an output or temporary file was left";
}
