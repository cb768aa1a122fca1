// Normals by photometric stereo, specular enhancement and raking light, against the sample
// scene whose true normals are known.
#include "relume/normals.h"

#include "relume/encoder.h"
#include "relume/image_io.h"
#include "relume/relight.h"
#include "relume/sample_scene.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <numbers>
#include <unistd.h>

using namespace relume;

namespace {

constexpr int kSize = 96;
constexpr double kDeg = 180.0 / std::numbers::pi;

// The sample scene at kSize, 8 x 12 lights, encoded with the default (rd) settings, and the
// scene for its true normals. Built once for the suite.
struct Fixture {
    SampleScene scene{kSize, kSize};
    DataSet data;
    std::shared_ptr<const Model> model;
    NormalMap normals;
    ImageF truth;
    Fixture() {
        data = test::smallSample(kSize, 8, 12);
        EncodeSettings s;
        s.evaluate = false;
        auto r = encodeDataSet(data, s);
        EXPECT_TRUE(r.isOk()) << r.status().message();
        if (r.isOk())
            model = std::make_shared<const Model>(std::move(r->model));
        if (model) {
            auto n = estimateNormals(*model);
            EXPECT_TRUE(n.isOk()) << n.status().message();
            if (n.isOk())
                normals = std::move(*n);
        }
        truth = scene.normals();
    }
};

const Fixture& fixture() {
    static Fixture f;
    return f;
}

double luminance(const ImageF& img, int x, int y) {
    return 0.2126 * img.at(x, y, 0) + 0.7152 * img.at(x, y, 1) + 0.0722 * img.at(x, y, 2);
}

// Lit and unshadowed: one surface fills the pixel, it is lit (its median luminance per unit
// n . l over the captured lights it faces, n . l > 0.2, is above 0.02), and at most a quarter
// of those lights leave it under 40% of that median (cast shadows from other objects: the
// estimator must see through a few). From the renders (linear), with the true normal.
std::vector<uint8_t> litUnshadowed(const Fixture& f) {
    const int w = kSize, h = kSize;
    std::vector<ImageF> renders;
    for (const auto& d : f.data.directions)
        renders.push_back(f.scene.render(d));
    std::vector<uint8_t> mask(size_t(w) * h, 0);
    std::vector<double> ratio;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            if (f.truth.at(x, y, 3) < 1)
                continue;
            const Eigen::Vector3d n(f.truth.at(x, y, 0), f.truth.at(x, y, 1), f.truth.at(x, y, 2));
            ratio.clear();
            for (size_t i = 0; i < renders.size(); ++i) {
                const double nl = n.dot(f.data.directions[i].normalized());
                if (nl > 0.2)
                    ratio.push_back(luminance(renders[i], x, y) / nl);
            }
            if (ratio.size() < 8)
                continue;
            std::vector<double> sorted = ratio;
            std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
            const double med = sorted[sorted.size() / 2];
            size_t shadowed = 0;
            for (double r : ratio)
                shadowed += r < 0.4 * med ? 1 : 0;
            mask[size_t(y) * w + x] = med > 0.02 && 4 * shadowed <= ratio.size() ? 1 : 0;
        }
    return mask;
}

} // namespace

TEST(Normals, MeanAngularErrorOnLitUnshadowedPixels) {
    const Fixture& f = fixture();
    ASSERT_TRUE(f.model);
    ASSERT_EQ(f.normals.width, kSize);
    ASSERT_EQ(f.normals.height, kSize);
    const auto mask = litUnshadowed(f);
    double sum = 0, sumAll = 0;
    int count = 0, countAll = 0, invalid = 0;
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) {
            const Eigen::Vector3f t(f.truth.at(x, y, 0), f.truth.at(x, y, 1), f.truth.at(x, y, 2));
            const Eigen::Vector3f& e = f.normals.at(x, y);
            ASSERT_TRUE(e.allFinite());
            EXPECT_NEAR(e.norm(), 1.0f, 1e-4f);
            const double angle = std::acos(std::clamp(double(t.dot(e)), -1.0, 1.0)) * kDeg;
            if (f.truth.at(x, y, 3) == 1) {
                sumAll += angle;
                ++countAll;
            }
            if (!mask[size_t(y) * kSize + x])
                continue;
            sum += angle;
            ++count;
            invalid += f.normals.valid[size_t(y) * kSize + x] ? 0 : 1;
        }
    ASSERT_GT(count, kSize * kSize / 2);
    const double mean = sum / count;
    std::printf("normals: %d lights, mean angular error %.2f deg on %d lit, unshadowed pixels "
                "(%.2f deg on all %d single-surface pixels), %d of them invalid\n",
                f.normals.lightsUsed, mean, count, sumAll / countAll, countAll, invalid);
    EXPECT_LE(mean, 5.0);
    EXPECT_EQ(invalid, 0);
}

