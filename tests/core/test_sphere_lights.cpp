// Light directions from a reflective sphere: the sample scene rendered with its black glossy
// reference sphere, whose true circle and lights are known.
#include "relume/sphere_lights.h"

#include "relume/color.h"
#include "relume/light_file.h"
#include "relume/light_grid.h"
#include "relume/sample_scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace relume;

namespace {

constexpr double kPi = std::numbers::pi;

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / kPi;
}

Eigen::Vector3d light(double elevationDeg, double azimuthDeg) {
    return anglesToDirection((90.0 - elevationDeg) * kPi / 180.0, azimuthDeg * kPi / 180.0);
}

// The luminance an 8-bit sRGB file of the render holds.
GrayImage renderGray(const SampleScene& scene, const Eigen::Vector3d& l) {
    const ImageF img = scene.render(l, 0);
    RawImage raw;
    raw.info = {img.width, img.height, 3, SampleFormat::UInt8};
    raw.u8.resize(img.data.size());
    for (size_t i = 0; i < img.data.size(); ++i)
        raw.u8[i] = linearToSrgb8(img.data[i]);
    return linearLuminance(raw);
}

SphereCircle trueCircle(int w, int h) {
    const SampleSphereCircle t = sampleSphereCircle(w, h);
    return {t.cx, t.cy, t.radius};
}

// Lights from 20 to 85 degrees of elevation, all around.
std::vector<Eigen::Vector3d> testLights() {
    std::vector<Eigen::Vector3d> l;
    const double elev[] = {20, 30, 45, 60, 75, 85};
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 2; ++j)
            l.push_back(light(elev[i], 37.0 * i + 180.0 * j + 10.0));
    return l;
}

struct TempDir {
    fs::path path;
    explicit TempDir(const std::string& tag) {
        path = fs::temp_directory_path() /
               ("relume-test-sphere-" + tag + "-" + std::to_string(::getpid()));
        fs::remove_all(path);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
};

} // namespace

TEST(SphereLights, MirrorGeometryRoundTrips) {
    const SphereCircle c{50.0, 40.0, 20.0};
    for (const Eigen::Vector3d& l : testLights()) {
        double x = 0, y = 0;
        ASSERT_TRUE(highlightPoint(c, l, x, y));
        const Eigen::Vector3d n = sphereNormalAt(c, x, y);
        EXPECT_LT(angleDeg(mirrorLight(n), l), 1e-6);
    }
    // Straight overhead: the highlight at the centre; from the right: to the right of it.
    double x = 0, y = 0;
    ASSERT_TRUE(highlightPoint(c, {0, 0, 1}, x, y));
    EXPECT_NEAR(x, 50.0, 1e-9);
    EXPECT_NEAR(y, 40.0, 1e-9);
    ASSERT_TRUE(highlightPoint(c, {1, 0, 0}, x, y)); // grazing: 45 degrees on the sphere
    EXPECT_NEAR(x, 50.0 + 20.0 * std::sqrt(0.5), 1e-9);
    ASSERT_TRUE(highlightPoint(c, {0, 1, 1}, x, y)); // from the top: y decreases
    EXPECT_LT(y, 40.0);
    EXPECT_FALSE(highlightPoint(c, {0, 0, -1}, x, y));
    EXPECT_NEAR(elevationDeg(light(30, 100)), 30.0, 1e-9);
}

// The target: within 2 degrees of the truth for lights above 15 degrees of elevation.
TEST(SphereLights, DirectionsFromTheRenderedSphereWithinTwoDegrees) {
    const int size = 128;
    const SampleScene scene(size, size, Backdrop::Lit, true);
    const SphereCircle c = trueCircle(size, size);
    double worst = 0, sum = 0;
    int n = 0;
    for (const Eigen::Vector3d& l : testLights()) {
        const Highlight hl = findHighlight(renderGray(scene, l), c);
        ASSERT_TRUE(hl.found) << "light at elevation " << elevationDeg(l) << ": " << hl.reason;
        const double err = angleDeg(hl.direction, l);
        EXPECT_LT(err, 2.0) << "light at elevation " << elevationDeg(l);
        EXPECT_GT(hl.confidence, 0.5);
        EXPECT_EQ(hl.blobs, 1);
        worst = std::max(worst, err);
        sum += err;
        ++n;
    }
    std::printf(
        "[sphere] %dx%d, radius %.2f px, %d lights: angular error max %.3f, mean %.3f deg\n", size,
        size, c.radius, n, worst, sum / n);
}

