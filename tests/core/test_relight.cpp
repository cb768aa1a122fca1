// Relighting from the compressed model: interpolation between light samples against ground
// truth, additivity of lights, colour.
#include "relume/encoder.h"
#include "relume/metrics.h"
#include "relume/relight.h"
#include "relume/sample_scene.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>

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
    d.stack.allocate(f.data.stack.width, f.data.stack.height, int(pick.size()), SampleFormat::UInt8,
                     Transfer::SRGB);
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

namespace {

// A small model with random planes and coefficients (no encode): size not a multiple of the
// block, a light grid, and optionally a rank map. Components beyond a block's rank get
// nonzero garbage in both the eigenimages and the coefficients, which a render must ignore.
std::shared_ptr<const Model> randomModel(ColorMode color, bool ranked, unsigned seed) {
    Model m;
    m.layout = BlockLayout(45, 37, 16);
    m.k = 3;
    m.color = color;
    for (int t = 0; t < 3; ++t)
        for (int p = 0; p < 4; ++p) {
            m.directions.push_back(anglesToDirection(0.2 + 0.4 * t, 1.5 * p));
            std::string name = std::to_string(m.names.size());
            name += ".png";
            m.names.push_back(name);
        }
    m.count = int(m.directions.size());
    m.grid = detectGrid(m.directions);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1, 1);
    const int nc = m.components(), blocks = m.layout.count();
    m.eigenRgb.resize(size_t(nc) * m.planeSize() * 3);
    for (float& v : m.eigenRgb)
        v = u(rng);
    m.meanRgb.resize(m.planeSize() * 3);
    for (float& v : m.meanRgb)
        v = u(rng) + 1.5f;
    m.coeff.resize(size_t(m.count) * nc * blocks);
    for (float& v : m.coeff)
        v = u(rng);
    if (ranked) {
        std::uniform_int_distribution<int> r(0, m.k);
        m.rank.resize(size_t(m.groups()) * blocks);
        for (uint8_t& v : m.rank)
            v = uint8_t(r(rng));
    }
    return std::make_shared<const Model>(std::move(m));
}

// The frame computed the plain way, pixel by pixel: the mean plus every component the pixel's
// block keeps.
ImageF referenceFrame(const Model& m, const LightCombination& comb) {
    const BlockLayout& L = m.layout;
    const int nc = m.components(), blocks = L.count();
    ImageF out(L.width, L.height, 3);
    for (int y = 0; y < L.height; ++y)
        for (int x = 0; x < L.width; ++x) {
            const int b = L.blockOf(x, y);
            const size_t p = size_t(y) * L.paddedWidth + size_t(x);
            for (int c = 0; c < 3; ++c) {
                double v = double(comb.meanWeight[c]) * m.meanRgb[p * 3 + size_t(c)];
                for (int j = 0; j < nc; ++j)
                    if (j % m.k < m.rankOf(j / m.k, b))
                        v += double(comb.coeff[(size_t(c) * nc + j) * blocks + b]) *
                             m.eigenRgb[(size_t(j) * m.planeSize() + p) * 3 + size_t(c)];
                out.at(x, y, c) = float(v);
            }
        }
    return out;
}

void expectNear(const ImageF& a, const ImageF& b, float tol) {
    ASSERT_EQ(a.width, b.width);
    ASSERT_EQ(a.height, b.height);
    ASSERT_EQ(a.channels, b.channels);
    ASSERT_EQ(a.data.size(), b.data.size());
    for (size_t i = 0; i < a.data.size(); ++i)
        ASSERT_NEAR(a.data[i], b.data[i], tol) << "value " << i;
}

} // namespace

