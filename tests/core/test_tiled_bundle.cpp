// The tiled bundle (relume/tiled_bundle.h): round trip, region reads that touch only their
// tiles, out-of-core encodes identical at any budget and thread count, the viewer's LRU, bad
// files; the row reader behind it and the streaming evaluation.
#include "relume/bundle.h"
#include "relume/color.h"
#include "relume/file_util.h"
#include "relume/image_io.h"
#include "relume/light_file.h"
#include "relume/metrics.h"
#include "relume/relight.h"
#include "relume/sample_scene.h"
#include "relume/tiled_bundle.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace fs = std::filesystem;
using namespace relume;

namespace {

std::string tempDir(const std::string& name) {
    const fs::path p =
        fs::temp_directory_path() / ("relume_tiled_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p.string();
}

std::vector<uint8_t> fileBytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// 8-bit PSNR of a linear image against the stack's image i, over the rectangle at (x, y).
double psnrAgainst(const DataSet& d, int i, const ImageF& img, int x, int y) {
    const std::vector<uint8_t> ref = d.stack.display8(i);
    double sse = 0;
    for (int yy = 0; yy < img.height; ++yy)
        for (int xx = 0; xx < img.width; ++xx)
            for (int c = 0; c < 3; ++c) {
                const double a = ref[(size_t(y + yy) * d.stack.width + x + xx) * 3 + c];
                const double b = linearToSrgb8(img.at(xx, yy, c));
                sse += (a - b) * (a - b);
            }
    return psnrFromMse(sse / (double(img.width) * img.height * 3));
}

EncodeSettings fastSettings() {
    EncodeSettings s;
    s.k = 8;
    s.threads = 2;
    return s;
}

// 80 x 72 under 4 x 6 lights, tiles of 32: 3 x 3 tiles, the last column 16 px, the last row 8.
struct Fixture {
    DataSet data = test::smallSample(80, 4, 6);
    Fixture() {
        // A non-square image: crop the 80x80 sample to 80x72.
        ImageStack& st = data.stack;
        ImageStack cut;
        cut.allocate(80, 72, st.count, st.format, st.transfer);
        for (int i = 0; i < st.count; ++i)
            std::copy_n(st.u8Image(i), size_t(80) * 72 * 3, cut.u8Image(i));
        st = std::move(cut);
    }
};

} // namespace

TEST(TiledBundle, OverviewFactor) {
    EXPECT_EQ(overviewFactor(512, 512, 256, 512), 2); // halved at least once
    EXPECT_EQ(overviewFactor(4096, 4096, 256, 512), 8);
    EXPECT_EQ(overviewFactor(4096, 1000, 256, 512), 8); // the longer side decides
    EXPECT_EQ(overviewFactor(65536, 100, 64, 512), 64); // never beyond a tile
    uint64_t b = 0;
    EXPECT_TRUE(parseByteSize("2G", b));
    EXPECT_EQ(b, uint64_t(2) << 30);
    EXPECT_TRUE(parseByteSize("300M", b));
    EXPECT_EQ(b, uint64_t(300) << 20);
    EXPECT_TRUE(parseByteSize("0", b));
    EXPECT_EQ(b, 0u);
    EXPECT_FALSE(parseByteSize("2X", b));
    EXPECT_FALSE(parseByteSize("", b));
    EXPECT_GE(defaultMemoryBudget(), uint64_t(256) << 20);
}

TEST(TiledBundle, RoundTripAndRegionReadsOnlyItsTiles) {
    Fixture f;
    const std::string dir = tempDir("roundtrip");
    const std::string path = dir + "/t.relume";
    TiledOptions o;
    o.tileSize = 32;
    auto st = encodeTiled(f.data, fastSettings(), o, path);
    ASSERT_TRUE(st) << st.status().message();
    EXPECT_EQ(st->tilesX, 3);
    EXPECT_EQ(st->tilesY, 3);
    EXPECT_EQ(st->overviewFactor, 2);
    EXPECT_EQ(st->bundleBytes, fs::file_size(path));
    EXPECT_TRUE(isTiledBundleFile(path));

    // A version-1 reader refuses it with a message that names the version.
    auto plain = loadBundle(path);
    ASSERT_FALSE(plain);
    EXPECT_NE(plain.status().message().find("version 2"), std::string::npos)
        << plain.status().message();

    auto reader = TiledBundleReader::open(path);
    ASSERT_TRUE(reader) << reader.status().message();
    TiledBundleReader& r = **reader;
    const TiledIndex& ix = r.index();
    EXPECT_EQ(ix.overviewWidth, 40);
    EXPECT_EQ(ix.overviewHeight, 36);
    EXPECT_EQ(ix.tile(2, 2).width, 16);
    EXPECT_EQ(ix.tile(2, 2).height, 8);
    const uint64_t opened = r.bytesRead();
    EXPECT_EQ(opened, kTiledHeaderSize + ix.indexSize);

    // One tile's region reads that tile alone.
    int ox = -1, oy = -1;
    auto one = r.region(40, 35, 10, 20, ox, oy, 2);
    ASSERT_TRUE(one) << one.status().message();
    EXPECT_EQ(ox, 32);
    EXPECT_EQ(oy, 32);
    EXPECT_EQ(one->layout.width, 32);
    EXPECT_EQ(r.bytesRead(), opened + ix.tile(1, 1).size);
    // Four tiles (a region across a corner): those four, nothing else.
    const uint64_t before = r.bytesRead();
    auto four = r.region(20, 20, 30, 30, ox, oy, 2);
    ASSERT_TRUE(four) << four.status().message();
    EXPECT_EQ(ox, 0);
    EXPECT_EQ(oy, 0);
    EXPECT_EQ(four->layout.width, 64);
    EXPECT_EQ(four->layout.height, 64);
    uint64_t expected = 0;
    for (auto [tx, ty] : r.tilesIn(20, 20, 30, 30))
        expected += ix.tile(tx, ty).size;
    EXPECT_EQ(r.tilesIn(20, 20, 30, 30).size(), 4u);
    EXPECT_EQ(r.bytesRead(), before + expected);
    EXPECT_LT(expected, st->tileBytes); // 4 of the 9 tiles (the 4 full-size ones)

    // The whole image from its tiles: every sample close to the input.
    auto whole = r.region(0, 0, 80, 72, ox, oy, 2);
    ASSERT_TRUE(whole) << whole.status().message();
    EXPECT_EQ(whole->layout.width, 80);
    EXPECT_EQ(whole->layout.height, 72);
    // Within 1.5 dB of the untiled encode at the same settings (tiles of 32 px pay for their
    // own streams' adaptation).
    EncodeSettings es = fastSettings();
    es.evaluate = true;
    es.block = 16; // the block a tiled bundle codes under auto
    auto plainEncode = encodeDataSet(f.data, es);
    ASSERT_TRUE(plainEncode);
    double sse = 0;
    for (int i = 0; i < f.data.count(); ++i) {
        const double p = psnrAgainst(f.data, i, whole->reconstruct(i), 0, 0);
        sse += 255.0 * 255.0 / std::pow(10.0, p / 10);
    }
    const double tiledPsnr = psnrFromMse(sse / f.data.count());
    EXPECT_GT(tiledPsnr, plainEncode->stats.metrics.psnr - 1.5)
        << "tiled " << tiledPsnr << " dB, untiled " << plainEncode->stats.metrics.psnr << " dB";
    EXPECT_GT(tiledPsnr, 25.0);
    // A tile decoded alone rebuilds what the joined model holds there (no filter: the joined
    // model also filters across the seams).
    auto t11 = r.tile(1, 1, 1);
    ASSERT_TRUE(t11);
    Model joined = *whole;
    joined.deblock = false;
    t11->deblock = false;
    const ImageF a = t11->reconstruct(5), b = cropImage(joined.reconstruct(5), 32, 32, 32, 32);
    ASSERT_EQ(a.data.size(), b.data.size());
    double maxDiff = 0;
    for (size_t k = 0; k < a.data.size(); ++k)
        maxDiff = std::max(maxDiff, double(std::abs(a.data[k] - b.data[k])));
    EXPECT_LT(maxDiff, 1e-6);

    // The overview: the whole image at half size, relit, close to the downsampled input.
    auto ov = r.overview(2);
    ASSERT_TRUE(ov) << ov.status().message();
    EXPECT_EQ(ov->layout.width, 40);
    EXPECT_EQ(ov->count, f.data.count());
    RelightEngine engine(std::make_shared<const Model>(*ov));
    Light l;
    l.dir = Eigen::Vector3d(0.3, 0.2, 0.9).normalized();
    const ImageF lit = engine.relight(std::span<const Light>(&l, 1));
    double sum = 0;
    for (float v : lit.data)
        sum += v;
    EXPECT_GT(sum / double(lit.data.size()), 0.02); // lit, not black

    // info: the whole image's header.
    auto info = r.info();
    ASSERT_TRUE(info) << info.status().message();
    EXPECT_EQ(info->header.layout.width, 80);
    EXPECT_EQ(info->header.count, 24);
    fs::remove_all(dir);
}

TEST(TiledBundle, OutOfCoreIdenticalAtAnyBudgetAndThreads) {
    const std::string dir = tempDir("ooc");
    SampleSceneOptions so;
    so.width = 96;
    so.height = 64;
    so.thetaCount = 3;
    so.phiCount = 4;
    ASSERT_TRUE(writeSampleDataSet(dir + "/in", so));
    EncodeSettings s = fastSettings();
    TiledOptions o;
    o.tileSize = 32;
    o.overviewMax = 16; // 12 x 8 (1/8): smaller than a tile, so a band's budget can be tight
    LoadOptions lo;
    // Unbounded: the stack read whole, then tiled.
    auto whole = encodeTiledFiles(dir + "/in", lo, s, o, dir + "/whole.relume");
    ASSERT_TRUE(whole) << whole.status().message();
    EXPECT_EQ(whole->budget, 0u);
    // A budget that holds one tile column of a band: three column groups per band row.
    // What the plan counts for one 32 x 32 tile under 12 lights, 12 components held (sample
    // blocks possible): 5 bytes a value, 16 a plane value (tiled_bundle.cpp).
    const uint64_t tileWork = 1024 * 12 * 3 * 5 + 1024 * 3 * 12 * 16;
    const uint64_t ovStack = uint64_t(12) * 8 * 12 * 3;
    o.memoryBudget = tileWork + ovStack + 96 * 32 * 3 + 12 * 32 * 32 * 3 + 1000;
    s.threads = 1;
    lo.threads = 1;
    auto tight = encodeTiledFiles(dir + "/in", lo, s, o, dir + "/tight.relume");
    ASSERT_TRUE(tight) << tight.status().message();
    EXPECT_GT(tight->columnGroups, 1);
    EXPECT_GT(tight->bands, 2);
    EXPECT_LE(tight->plannedBytes, o.memoryBudget);
    // A roomy budget, two threads: whole band rows.
    o.memoryBudget = uint64_t(1) << 30;
    s.threads = 2;
    lo.threads = 2;
    auto roomy = encodeTiledFiles(dir + "/in", lo, s, o, dir + "/roomy.relume");
    ASSERT_TRUE(roomy) << roomy.status().message();
    EXPECT_EQ(roomy->columnGroups, 1);
    const auto a = fileBytes(dir + "/whole.relume");
    EXPECT_FALSE(a.empty());
    EXPECT_EQ(a, fileBytes(dir + "/tight.relume"));
    EXPECT_EQ(a, fileBytes(dir + "/roomy.relume"));
    // A budget below one tile: refused, naming what it needs, no file left.
    o.memoryBudget = 1000;
    auto tiny = encodeTiledFiles(dir + "/in", lo, s, o, dir + "/tiny.relume");
    ASSERT_FALSE(tiny);
    EXPECT_NE(tiny.status().message().find("too small"), std::string::npos);
    EXPECT_FALSE(fs::exists(dir + "/tiny.relume"));
    fs::remove_all(dir);
}

TEST(TiledBundle, RefusesProfilePaperAndBadTileSizes) {
    Fixture f;
    const std::string dir = tempDir("refuse");
    TiledOptions o;
    o.tileSize = 24; // not a multiple of 16
    auto r = encodeTiled(f.data, fastSettings(), o, dir + "/x.relume");
    ASSERT_FALSE(r);
    EXPECT_NE(r.status().message().find("multiple of the block"), std::string::npos);
    o.tileSize = 32;
    EncodeSettings p = fastSettings();
    p.profile = Profile::Paper;
    r = encodeTiled(f.data, p, o, dir + "/x.relume");
    ASSERT_FALSE(r);
    EXPECT_NE(r.status().message().find("profile rd"), std::string::npos);
    EXPECT_FALSE(fs::exists(dir + "/x.relume"));
    fs::remove_all(dir);
}

TEST(TiledBundle, CorruptOrTruncatedFilesAreRefusedByName) {
    Fixture f;
    const std::string dir = tempDir("corrupt");
    const std::string path = dir + "/t.relume";
    TiledOptions o;
    o.tileSize = 32;
    ASSERT_TRUE(encodeTiled(f.data, fastSettings(), o, path));
    auto bytes = fileBytes(path);
    // Truncated: the index lies beyond the end.
    {
        std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + ptrdiff_t(bytes.size() / 2));
        ASSERT_TRUE(writeFileAtomic(dir + "/cut.relume", cut));
        auto r = TiledBundleReader::open(dir + "/cut.relume");
        ASSERT_FALSE(r);
        EXPECT_NE(r.status().message().find("cut.relume"), std::string::npos);
    }
    // A flipped byte in the index: its checksum.
    {
        std::vector<uint8_t> bad = bytes;
        bad[bad.size() - 10] ^= 0x40;
        ASSERT_TRUE(writeFileAtomic(dir + "/bad.relume", bad));
        auto r = TiledBundleReader::open(dir + "/bad.relume");
        ASSERT_FALSE(r);
        EXPECT_NE(r.status().message().find("checksum"), std::string::npos);
    }
    // A flipped byte inside a tile: that tile fails (naming it), the others decode.
    {
        auto good = TiledBundleReader::open(path);
        ASSERT_TRUE(good);
        const TileEntry t = (*good)->index().tile(1, 0);
        std::vector<uint8_t> bad = bytes;
        bad[t.offset + t.size / 2] ^= 0x01;
        ASSERT_TRUE(writeFileAtomic(dir + "/tile.relume", bad));
        auto r = TiledBundleReader::open(dir + "/tile.relume");
        ASSERT_TRUE(r);
        auto m = (*r)->tile(1, 0);
        ASSERT_FALSE(m);
        EXPECT_NE(m.status().message().find("tile at (32, 0)"), std::string::npos)
            << m.status().message();
        EXPECT_TRUE((*r)->tile(0, 0));
    }
    fs::remove_all(dir);
}