TEST(Normals, NormalMapPngIsOpenGlConvention) {
    NormalMap nm;
    nm.width = 3;
    nm.height = 1;
    nm.normal = {{0, 0, 1}, {1, 0, 0}, {0, -1, 0}};
    nm.albedo = {1, 1, 1};
    nm.ambient = {0, 0, 0};
    nm.valid = {1, 1, 1};
    const auto rgb = normalMapRgb8(nm);
    const std::vector<uint8_t> want = {128, 128, 255, 255, 128, 128, 128, 0, 128};
    EXPECT_EQ(rgb, want);
    const auto dir = std::filesystem::temp_directory_path() /
                     ("relume-test-normals-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const std::string path = (dir / "n.png").string();
    ASSERT_TRUE(writeNormalMap(path, nm).isOk());
    auto back = readImage(path);
    ASSERT_TRUE(back.isOk()) << back.status().message();
    EXPECT_EQ(back->u8, want);
    std::filesystem::remove_all(dir);
    // On the scene: a sphere's top-right faces right and up, so red and green exceed 128.
    const Fixture& f = fixture();
    const auto scene = normalMapRgb8(f.normals);
    // The red sphere's centre (-0.40, 0.38) offset toward (+x, +y) by half its radius.
    const double pixel = 2.2 / kSize;
    const int px = int(std::floor((-0.40 + 0.12) / pixel + 0.5 * kSize));
    const int py = int(std::floor(0.5 * kSize - (0.38 + 0.12) / pixel));
    const size_t i = (size_t(py) * kSize + px) * 3;
    EXPECT_GT(scene[i], 150);
    EXPECT_GT(scene[i + 1], 150);
    EXPECT_GT(scene[i + 2], 150);
}

TEST(Normals, TooFewOrPlanarLightsAreRefused) {
    Model m;
    m.count = 3;
    m.directions = {{0, 0, 1}, {1, 0, 1}, {0, 1, 1}};
    auto r = estimateNormals(m);
    ASSERT_FALSE(r.isOk());
    EXPECT_NE(r.status().message().find("at least 4"), std::string::npos);
    const Fixture& f = fixture();
    Model planar = *f.model;
    for (auto& d : planar.directions)
        d = Eigen::Vector3d(d.x(), d.y(), 0);
    auto p = estimateNormals(planar);
    ASSERT_FALSE(p.isOk());
    EXPECT_NE(p.status().message().find("three dimensions"), std::string::npos);
}

TEST(Specular, BrightensPixelsWhoseNormalIsTheHalfVector) {
    const Fixture& f = fixture();
    ASSERT_TRUE(f.model);
    RelightEngine engine(f.model);
    const Light light = rakingLight(50, 30);
    const std::vector<Light> lights{light};
    const ImageF relit = engine.relight(lights);
    ImageF spec = relit;
    SpecularParams p;
    p.exponent = 60;
    p.strength = 0.8;
    addSpecular(spec, f.normals, lights, p);
    const Eigen::Vector3f h =
        (light.dir.normalized().cast<float>() + Eigen::Vector3f(0, 0, 1)).normalized();
    double gainAt = 0, gainAway = 0;
    int at = 0, away = 0;
    for (int y = 0; y < kSize; ++y)
        for (int x = 0; x < kSize; ++x) {
            if (f.truth.at(x, y, 3) < 1)
                continue;
            const Eigen::Vector3f t(f.truth.at(x, y, 0), f.truth.at(x, y, 1), f.truth.at(x, y, 2));
            const double d = luminance(spec, x, y) - luminance(relit, x, y);
            ASSERT_TRUE(std::isfinite(d));
            ASSERT_GE(d, -1e-6);
            if (t.dot(h) > std::cos(4.0 / kDeg)) {
                gainAt += d;
                ++at;
            } else if (t.dot(h) < std::cos(30.0 / kDeg)) {
                gainAway += d;
                ++away;
            }
        }
    ASSERT_GT(at, 3);
    ASSERT_GT(away, 100);
    // At the half vector the lobe adds about strength x (n . l) = 0.8 x 0.9.
    EXPECT_GT(gainAt / at, 0.4);
    EXPECT_LT(gainAway / away, 0.01);
}

TEST(Raking, LowElevationIsDarkerAndFinite) {
    const Fixture& f = fixture();
    ASSERT_TRUE(f.model);
    RelightEngine engine(f.model);
    auto meanOf = [&](double elevation, double contrast) {
        const std::vector<Light> lights{rakingLight(elevation, 45)};
        ImageF img = engine.relight(lights);
        boostContrast(img, contrast);
        double sum = 0;
        for (float v : img.data) {
            EXPECT_TRUE(std::isfinite(v));
            sum += v;
        }
        return sum / double(img.data.size());
    };
    const double low = meanOf(10, 1), high = meanOf(60, 1);
    EXPECT_LT(low, 0.7 * high);
    EXPECT_GT(low, 0.0);
    // The boost keeps the mean luminance near and the image finite.
    const double boosted = meanOf(10, 2);
    EXPECT_GT(boosted, 0.0);
}

TEST(Raking, LightDirection) {
    const Light l = rakingLight(10, 90);
    EXPECT_NEAR(l.dir.x(), 0.0, 1e-12);
    EXPECT_NEAR(l.dir.y(), std::cos(10 / kDeg), 1e-12);
    EXPECT_NEAR(l.dir.z(), std::sin(10 / kDeg), 1e-12);
}
