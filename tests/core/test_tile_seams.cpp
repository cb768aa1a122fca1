// Tiles relit one by one as the whole image is (tileWithMargins, TiledViewer::relightTile): the
// deblocking filter runs across the tile seams with the neighbours' pixels, so a tiled bundle
// relit tile by tile equals the region of the whole image relit as one (relight --region),
// where the tiles relit alone leave every seam unfiltered.
#include "relume/deblock.h"
#include "relume/relight.h"
#include "relume/tiled_bundle.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace relume;

namespace {

std::vector<Light> twoLights() {
    Light a, b;
    a.dir = Eigen::Vector3d(0.3, 0.2, 0.93).normalized();
    b.dir = Eigen::Vector3d(-0.5, 0.1, 0.86).normalized();
    b.intensity = 0.6;
    return {a, b};
}

// Whether pixel (x, y) is next to a tile seam (a value the filter at the seam moves).
bool atSeam(int x, int y, int T) {
    return (x % T == 0 && x > 0) || x % T == T - 1 || (y % T == 0 && y > 0) || y % T == T - 1;
}

} // namespace

TEST(TileSeams, TilesRelitWithMarginsEqualTheWholeImageRelit) {
    const test::TempDir tmp("tile_seams", "relight");
    const std::string bundle =
        test::encodeSmallTiled(tmp.path.string(), 30); // coarse: seams the filter works on
    ASSERT_FALSE(bundle.empty());
    auto viewer = TiledViewer::open(bundle, uint64_t(64) << 20, 2);
    ASSERT_TRUE(viewer) << viewer.status().message();
    const TiledIndex& ix = (*viewer)->index();
    ASSERT_EQ(ix.tilesX, 3);
    ASSERT_EQ(ix.tilesY, 3);
    auto t0 = (*viewer)->tile(0, 0);
    ASSERT_TRUE(t0);
    ASSERT_TRUE(deblockParams(**t0).active()) << "the filter is off: nothing to test";
    const std::vector<Light> lights = twoLights();

    // relight --region of the whole image: the tiles joined and relit as one.
    auto whole = (*viewer)->relightRegion(lights, 0, 0, ix.width, ix.height);
    ASSERT_TRUE(whole) << whole.status().message();
    ImageF seamed(ix.width, ix.height, 3), alone(ix.width, ix.height, 3);
    for (int ty = 0; ty < ix.tilesY; ++ty)
        for (int tx = 0; tx < ix.tilesX; ++tx) {
            const TileEntry& e = ix.tile(tx, ty);
            auto lit = (*viewer)->relightTile(lights, tx, ty);
            ASSERT_TRUE(lit) << lit.status().message();
            ASSERT_EQ(lit->width, e.width);
            ASSERT_EQ(lit->height, e.height);
            auto model = (*viewer)->tile(tx, ty);
            ASSERT_TRUE(model);
            const ImageF own = RelightEngine(*model).relight(lights, 2);
            for (int y = 0; y < e.height; ++y)
                for (int x = 0; x < e.width; ++x)
                    for (int c = 0; c < 3; ++c) {
                        seamed.at(e.x + x, e.y + y, c) = lit->at(x, y, c);
                        alone.at(e.x + x, e.y + y, c) = own.at(x, y, c);
                    }
        }
    double seamedMax = 0, aloneSeamMax = 0, aloneInsideMax = 0;
    int aloneSeamMoved = 0;
    for (int y = 0; y < ix.height; ++y)
        for (int x = 0; x < ix.width; ++x)
            for (int c = 0; c < 3; ++c) {
                const double w = whole->at(x, y, c);
                seamedMax = std::max(seamedMax, std::abs(seamed.at(x, y, c) - w));
                const double d = std::abs(alone.at(x, y, c) - w);
                if (atSeam(x, y, ix.tileSize)) {
                    aloneSeamMax = std::max(aloneSeamMax, d);
                    aloneSeamMoved += d > 1e-4;
                } else {
                    aloneInsideMax = std::max(aloneInsideMax, d);
                }
            }
    std::printf("max |tile by tile - whole| %.3g with margins; tiles alone: %.3g at seams (%d "
                "values moved), %.3g elsewhere\n",
                seamedMax, aloneSeamMax, aloneSeamMoved, aloneInsideMax);
    EXPECT_LT(seamedMax, 1e-5);
    // Relit alone the tiles differ from the whole image at their seams only: what the margins
    // fix (the test would pass without them if this did not hold).
    EXPECT_GT(aloneSeamMax, 1e-3);
    EXPECT_GT(aloneSeamMoved, 20);
    EXPECT_LT(aloneInsideMax, 1e-5);

    // A region that ends next to a seam (x 31, y 31: the filter's p0) reads the tiles beyond
    // it too: its pixels are the whole image's.
    auto corner = (*viewer)->relightRegion(lights, 20, 20, 12, 12);
    ASSERT_TRUE(corner) << corner.status().message();
    double cornerMax = 0;
    for (int y = 0; y < 12; ++y)
        for (int x = 0; x < 12; ++x)
            for (int c = 0; c < 3; ++c)
                cornerMax =
                    std::max(cornerMax,
                             double(std::abs(corner->at(x, y, c) - whole->at(20 + x, 20 + y, c))));
    EXPECT_LT(cornerMax, 1e-5);

    TileMargins mg;
    auto withMargins = (*viewer)->tileWithMargins(1, 1, mg);
    ASSERT_TRUE(withMargins) << withMargins.status().message();
    EXPECT_EQ(mg.left, 16);
    EXPECT_EQ(mg.top, 16);
    EXPECT_EQ(mg.right, kSeamReach);
    EXPECT_EQ(mg.bottom, kSeamReach);
    EXPECT_EQ(withMargins->layout.width, 16 + 32 + kSeamReach);
    // The last tile (16 x 8): its margins are on the left and top only.
    auto last = (*viewer)->tileWithMargins(2, 2, mg);
    ASSERT_TRUE(last);
    EXPECT_EQ(mg.right, 0);
    EXPECT_EQ(mg.bottom, 0);
    EXPECT_EQ(last->layout.width, 16 + 16);
    EXPECT_EQ(last->layout.height, 16 + 8);
}