TEST(TiledBundle, ViewerCachesTilesUnderItsCap) {
    Fixture f;
    const std::string dir = tempDir("viewer");
    const std::string path = dir + "/t.relume";
    TiledOptions o;
    o.tileSize = 32;
    ASSERT_TRUE(encodeTiled(f.data, fastSettings(), o, path));
    auto probe = TiledBundleReader::open(path);
    ASSERT_TRUE(probe);
    auto t00 = (*probe)->tile(0, 0), t10 = (*probe)->tile(1, 0), t01 = (*probe)->tile(0, 1);
    ASSERT_TRUE(t00 && t10 && t01);
    const uint64_t b00 = modelBytes(*t00), b10 = modelBytes(*t10), b01 = modelBytes(*t01);
    // Room for (0, 0) and either of the others, not for all three.
    const uint64_t cap = b00 + std::max(b10, b01) + std::min(b10, b01) / 2;
    auto v = TiledViewer::open(path, cap, 1);
    ASSERT_TRUE(v) << v.status().message();
    TiledViewer& viewer = **v;
    ASSERT_TRUE(viewer.overview());
    EXPECT_EQ(viewer.overview()->layout.width, 40);
    ASSERT_TRUE(viewer.tile(0, 0));
    ASSERT_TRUE(viewer.tile(1, 0));
    ASSERT_TRUE(viewer.tile(0, 0)); // cached
    EXPECT_EQ(viewer.decodes(), 2u);
    ASSERT_TRUE(viewer.tile(0, 1)); // evicts (1, 0), the least recently used
    EXPECT_EQ(viewer.decodes(), 3u);
    EXPECT_LE(viewer.cachedBytes(), cap);
    EXPECT_EQ(viewer.cachedTiles(), 2);
    ASSERT_TRUE(viewer.tile(0, 0)); // still there
    EXPECT_EQ(viewer.decodes(), 3u);
    ASSERT_TRUE(viewer.tile(1, 0)); // was evicted: decoded again
    EXPECT_EQ(viewer.decodes(), 4u);
    // A relit region at full resolution, its size as asked.
    Light l;
    l.dir = Eigen::Vector3d(0, 0, 1);
    auto img = viewer.relightRegion(std::span<const Light>(&l, 1), 10, 10, 50, 30);
    ASSERT_TRUE(img) << img.status().message();
    EXPECT_EQ(img->width, 50);
    EXPECT_EQ(img->height, 30);
    fs::remove_all(dir);
}

