#include "relume/sample_scene.h"

#include "relume/color.h"
#include "relume/light_file.h"
#include "relume/light_grid.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace relume;

namespace {

constexpr double kPi = std::numbers::pi;
double deg(double d) {
    return d * kPi / 180.0;
}

struct TempDir {
    fs::path path;
    explicit TempDir(const std::string& tag) {
        path = fs::temp_directory_path() /
               ("relume-test-sample_scene-" + tag + "-" + std::to_string(::getpid()));
        fs::remove_all(path);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
};

// Pixel of world point (x, y): the view spans 2.2 units across the smaller side, centred.
void pixelOf(int w, int h, double x, double y, int& px, int& py) {
    const double pixel = 2.2 / std::min(w, h);
    px = int(std::floor(x / pixel + 0.5 * w));
    py = int(std::floor(0.5 * h - y / pixel));
}

double luminance(const ImageF& img, int x, int y) {
    return 0.299 * img.at(x, y, 0) + 0.587 * img.at(x, y, 1) + 0.114 * img.at(x, y, 2);
}

} // namespace

TEST(SampleScene, GridDirectionsAreThetaMajor) {
    auto dirs = SampleScene::gridDirections(3, 4);
    ASSERT_EQ(dirs.size(), 12u);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 4; ++j) {
            double t, p;
            directionToAngles(dirs[size_t(i * 4 + j)], t, p);
            EXPECT_NEAR(t, (i + 0.5) / 3 * kPi / 2, 1e-12);
            EXPECT_NEAR(p, j / 4.0 * 2 * kPi, 1e-12);
            EXPECT_NEAR(dirs[size_t(i * 4 + j)].norm(), 1.0, 1e-15);
        }
    LightGrid g = detectGrid(dirs);
    EXPECT_TRUE(g.isGrid);
    EXPECT_TRUE(g.phiWraps);
    EXPECT_TRUE(SampleScene::gridDirections(0, 4).empty());
}

TEST(SampleScene, ImagesChangeWithTheLight) {
    SampleScene scene(64, 48);
    EXPECT_EQ(scene.width(), 64);
    EXPECT_EQ(scene.height(), 48);
    ImageF a = scene.render(anglesToDirection(deg(20), deg(0)));
    ImageF b = scene.render(anglesToDirection(deg(60), deg(135)));
    ASSERT_EQ(a.data.size(), size_t(64 * 48 * 3));
    double diff = 0;
    for (size_t k = 0; k < a.data.size(); ++k) {
        EXPECT_TRUE(std::isfinite(a.data[k]) && a.data[k] >= 0.0f);
        diff += std::abs(a.data[k] - b.data[k]);
    }
    EXPECT_GT(diff / double(a.data.size()), 0.02);
}

TEST(SampleScene, FrontalLightIsWellExposedWithFlatBackdrop) {
    SampleScene scene(256, 256);
    ImageF img = scene.render({0, 0, 1});
    std::vector<float> v = img.data;
    std::sort(v.begin(), v.end());
    const float p99 = v[size_t(0.99 * double(v.size()))];
    EXPECT_GT(p99, 0.5f);
    EXPECT_LE(p99, 1.0f);
    // The top-left 16x16 block is backdrop: one flat colour.
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x)
            for (int c = 0; c < 3; ++c)
                EXPECT_EQ(img.at(x, y, c), img.at(0, 0, c));
    // The table is textured: its centre region is not flat.
    float lo = 1e9f, hi = -1e9f;
    for (int y = 120; y < 136; ++y)
        for (int x = 150; x < 166; ++x) {
            lo = std::min(lo, img.at(x, y, 0));
            hi = std::max(hi, img.at(x, y, 0));
        }
    EXPECT_GT(hi - lo, 0.02f);
}

