// Relighting from the compressed model: interpolation between light samples against ground
// truth, additivity of lights, colour.
#include "relume/encoder.h"
#include "relume/metrics.h"
#include "relume/relight.h"
#include "relume/sample_scene.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <cstring>

using namespace relume;

namespace {

double psnr8(const ImageF& a, const ImageF& b) {
    const auto x = toDisplay8(a, Transfer::SRGB), y = toDisplay8(b, Transfer::SRGB);
    double s = 0;
    for (size_t i = 0; i < x.size(); ++i)
        s += (double(x[i]) - y[i]) * (double(x[i]) - y[i]);
    return psnrFromMse(s / double(x.size()));
}

struct Fixture {
    SampleSceneOptions o;
    DataSet data;
    std::shared_ptr<const Model> model;
    Fixture() {
        o.width = o.height = 64;
        o.thetaCount = 12;
        o.phiCount = 16;
        data = makeSampleDataSet(o);
        EncodeSettings s;
        s.evaluate = false;
        s.k = 16;
        s.rateEigen = 4;
        s.rateCoeff = 6;
        auto r = encodeDataSet(data, s);
        EXPECT_TRUE(r.isOk()) << r.status().message();
        model = std::make_shared<const Model>(std::move(r->model));
    }
};

const Fixture& fixture() {
    static Fixture f;
    return f;
}

} // namespace

TEST(Relight, AtASampleDirectionEqualsThatSampleRebuilt) {
    const auto& f = fixture();
    RelightEngine engine(f.model);
    const int i = 37;
    Light l;
    l.dir = f.model->directions[size_t(i)];
    ImageF a = engine.relight(std::span(&l, 1));
    ImageF b = f.model->reconstruct(i);
    for (size_t j = 0; j < a.data.size(); ++j)
        ASSERT_NEAR(a.data[j], b.data[j], 1e-4);
}

TEST(Relight, BetweenGridSamplesMatchesTheSceneRenderedThere) {
    const auto& f = fixture();
    RelightEngine engine(f.model);
    SampleScene scene(f.o.width, f.o.height);
    // Halfway between grid rows and columns.
    const auto& g = f.model->grid;
    ASSERT_TRUE(g.isGrid);
    for (int t : {3, 7}) {
        const double theta = 0.5 * (g.theta[size_t(t)] + g.theta[size_t(t + 1)]);
        const double phi = 0.5 * (g.phi[5] + g.phi[6]);
        Light l;
        l.dir = anglesToDirection(theta, phi);
        ImageF relit = engine.relight(std::span(&l, 1));
        ImageF truth = scene.render(l.dir);
        // The floor is interpolating the original images with the same weights (shadows
        // move between samples); compression may cost little on top of that.
        ImageF blend(truth.width, truth.height, 3);
        for (const SampleWeight& w : engine.interpolator().weights(l.dir)) {
            const ImageF orig = f.data.stack.linearImage(w.sample);
            for (size_t j = 0; j < blend.data.size(); ++j)
                blend.data[j] += float(w.weight) * orig.data[j];
        }
        const double floor = psnr8(blend, truth), got = psnr8(relit, truth);
        EXPECT_GT(got, floor - 3.0) << "theta row " << t << ", interpolation floor " << floor;
        EXPECT_GT(got, 22.0) << "theta row " << t;
    }
}