TEST(RowReader, RowsMatchTheWholeImage) {
    const std::string dir = tempDir("rows");
    RawImage img;
    img.info = {37, 29, 3, SampleFormat::UInt8};
    img.u8.resize(size_t(37) * 29 * 3);
    for (size_t k = 0; k < img.u8.size(); ++k)
        img.u8[k] = uint8_t((k * 7) % 251);
    for (const char* ext : {".png", ".tif"}) {
        const std::string path = dir + "/a" + ext;
        ASSERT_TRUE(writeImage(path, img));
        RowReader r;
        ASSERT_TRUE(r.open(path));
        EXPECT_EQ(r.info().width, 37);
        RawImage rows;
        for (auto [y0, y1] : {std::pair{3, 9}, std::pair{9, 29}, std::pair{0, 4}}) { // last: back
            ASSERT_TRUE(r.readRows(y0, y1, rows)) << ext;
            ASSERT_EQ(rows.u8.size(), size_t(37) * (y1 - y0) * 3);
            EXPECT_TRUE(std::equal(rows.u8.begin(), rows.u8.end(),
                                   img.u8.begin() + ptrdiff_t(size_t(37) * y0 * 3)))
                << ext << " rows " << y0 << ".." << y1;
        }
        auto bad = r.readRows(20, 40, rows);
        EXPECT_FALSE(bad);
    }
    RowReader missing;
    auto s = missing.open(dir + "/none.png");
    ASSERT_FALSE(s);
    EXPECT_NE(s.message().find("none.png"), std::string::npos);
    fs::remove_all(dir);
}