TEST(SampleScene, CastShadowIsDarker) {
    // The red sphere (centre (-0.40, 0.38, 0.24), radius 0.24, see sample_scene.cpp) lit from
    // 30 degrees above the horizon at phi = 180 casts its shadow towards +x: the shadow of its
    // centre falls on the table at x = -0.40 + 0.24 * tan(60 deg).
    const int w = 128, h = 128;
    SampleScene scene(w, h);
    int px, py;
    pixelOf(w, h, -0.40 + 0.24 * std::tan(deg(60)), 0.38, px, py);
    ImageF shadowed = scene.render(anglesToDirection(deg(60), deg(180)));
    ImageF lit = scene.render(anglesToDirection(deg(60), deg(0))); // same N.L on the table
    EXPECT_LT(luminance(shadowed, px, py), 0.3 * luminance(lit, px, py));
    EXPECT_GT(luminance(lit, px, py), 0.05);
}

TEST(SampleScene, RenderIsDeterministicAndHandlesAnyDirection) {
    SampleScene scene(40, 30);
    const Eigen::Vector3d d = Eigen::Vector3d(0.3, -0.2, 0.7);
    EXPECT_EQ(scene.render(d, 1).data, scene.render(d, 2).data);
    EXPECT_EQ(scene.render(d).data, scene.render(2.5 * d, 1).data); // length does not matter
    for (const Eigen::Vector3d& odd : {Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(1, 0, 0),
                                       Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(NAN, 0, 1)}) {
        ImageF img = scene.render(odd);
        for (float v : img.data)
            EXPECT_TRUE(std::isfinite(v) && v >= 0.0f);
    }
    // No light at all: only the fill term, darker than any lit image.
    ImageF none = scene.render(Eigen::Vector3d::Zero());
    ImageF top = scene.render({0, 0, 1});
    double sumNone = 0, sumTop = 0;
    for (size_t k = 0; k < none.data.size(); ++k) {
        sumNone += none.data[k];
        sumTop += top.data[k];
    }
    EXPECT_LT(sumNone, 0.1 * sumTop);
}

TEST(SampleScene, InMemorySetMatchesRender) {
    SampleSceneOptions o;
    o.width = 48;
    o.height = 32;
    o.thetaCount = 3;
    o.phiCount = 4;
    DataSet set = makeSampleDataSet(o);
    EXPECT_EQ(set.source, "sample");
    ASSERT_EQ(set.count(), 12);
    EXPECT_EQ(set.names[0], "img_000_000.png");
    EXPECT_EQ(set.names[7], "img_001_003.png");
    EXPECT_TRUE(set.grid.isGrid);
    EXPECT_EQ(set.stack.format, SampleFormat::UInt8);
    EXPECT_EQ(set.stack.transfer, Transfer::SRGB);
    SampleScene scene(48, 32);
    for (int k : {0, 5, 11}) {
        ImageF img = scene.render(set.directions[size_t(k)]);
        auto bytes = set.stack.display8(k);
        for (size_t v = 0; v < img.data.size(); ++v) {
            EXPECT_EQ(bytes[v], linearToSrgb8(img.data[v]));
            // Linear values agree within half an 8-bit sRGB step.
            const float back = set.stack.linear(k, int(v / 3) % 48, int(v / 3) / 48, int(v % 3));
            EXPECT_LE(std::abs(linearToSrgb(std::min(img.data[v], 1.0f)) - linearToSrgb(back)),
                      0.5f / 255.0f + 1e-4f);
        }
    }
}