TEST(Relight, RenderIntoAnImageEqualsThePlainFrame) {
    for (ColorMode color : {ColorMode::Mixed, ColorMode::Separated}) {
        const auto model = randomModel(color, false, 3);
        RelightEngine engine(model);
        Light a, b;
        a.dir = Eigen::Vector3d(0.3, 0.2, 0.9).normalized();
        b.dir = Eigen::Vector3d(-0.4, 0.1, 0.7).normalized();
        b.color = Eigen::Vector3d(0.2, 1.0, 0.6);
        const Light both[2] = {a, b};
        const LightCombination comb = engine.combine(both);
        const ImageF want = referenceFrame(*model, comb);
        ImageF out;
        engine.render(comb, out, 2);
        expectNear(out, want, 1e-4f);
        expectNear(engine.render(comb, 1), want, 1e-4f);
        ImageF relit;
        engine.relight(both, relit, 3);
        expectNear(relit, out, 0.0f);
    }
}

TEST(Relight, RenderHonoursTheRankMap) {
    for (ColorMode color : {ColorMode::Mixed, ColorMode::Separated}) {
        const auto model = randomModel(color, true, 4);
        RelightEngine engine(model);
        Light l;
        l.dir = Eigen::Vector3d(0.1, -0.3, 0.8).normalized();
        const LightCombination comb = engine.combine(std::span(&l, 1));
        ImageF out;
        engine.render(comb, out);
        expectNear(out, referenceFrame(*model, comb), 1e-4f);
        // A block of rank 0 is its mean alone.
        const Model& m = *model;
        for (int b = 0; b < m.layout.count(); ++b) {
            bool zero = true;
            for (int g = 0; g < m.groups(); ++g)
                zero = zero && m.rankOf(g, b) == 0;
            if (!zero)
                continue;
            const int x = (b % m.layout.blocksX) * m.layout.block,
                      y = (b / m.layout.blocksX) * m.layout.block;
            const size_t p = size_t(y) * m.layout.paddedWidth + size_t(x);
            for (int c = 0; c < 3; ++c)
                EXPECT_FLOAT_EQ(out.at(x, y, c), comb.meanWeight[c] * m.meanRgb[p * 3 + size_t(c)]);
        }
    }
}

TEST(Relight, ReusedOutputIsResizedAndOverwritten) {
    const auto model = randomModel(ColorMode::Mixed, true, 5);
    RelightEngine engine(model);
    Light l;
    l.dir = Eigen::Vector3d(0.2, 0.2, 0.9).normalized();
    const LightCombination comb = engine.combine(std::span(&l, 1));
    const ImageF want = engine.render(comb);
    // Wrong size, wrong channel count, garbage: resized to the frame.
    ImageF out(7, 3, 1, 42.0f);
    engine.render(comb, out);
    EXPECT_EQ(out.width, model->layout.width);
    EXPECT_EQ(out.height, model->layout.height);
    EXPECT_EQ(out.channels, 3);
    expectNear(out, want, 0.0f);
    // Right size but holding another frame: every value is overwritten, nothing accumulates.
    const float* storage = out.data.data();
    for (float& v : out.data)
        v = 1e6f;
    engine.render(comb, out);
    expectNear(out, want, 0.0f);
    EXPECT_EQ(out.data.data(), storage); // no reallocation when the size is right
    // The same buffer serves a model of another size.
    const auto other = [] {
        Model m;
        m.layout = BlockLayout(20, 9, 8);
        m.k = 1;
        m.directions = {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0.6, 0, 0.8)};
        m.names = {"a.png", "b.png"};
        m.count = 2;
        m.grid = detectGrid(m.directions);
        m.eigenRgb.assign(m.planeSize() * 3, 0.5f);
        m.meanRgb.assign(m.planeSize() * 3, 0.25f);
        m.coeff.assign(size_t(2) * m.layout.count(), 1.0f);
        return std::make_shared<const Model>(std::move(m));
    }();
    RelightEngine small(other);
    Light up;
    small.render(small.combine(std::span(&up, 1)), out);
    EXPECT_EQ(out.width, 20);
    EXPECT_EQ(out.height, 9);
    EXPECT_EQ(out.data.size(), size_t(20) * 9 * 3);
    for (float v : out.data)
        ASSERT_FLOAT_EQ(v, 0.25f + 0.5f);
}