// The streaming evaluation gives the figures of the images `decode` writes, exactly.
TEST(StreamingEvaluation, EqualsTheDecodedImages) {
    const DataSet d = test::smallSample(48, 4, 6);
    EncodeSettings s;
    s.k = 6;
    s.evaluate = false;
    auto r = encodeDataSet(d, s);
    ASSERT_TRUE(r);
    const Model& m = r->model;
    double total = 0;
    std::vector<double> perImage;
    for (int i = 0; i < d.count(); ++i) {
        const std::vector<uint8_t> ref = d.stack.display8(i);
        const std::vector<uint8_t> got = toDisplay8(m.reconstruct(i), m.transfer);
        double e = 0;
        for (size_t k = 0; k < ref.size(); ++k)
            e += (double(ref[k]) - got[k]) * (double(ref[k]) - got[k]);
        total += e;
        perImage.push_back(psnrFromMse(e / double(ref.size())));
    }
    for (int threads : {1, 2}) {
        auto e = evaluateModel(d, m, threads);
        ASSERT_TRUE(e);
        EXPECT_DOUBLE_EQ(e->mse, total / (double(d.count()) * 48 * 48 * 3));
        for (int i = 0; i < d.count(); ++i)
            EXPECT_DOUBLE_EQ(e->psnrPerImage[size_t(i)], perImage[size_t(i)]) << i;
    }
}