TEST(SampleScene, WritesAFolderThatLoadsBackIdentically) {
    TempDir dir("write");
    SampleSceneOptions o;
    o.width = 24;
    o.height = 16;
    o.thetaCount = 2;
    o.phiCount = 3;
    std::vector<double> fractions;
    Status s = writeSampleDataSet(dir.path.string(), o, [&](std::string_view stage, double f) {
        EXPECT_EQ(stage, "render");
        fractions.push_back(f);
        return true;
    });
    ASSERT_TRUE(s.isOk()) << s.message();
    EXPECT_TRUE(fs::exists(dir.path / "img_001_002.png"));
    ASSERT_FALSE(fractions.empty());
    EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
    auto loaded = loadDataSet(dir.path.string());
    ASSERT_TRUE(loaded.isOk()) << loaded.status().message();
    DataSet mem = makeSampleDataSet(o);
    EXPECT_EQ(loaded->names, mem.names);
    EXPECT_EQ(loaded->stack.u8, mem.stack.u8);
    ASSERT_EQ(loaded->directions.size(), mem.directions.size());
    for (size_t k = 0; k < mem.directions.size(); ++k)
        EXPECT_NEAR((loaded->directions[k] - mem.directions[k]).norm(), 0.0, 1e-15);
    EXPECT_TRUE(loaded->grid.isGrid);
}

TEST(SampleScene, CancelledWriteLeavesNoLightFile) {
    TempDir dir("cancel");
    SampleSceneOptions o;
    o.width = 16;
    o.height = 16;
    o.thetaCount = 2;
    o.phiCount = 2;
    int calls = 0;
    Status s = writeSampleDataSet(dir.path.string(), o,
                                  [&](std::string_view, double) { return ++calls < 2; });
    ASSERT_FALSE(s.isOk());
    EXPECT_EQ(s.code(), ErrorCode::Cancelled);
    EXPECT_FALSE(fs::exists(dir.path / "lights.lp"));
}

TEST(SampleScene, WriteRejectsBadOptions) {
    TempDir dir("bad");
    SampleSceneOptions o;
    o.width = 0;
    EXPECT_EQ(writeSampleDataSet(dir.path.string(), o).code(), ErrorCode::InvalidArgument);
    o.width = 8;
    o.phiCount = 1000;
    EXPECT_EQ(writeSampleDataSet(dir.path.string(), o).code(), ErrorCode::InvalidArgument);
    // A file where the folder should be.
    fs::create_directories(dir.path);
    std::FILE* f = std::fopen((dir.path / "file").c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fclose(f);
    o.phiCount = 2;
    o.thetaCount = 2;
    Status s = writeSampleDataSet((dir.path / "file").string(), o);
    ASSERT_FALSE(s.isOk());
    EXPECT_NE(s.message().find((dir.path / "file").string()), std::string::npos) << s.message();
}

TEST(SampleScene, DarkBackdropIsTheSameUnderEveryLight) {
    SampleScene lit(128, 128), dark(128, 128, Backdrop::Dark);
    const std::vector<Eigen::Vector3d> dirs = {{0, 0, 1}, {0.7, 0.1, 0.7}, {-0.2, -0.9, 0.3}};
    std::vector<ImageF> d, l;
    for (const auto& v : dirs) {
        d.push_back(dark.render(v));
        l.push_back(lit.render(v));
    }
    // Pixel (2, 2) is floor: constant on the dark backdrop (the fill only), lit otherwise.
    for (size_t i = 1; i < dirs.size(); ++i)
        for (int c = 0; c < 3; ++c) {
            EXPECT_EQ(d[i].at(2, 2, c), d[0].at(2, 2, c));
            EXPECT_NE(l[i].at(2, 2, c), l[0].at(2, 2, c));
        }
    EXPECT_LT(d[0].at(2, 2, 1), 0.05f * l[0].at(2, 2, 1) + 0.01f);
    // The table itself is lit the same way on both.
    int px = 0, py = 0;
    pixelOf(128, 128, 0.3, -0.3, px, py);
    for (size_t i = 0; i < dirs.size(); ++i)
        EXPECT_EQ(d[i].at(px, py, 0), l[i].at(px, py, 0));
    Backdrop b = Backdrop::Lit;
    EXPECT_TRUE(parseBackdrop("dark", b));
    EXPECT_EQ(b, Backdrop::Dark);
    EXPECT_STREQ(backdropName(b), "dark");
    EXPECT_FALSE(parseBackdrop("black", b));
}