TEST(TileSeams, JoinedCutsAreTheJoinCutAndCornersAreNeeded) {
    const test::TempDir tmp("tile_seams", "join");
    const std::string bundle =
        test::encodeSmallTiled(tmp.path.string(), 30); // coarse: seams the filter works on
    ASSERT_FALSE(bundle.empty());
    auto reader = TiledBundleReader::open(bundle);
    ASSERT_TRUE(reader);
    std::vector<Model> tiles;
    for (int ty = 0; ty < 3; ++ty)
        for (int tx = 0; tx < 3; ++tx) {
            auto t = (*reader)->tile(tx, ty, 2);
            ASSERT_TRUE(t);
            tiles.push_back(std::move(*t));
        }
    std::vector<const Model*> ptrs;
    for (const Model& t : tiles)
        ptrs.push_back(&t);
    auto all = joinTiles(ptrs, 3, 3);
    ASSERT_TRUE(all);
    // A cut across the seams (16, 16, 50 x 45): the same samples as the whole join there.
    auto cut = joinTiles(ptrs, 3, 3, 16, 16, 50, 45);
    ASSERT_TRUE(cut) << cut.status().message();
    EXPECT_EQ(cut->layout.width, 50);
    EXPECT_EQ(cut->layout.height, 45);
    for (int i : {0, 7, 23}) {
        const ImageF a = cropImage(all->reconstructCoded(i), 16, 16, 50, 45);
        const ImageF b = cut->reconstructCoded(i);
        ASSERT_EQ(a.data.size(), b.data.size());
        for (size_t k = 0; k < a.data.size(); ++k)
            ASSERT_EQ(a.data[k], b.data[k]) << "sample " << i << " value " << k;
    }
    // Off the block grid, or a corner tile missing while both its sides are given: refused.
    EXPECT_FALSE(joinTiles(ptrs, 3, 3, 8, 0, 20, 20));
    std::array<const Model*, 9> around{};
    for (int i = 0; i < 9; ++i)
        around[size_t(i)] = ptrs[size_t(i)];
    around[0] = nullptr;
    TileMargins mg;
    auto noCorner = tileWithMargins(around, mg);
    ASSERT_FALSE(noCorner);
    EXPECT_NE(noCorner.status().message().find("corner"), std::string::npos);
    // Without the left column the tile's left edge is its own: no margin there.
    around[3] = around[6] = nullptr;
    auto noLeft = tileWithMargins(around, mg);
    ASSERT_TRUE(noLeft) << noLeft.status().message();
    EXPECT_EQ(mg.left, 0);
    EXPECT_EQ(mg.top, 16);
    EXPECT_EQ(noLeft->layout.width, 32 + kSeamReach);
}