TEST(SphereLights, AutoDetectionFindsTheCircle) {
    const int size = 128;
    const SampleScene scene(size, size, Backdrop::Lit, true);
    std::vector<GrayImage> images;
    const auto lights = testLights();
    for (const Eigen::Vector3d& l : lights)
        images.push_back(renderGray(scene, l));
    auto det = detectSphere(images);
    ASSERT_TRUE(det) << det.status().message();
    const SphereCircle t = trueCircle(size, size);
    std::printf("[sphere] detected %s; truth %.2f,%.2f radius %.2f\n", det->describe().c_str(),
                t.cx, t.cy, t.radius);
    EXPECT_LT(std::hypot(det->circle.cx - t.cx, det->circle.cy - t.cy), 1.0);
    EXPECT_LT(std::abs(det->circle.radius - t.radius), 1.0);
    EXPECT_GT(det->edgePoints, 0);
    EXPECT_EQ(det->highlightImages, int(lights.size()));
    double worst = 0;
    for (size_t i = 0; i < lights.size(); ++i) {
        const Highlight hl = findHighlight(images[i], det->circle);
        ASSERT_TRUE(hl.found) << hl.reason;
        worst = std::max(worst, angleDeg(hl.direction, lights[i]));
    }
    std::printf("[sphere] with the detected circle: max error %.3f deg\n", worst);
    EXPECT_LT(worst, 5.0);
}

TEST(SphereLights, NoHighlightIsReportedNotGuessed) {
    const int size = 96;
    const SampleScene scene(size, size, Backdrop::Lit, true);
    const SphereCircle c = trueCircle(size, size);
    // A light from under the table: the camera sees no highlight on the sphere.
    const Highlight below = findHighlight(renderGray(scene, {0.3, 0.2, -0.9}), c);
    EXPECT_FALSE(below.found);
    EXPECT_NE(below.reason.find("no bright spot"), std::string::npos) << below.reason;
    // Somewhere else than the sphere: the blue matte sphere (too spread) or a bare table.
    const Highlight wrong = findHighlight(renderGray(scene, light(50, 30)), {30.0, 70.0, 10.0});
    EXPECT_FALSE(wrong.found);
    EXPECT_FALSE(wrong.reason.empty());
    // Circles off the image, absurd or not a number: reported, no crash.
    for (const SphereCircle& off : {SphereCircle{-500, 40, 20}, SphereCircle{40, 40, 1e12},
                                    SphereCircle{std::nan(""), 40, 20}}) {
        const Highlight h = findHighlight(renderGray(scene, light(50, 30)), off);
        EXPECT_FALSE(h.found);
        EXPECT_FALSE(h.reason.empty());
    }
    // A matte grey ball (nothing stands out of its lit side), and a black one with a broad
    // glossy lobe (too spread out to be a light's mirror image).
    const SphereCircle m{32, 32, 24};
    auto ball = [&](bool glossy) {
        GrayImage g;
        g.width = g.height = 64;
        g.data.assign(64 * 64, 0.02f);
        const Eigen::Vector3d l = light(45, 0), half = (l + Eigen::Vector3d::UnitZ()).normalized();
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 64; ++x) {
                if (std::hypot(x - 32.0, y - 32.0) >= 24)
                    continue;
                const Eigen::Vector3d nrm = sphereNormalAt(m, x, y);
                const double a = std::acos(std::clamp(nrm.dot(half), -1.0, 1.0));
                g.data[size_t(y) * 64 + size_t(x)] =
                    glossy ? float(0.02 + 0.9 * std::exp(-a * a / (2 * 0.35 * 0.35)))
                           : float(0.02 + 0.6 * std::max(0.0, nrm.dot(l)));
            }
        return g;
    };
    const Highlight matte = findHighlight(ball(false), m);
    EXPECT_FALSE(matte.found);
    EXPECT_NE(matte.reason.find("nothing stands out"), std::string::npos) << matte.reason;
    const Highlight spread = findHighlight(ball(true), m);
    EXPECT_FALSE(spread.found);
    EXPECT_NE(spread.reason.find("too spread out"), std::string::npos) << spread.reason;
}

