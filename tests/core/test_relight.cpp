// Relighting from the compressed model: interpolation between light samples against ground
// truth, additivity of lights, colour.
#include "relume/color.h"
#include "relume/encoder.h"
#include "relume/metrics.h"
#include "relume/relight.h"
#include "relume/sample_scene.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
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
        s.rates.eigen = 4;
        s.rates.coeff = 6;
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
    // Barycentric: 3 samples; the kernel interpolation (when the encoder chose it) weighs all.
    EXPECT_LE(w.size(), engine.interpolator().isKernel() ? size_t(engine.model().count) : 3u);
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

// --- coded domains (Model::domain not Linear): lights add in linear light ----------------------

namespace {

// The fixture's model with its values taken as `domain` values (they then mean, e.g.,
// sRGB-encoded values: fine for these tests).
std::shared_ptr<const Model> asDomain(const Model& model, CodedDomain domain,
                                      Transfer transfer = Transfer::SRGB) {
    Model m = model;
    m.domain = domain;
    m.transfer = transfer;
    return std::make_shared<const Model>(std::move(m));
}

// Every light on its own, the plain way, pixel by pixel and in double: the light's interpolated
// coefficients, the mean plus every component the block keeps, clamped, to linear (the exact
// curve), times intensity x colour; summed over the lights.
ImageF referencePerLight(const RelightEngine& engine, std::span<const Light> lights) {
    const Model& m = engine.model();
    const BlockLayout& L = m.layout;
    const int nc = m.components(), blocks = L.count();
    ImageF out(L.width, L.height, 3);
    for (const Light& l : lights) {
        if (l.intensity == 0 || l.dir.norm() < 1e-12)
            continue;
        std::vector<double> a(size_t(nc) * blocks, 0.0);
        double meanWeight = 0;
        for (const SampleWeight& w : engine.interpolator().weights(l.dir.normalized())) {
            meanWeight += w.weight;
            for (size_t i = 0; i < a.size(); ++i)
                a[i] += w.weight * m.coeff[size_t(w.sample) * nc * blocks + i];
        }
        for (int y = 0; y < L.height; ++y)
            for (int x = 0; x < L.width; ++x) {
                const int b = L.blockOf(x, y);
                const size_t p = size_t(y) * L.paddedWidth + size_t(x);
                for (int c = 0; c < 3; ++c) {
                    double v = meanWeight * m.meanRgb[p * 3 + size_t(c)];
                    for (int j = 0; j < nc; ++j)
                        if (j % m.k < m.rankOf(j / m.k, b))
                            v += a[size_t(j) * blocks + size_t(b)] *
                                 m.eigenRgb[(size_t(j) * m.planeSize() + p) * 3 + size_t(c)];
                    out.at(x, y, c) += float(l.intensity * l.color[c] *
                                             domainToLinear(m.domain, m.transfer, float(v)));
                }
            }
    }
    return out;
}

// Largest difference of two linear frames after encoding both to 8-bit sRGB.
int maxLevelDifference(const ImageF& a, const ImageF& b) {
    int worst = 0;
    for (size_t i = 0; i < a.data.size(); ++i)
        worst = std::max(worst,
                         std::abs(int(linearToSrgb8(a.data[i])) - int(linearToSrgb8(b.data[i]))));
    return worst;
}

ImageF sum(const ImageF& a, const ImageF& b) {
    ImageF s = a;
    for (size_t i = 0; i < s.data.size(); ++i)
        s.data[i] += b.data[i];
    return s;
}

// Restores the SIMD setting at the end of a scope.
struct SimdScope {
    bool previous;
    explicit SimdScope(bool allowed) : previous(setRelightSimd(allowed)) {}
    ~SimdScope() { setRelightSimd(previous); }
};

// The float eigenimages for a scope (these tests check the float arithmetic; the 16-bit planes
// have their own bound in test_relight_compact.cpp).
struct FloatPlanesScope {
    bool previous = setRelightCompact(false);
    ~FloatPlanesScope() { setRelightCompact(previous); }
};

} // namespace