TEST(Relight, TwoLightsEqualTheSumOfEachAlone) {
    const auto& f = fixture();
    RelightEngine engine(f.model);
    Light a, b;
    a.dir = Eigen::Vector3d(0.4, 0.3, 0.85).normalized();
    a.intensity = 0.7;
    b.dir = Eigen::Vector3d(-0.5, -0.2, 0.6).normalized();
    b.intensity = 1.3;
    b.color = Eigen::Vector3d(1.0, 0.5, 0.25);
    const Light both[2] = {a, b};
    ImageF sum = engine.relight(both);
    ImageF ia = engine.relight(std::span(&a, 1)), ib = engine.relight(std::span(&b, 1));
    for (size_t j = 0; j < sum.data.size(); ++j)
        ASSERT_NEAR(sum.data[j], ia.data[j] + ib.data[j], 1e-4);
    // And the ground truth is additive too: the scene rendered under both is the sum.
    SampleScene scene(f.o.width, f.o.height);
    ImageF ta = scene.render(a.dir), tb = scene.render(b.dir);
    double energyRelit = 0, energyTruth = 0;
    for (size_t j = 0; j < sum.data.size(); ++j) {
        energyRelit += sum.data[j];
        energyTruth += a.intensity * ta.data[j] + b.intensity * b.color[long(j % 3)] * tb.data[j];
    }
    EXPECT_NEAR(energyRelit / energyTruth, 1.0, 0.05);
}

TEST(Relight, ColouredLightTintsChannelsAndZeroLightIsBlack) {
    const auto& f = fixture();
    RelightEngine engine(f.model);
    Light red;
    red.dir = Eigen::Vector3d(0, 0, 1);
    red.color = Eigen::Vector3d(1, 0, 0);
    ImageF img = engine.relight(std::span(&red, 1));
    double r = 0, g = 0;
    for (size_t j = 0; j < img.data.size(); j += 3) {
        r += img.data[j];
        g += std::abs(img.data[j + 1]);
    }
    EXPECT_GT(r, 10.0);
    EXPECT_LT(g, 1e-6);
    Light off = red;
    off.intensity = 0;
    ImageF dark = engine.relight(std::span(&off, 1));
    for (float v : dark.data)
        ASSERT_EQ(v, 0.0f);
}

TEST(Relight, ScatteredDirectionsInterpolate) {
    // Scattered lights: every third grid sample, shuffled (no longer a product grid).
    const auto& f = fixture();
    DataSet d;
    d.stack.allocate(f.data.stack.width, f.data.stack.height, 0, SampleFormat::UInt8,
                     Transfer::SRGB);
    std::vector<int> pick;
    for (int i = 0; i < f.data.count(); i += 3)
        pick.push_back(i);
    d.stack.allocate(f.data.stack.width, f.data.stack.height, int(pick.size()),
                     SampleFormat::UInt8, Transfer::SRGB);
    const size_t bytes = size_t(f.data.stack.width) * f.data.stack.height * 3;
    for (size_t j = 0; j < pick.size(); ++j) {
        std::memcpy(d.stack.u8Image(int(j)), f.data.stack.u8.data() + size_t(pick[j]) * bytes,
                    bytes);
        d.names.push_back(f.data.names[size_t(pick[j])]);
        d.directions.push_back(f.data.directions[size_t(pick[j])]);
    }
    d.grid = detectGrid(d.directions);
    ASSERT_FALSE(d.grid.isGrid);
    EncodeSettings s;
    s.evaluate = false;
    auto r = encodeDataSet(d, s);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    RelightEngine engine(std::make_shared<const Model>(std::move(r->model)));
    SampleScene scene(f.o.width, f.o.height);
    Light l;
    l.dir = anglesToDirection(0.6, 1.0);
    const auto w = engine.interpolator().weights(l.dir);
    EXPECT_LE(w.size(), 3u);
    EXPECT_GT(psnr8(engine.relight(std::span(&l, 1)), scene.render(l.dir)), 22.0);
}

TEST(Relight, ParsesLightArguments) {
    Light l;
    std::string err;
    ASSERT_TRUE(parseLight("0,0,2", l, err));
    EXPECT_NEAR(l.dir.z(), 1.0, 1e-12);
    ASSERT_TRUE(parseLight("1,0,0,2.5,1,0.5,0", l, err));
    EXPECT_EQ(l.intensity, 2.5);
    EXPECT_EQ(l.color.y(), 0.5);
    EXPECT_FALSE(parseLight("0,0,0", l, err));
    EXPECT_NE(err.find("zero vector"), std::string::npos);
    EXPECT_FALSE(parseLight("1,2", l, err));
    EXPECT_FALSE(parseLight("1,x,2", l, err));
}