TEST(SphereLights, FromFilesToALightFile) {
    TempDir dir("files");
    SampleSceneOptions o;
    o.width = o.height = 112;
    o.thetaCount = 4; // elevations 78.75, 56.25, 33.75, 11.25
    o.phiCount = 3;
    o.sphere = true;
    ASSERT_TRUE(writeSampleDataSet(dir.path.string(), o).isOk());
    auto truth = parseLightFile((dir.path / "lights.lp").string());
    ASSERT_TRUE(truth);
    auto files = listImageFiles(dir.path.string());
    ASSERT_TRUE(files) << files.status().message();
    ASSERT_EQ(files->size(), 12u);

    SphereLightsOptions so;
    const SampleSphereCircle t = sampleSphereCircle(o.width, o.height);
    so.autoDetect = false;
    so.circle = {t.cx, t.cy, t.radius};
    auto res = lightsFromSphere(*files, so);
    ASSERT_TRUE(res) << res.status().message();
    for (size_t i = 0; i < files->size(); ++i) {
        const Highlight& hl = res->highlights[i];
        const Eigen::Vector3d& l = (*truth)[i].dir;
        if (elevationDeg(l) > 15) {
            ASSERT_TRUE(hl.found) << (*files)[i] << ": " << hl.reason;
            EXPECT_LT(angleDeg(hl.direction, l), 2.0) << (*files)[i];
        }
    }
    const fs::path lp = dir.path / "sphere.lp";
    int written = 0;
    ASSERT_TRUE(writeSphereLightFile(lp.string(), *res, 0.0, &written).isOk());
    EXPECT_EQ(written, res->found());
    auto back = parseLightFile(lp.string());
    ASSERT_TRUE(back) << back.status().message();
    ASSERT_EQ(int(back->size()), written);
    EXPECT_EQ((*back)[0].file, "img_000_000.png"); // relative to the .lp's folder

    // --sphere auto on the files.
    SphereLightsOptions autoOpt;
    auto det = lightsFromSphere(*files, autoOpt);
    ASSERT_TRUE(det) << det.status().message();
    EXPECT_TRUE(det->detected);
    EXPECT_LT(std::hypot(det->circle.cx - t.cx, det->circle.cy - t.cy), 1.0);
    EXPECT_LT(std::abs(det->circle.radius - t.radius), 1.0);

    // A circle that does not fit, and an image of another size, are errors that say so.
    so.circle = {100.0, 50.0, 40.0};
    auto bad = lightsFromSphere(*files, so);
    ASSERT_FALSE(bad);
    EXPECT_NE(bad.status().message().find("does not fit"), std::string::npos);
    SampleSceneOptions small = o;
    small.width = small.height = 64;
    small.thetaCount = small.phiCount = 1;
    TempDir other("other");
    ASSERT_TRUE(writeSampleDataSet(other.path.string(), small).isOk());
    std::vector<std::string> mixed = *files;
    mixed.push_back((other.path / "img_000_000.png").string());
    so.circle = {t.cx, t.cy, t.radius};
    auto odd = lightsFromSphere(mixed, so);
    ASSERT_FALSE(odd);
    EXPECT_NE(odd.status().message().find(mixed.back()), std::string::npos)
        << odd.status().message();
    EXPECT_NE(odd.status().message().find("64x64"), std::string::npos);
}

TEST(SphereLights, SampleWithoutTheSphereIsUnchanged) {
    // The reference sphere only adds: away from it (and its shadow) the render is the same.
    const SampleScene plain(64, 64), with(64, 64, Backdrop::Lit, true);
    const Eigen::Vector3d l = light(80, 200); // a short shadow
    const ImageF a = plain.render(l), b = with.render(l);
    const SphereCircle c = trueCircle(64, 64);
    int differ = 0, far = 0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            if (std::hypot(x - c.cx, y - c.cy) < c.radius + 8)
                continue;
            ++far;
            for (int k = 0; k < 3; ++k)
                differ += a.at(x, y, k) != b.at(x, y, k);
        }
    EXPECT_GT(far, 3000);
    EXPECT_EQ(differ, 0);
}