TEST(RelightCoded, TheTableFollowsTheCurve) {
    // Stored sRGB: absolute error against srgbToLinear, over and beyond [0, 1].
    double worst = 0;
    for (int i = -1000; i <= 1200000; ++i) {
        const float v = float(i) / 1000000.0f;
        worst =
            std::max(worst, double(std::abs(codedToLinear(CodedDomain::Stored, Transfer::SRGB, v) -
                                            srgbToLinear(v))));
    }
    EXPECT_LT(worst, 1e-6) << "sRGB table";
    EXPECT_EQ(codedToLinear(CodedDomain::Stored, Transfer::SRGB, 1.0f), 1.0f);
    EXPECT_EQ(codedToLinear(CodedDomain::Stored, Transfer::SRGB, 7.0f), 1.0f);
    EXPECT_EQ(codedToLinear(CodedDomain::Stored, Transfer::SRGB, 0.0f), 0.0f);
    // Log: relative error against domainToLinear (relative to x + 2^-12, as the domain's
    // steps are), inside the table and beyond it (exact).
    double worstRel = 0;
    for (int i = 1; i <= 300000; ++i) {
        const float v = float(i) / 100000.0f;
        const float want = domainToLinear(CodedDomain::Log, Transfer::Linear, v);
        worstRel =
            std::max(worstRel,
                     std::abs(double(codedToLinear(CodedDomain::Log, Transfer::Linear, v)) - want) /
                         (double(want) + 1.0 / 4096.0));
    }
    EXPECT_LT(worstRel, 5e-6) << "Log table";
    EXPECT_EQ(codedToLinear(CodedDomain::Log, Transfer::Linear, 0.0f), 0.0f);
    // Stored with a linear transfer: the value itself. Negative values and NaN: no light.
    EXPECT_EQ(codedToLinear(CodedDomain::Stored, Transfer::Linear, 3.5f), 3.5f);
    for (CodedDomain d : {CodedDomain::Linear, CodedDomain::Stored, CodedDomain::Log}) {
        EXPECT_EQ(codedToLinear(d, Transfer::SRGB, -0.25f), 0.0f);
        EXPECT_EQ(codedToLinear(d, Transfer::SRGB, std::nanf("")), 0.0f);
    }
}

TEST(RelightCoded, OneWhiteLightAtASampleEqualsReconstruct) {
    const FloatPlanesScope floats;
    const auto& f = fixture();
    for (CodedDomain domain : {CodedDomain::Stored, CodedDomain::Log})
        for (bool simd : {true, false}) {
            SimdScope scope(simd);
            const auto model = asDomain(*f.model, domain);
            RelightEngine engine(model);
            for (int i : {0, 37, 100}) {
                Light l;
                l.dir = model->directions[size_t(i)];
                const ImageF a = engine.relight(std::span(&l, 1), 2);
                const ImageF b = model->reconstruct(i);
                ASSERT_EQ(a.data.size(), b.data.size());
                for (size_t j = 0; j < a.data.size(); ++j)
                    ASSERT_NEAR(a.data[j], b.data[j], 2e-5 * std::max(1.0f, b.data[j]))
                        << codedDomainName(domain) << " sample " << i << " value " << j;
            }
        }
}

TEST(RelightCoded, LightsAddInLinearLight) {
    const auto& f = fixture();
    const auto model = asDomain(*f.model, CodedDomain::Stored);
    RelightEngine engine(model);
    Light a, b;
    a.dir = Eigen::Vector3d(0.4, 0.3, 0.85).normalized();
    a.intensity = 0.7;
    b.dir = Eigen::Vector3d(-0.5, -0.2, 0.6).normalized();
    b.intensity = 1.3;
    b.color = Eigen::Vector3d(1.0, 0.5, 0.25);
    const Light both[2] = {a, b};
    const ImageF together = engine.relight(both, 2);
    const ImageF alone = sum(engine.relight(std::span(&a, 1)), engine.relight(std::span(&b, 1)));
    double worstLinear = 0;
    for (size_t j = 0; j < together.data.size(); ++j)
        worstLinear = std::max(worstLinear, double(std::abs(together.data[j] - alone.data[j])));
    EXPECT_LT(worstLinear, 1e-5);
    EXPECT_LE(maxLevelDifference(together, alone), 1);
    // Twice the intensity is twice the light.
    Light a2 = a;
    a2.intensity = 2 * a.intensity;
    const ImageF one = engine.relight(std::span(&a, 1)), two = engine.relight(std::span(&a2, 1));
    for (size_t j = 0; j < one.data.size(); ++j)
        ASSERT_NEAR(two.data[j], 2 * one.data[j], 1e-5);
    // The old way (the lights' weights summed in coefficient space, the sum taken to linear
    // once) does not add up: it fails the bound above by far.
    RelightEngine coefficientSum(asDomain(*f.model, CodedDomain::Linear));
    ImageF old = coefficientSum.relight(both, 2);
    for (float& v : old.data)
        v = domainToLinear(CodedDomain::Stored, Transfer::SRGB, v);
    const int oldLevels = maxLevelDifference(old, alone);
    EXPECT_GT(oldLevels, 10) << "the coefficient-space sum should not add up";
    // And the engine does not do that.
    EXPECT_GT(maxLevelDifference(together, old), 10);
}