// 16-bit files, grey (one channel, replicated): read by rows exactly as loadDataSet reads them.
TEST(TiledBundle, SixteenBitGreyFilesOutOfCoreMatchInMemory) {
    const std::string dir = tempDir("u16");
    const int w = 72, h = 40, m = 6;
    std::vector<std::string> files;
    std::vector<Eigen::Vector3d> dirs;
    for (int i = 0; i < m; ++i) {
        RawImage img;
        img.info = {w, h, 1, SampleFormat::UInt16};
        img.u16.resize(size_t(w) * h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                img.u16[size_t(y) * w + x] =
                    uint16_t(20000 + 15000 * std::sin(0.1 * x + 0.7 * i) * std::cos(0.13 * y));
        files.push_back("g" + std::to_string(i) + ".png");
        ASSERT_TRUE(writeImage(dir + "/" + files.back(), img));
        const double a = 2 * 3.14159265 * i / m;
        dirs.push_back(Eigen::Vector3d(0.5 * std::cos(a), 0.5 * std::sin(a), 0.8).normalized());
    }
    ASSERT_TRUE(writeLightFile(dir + "/lights.lp", files, dirs));
    EncodeSettings s = fastSettings();
    TiledOptions o;
    o.tileSize = 32;
    o.overviewMax = 16;
    LoadOptions lo;
    auto whole = encodeTiledFiles(dir + "/lights.lp", lo, s, o, dir + "/a.relume");
    ASSERT_TRUE(whole) << whole.status().message();
    o.memoryBudget = 2 << 20;
    auto banded = encodeTiledFiles(dir + "/lights.lp", lo, s, o, dir + "/b.relume");
    ASSERT_TRUE(banded) << banded.status().message();
    EXPECT_GT(banded->bands, 1);
    EXPECT_EQ(fileBytes(dir + "/a.relume"), fileBytes(dir + "/b.relume"));
    auto r = TiledBundleReader::open(dir + "/b.relume");
    ASSERT_TRUE(r);
    int ox = 0, oy = 0;
    auto model = (*r)->region(0, 0, w, h, ox, oy);
    ASSERT_TRUE(model) << model.status().message();
    EXPECT_EQ(model->sourceFormat, SampleFormat::UInt16);
    auto data = loadDataSet(dir + "/lights.lp");
    ASSERT_TRUE(data);
    EXPECT_GT(psnrAgainst(*data, 2, model->reconstruct(2), 0, 0), 30.0);
    fs::remove_all(dir);
}

TEST(TiledBundle, CancelLeavesNoFile) {
    Fixture f;
    const std::string dir = tempDir("cancel");
    TiledOptions o;
    o.tileSize = 32;
    int calls = 0;
    auto r = encodeTiled(
        f.data, fastSettings(), o, dir + "/c.relume",
        [&](std::string_view stage, double) { return stage != "tiles" || ++calls < 5; });
    ASSERT_FALSE(r);
    EXPECT_EQ(r.status().code(), ErrorCode::Cancelled);
    EXPECT_TRUE(fs::is_empty(dir)) << "a cancelled encode left a file";
    fs::remove_all(dir);
}