TEST(RelightCoded, ANegativeLobeGivesNoLight) {
    // One component, two samples: sample 0 rebuilds to 0.2 - 0.5 = -0.3 (a negative lobe),
    // sample 1 to 0.2 + 0.3 = 0.5.
    Model m;
    m.layout = BlockLayout(20, 9, 8);
    m.k = 1;
    m.directions = {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0.6, 0, 0.8)};
    m.names = {"a.png", "b.png"};
    m.count = 2;
    m.grid = detectGrid(m.directions);
    m.domain = CodedDomain::Stored;
    m.eigenRgb.assign(m.planeSize() * 3, 1.0f);
    m.meanRgb.assign(m.planeSize() * 3, 0.2f);
    m.coeff.assign(size_t(2) * m.layout.count(), -0.5f);
    std::fill(m.coeff.begin() + m.layout.count(), m.coeff.end(), 0.3f);
    auto model = std::make_shared<const Model>(std::move(m));
    RelightEngine engine(model);
    Light neg, pos;
    neg.dir = model->directions[0];
    pos.dir = model->directions[1];
    const Light both[2] = {neg, pos};
    const float lit = srgbToLinear(0.5f);
    for (bool simd : {true, false}) {
        SimdScope scope(simd);
        for (float v : engine.relight(std::span(&neg, 1)).data)
            ASSERT_EQ(v, 0.0f);
        for (float v : engine.relight(both).data)
            ASSERT_NEAR(v, lit, 1e-6); // the negative light takes nothing away
    }
    // Summed in coefficient space the negative lobe would darken the other light.
    EXPECT_GT(lit - srgbToLinear(0.2f), 0.15f);
}

TEST(RelightCoded, RenderEqualsThePlainPerLightFrame) {
    const FloatPlanesScope floats;
    // Random planes (negative lobes, edge blocks, dropped components with garbage), eleven
    // lights (a group of eight and one of three), every domain's curve, both kernels.
    std::vector<Light> lights;
    for (int i = 0; i < 11; ++i) {
        Light l;
        l.dir = anglesToDirection(0.15 + 0.07 * i, 0.6 * i);
        l.intensity = 0.3 + 0.1 * i;
        l.color = Eigen::Vector3d(1.0, 0.2 + 0.07 * i, 1.0 - 0.05 * i);
        lights.push_back(l);
    }
    struct Case {
        CodedDomain domain;
        Transfer transfer;
        float scale; // of the planes: Log values stay within ~2 (2^20 in linear)
    };
    for (const Case& c : {Case{CodedDomain::Stored, Transfer::SRGB, 0.4f},
                          Case{CodedDomain::Stored, Transfer::Linear, 0.4f},
                          Case{CodedDomain::Log, Transfer::Linear, 0.3f}})
        for (ColorMode color : {ColorMode::Mixed, ColorMode::Separated}) {
            Model m = *randomModel(color, true, 11);
            for (float& v : m.eigenRgb)
                v *= c.scale;
            for (float& v : m.meanRgb)
                v *= c.scale;
            m.domain = c.domain;
            m.transfer = c.transfer;
            RelightEngine engine(std::make_shared<const Model>(std::move(m)));
            const ImageF want = referencePerLight(engine, lights);
            bool negativeLobe = false;
            for (bool simd : {true, false}) {
                SimdScope scope(simd);
                ImageF out(3, 3, 3, 7.0f); // reused: resized, then overwritten
                engine.relight(lights, out, simd ? 2 : 1);
                ASSERT_EQ(out.width, want.width);
                ASSERT_EQ(out.height, want.height);
                for (size_t i = 0; i < want.data.size(); ++i) {
                    ASSERT_NEAR(out.data[i], want.data[i], 1e-4 * std::max(1.0f, want.data[i]))
                        << codedDomainName(c.domain) << " " << colorModeName(color) << " value "
                        << i;
                    ASSERT_GE(out.data[i], 0.0f);
                }
                // One light whose rebuilt image goes below zero somewhere: black there.
                const ImageF one = engine.relight(std::span(&lights[0], 1));
                RelightEngine raw(asDomain(engine.model(), CodedDomain::Linear));
                const ImageF coded = raw.relight(std::span(&lights[0], 1));
                for (size_t i = 0; i < coded.data.size(); ++i)
                    if (coded.data[i] < 0) {
                        negativeLobe = true;
                        ASSERT_EQ(one.data[i], 0.0f);
                    }
            }
            EXPECT_TRUE(negativeLobe);
        }
}

TEST(RelightCoded, NoLightIsBlackAndTheFrameIsReused) {
    const auto& f = fixture();
    RelightEngine engine(asDomain(*f.model, CodedDomain::Stored));
    Light off;
    off.intensity = 0;
    ImageF out(5, 5, 3, 9.0f);
    engine.relight(std::span(&off, 1), out);
    EXPECT_EQ(out.width, f.model->layout.width);
    for (float v : out.data)
        ASSERT_EQ(v, 0.0f);
    const LightCombination none = engine.combine({});
    EXPECT_EQ(none.lights, 0);
    Light l;
    l.dir = Eigen::Vector3d(0.1, 0.2, 0.95).normalized();
    const float* storage = out.data.data();
    engine.relight(std::span(&l, 1), out);
    EXPECT_EQ(out.data.data(), storage);
    const ImageF fresh = engine.relight(std::span(&l, 1));
    EXPECT_EQ(out.data, fresh.data);
}
