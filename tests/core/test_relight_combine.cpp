// RelightEngine::combine: the lights' coefficients are the samples' coefficients weighted by the
// interpolation (here the kernel one, which weighs every sample), within each block's rank and
// zero beyond it, and the same for any thread count.
#include "relume/light_grid.h"
#include "relume/relight.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <string>

using namespace relume;

namespace {

// Random planes and coefficients on 24 scattered directions, an adaptive rank map; components
// beyond a block's rank hold nonzero garbage, which a combination must not carry.
std::shared_ptr<const Model> rankedModel(CodedDomain domain, ColorMode color, int blockSide) {
    Model m;
    m.layout = BlockLayout(150, 118, blockSide);
    m.k = 4;
    m.color = color;
    m.domain = domain;
    m.transfer = Transfer::SRGB;
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1, 1);
    for (int i = 0; i < 24; ++i) {
        Eigen::Vector3d d(u(rng), u(rng), 1.2 + u(rng) * 0.5);
        m.directions.push_back(d.normalized());
        m.names.push_back(std::to_string(i) + ".png");
    }
    m.count = int(m.directions.size());
    m.interpolation.kind = InterpolationParams::Kind::Kernel;
    m.interpolation.trendTerms = 4;
    m.interpolation.width = 0.5;
    m.interpolation.lambda = 1e-3;
    const int nc = m.components(), blocks = m.layout.count();
    std::uniform_real_distribution<float> uf(-1, 1);
    m.eigenRgb.resize(size_t(nc) * m.planeSize() * 3);
    for (float& v : m.eigenRgb)
        v = uf(rng);
    m.meanRgb.resize(m.planeSize() * 3);
    for (float& v : m.meanRgb)
        v = uf(rng) + 1.5f;
    m.coeff.resize(size_t(m.count) * nc * blocks);
    for (float& v : m.coeff)
        v = uf(rng);
    std::uniform_int_distribution<int> r(0, m.k);
    m.rank.resize(size_t(m.groups()) * blocks);
    for (uint8_t& v : m.rank)
        v = uint8_t(r(rng));
    return std::make_shared<const Model>(std::move(m));
}

std::vector<Light> someLights() {
    std::vector<Light> lights(3);
    lights[0].dir = Eigen::Vector3d(0.3, 0.2, 0.9).normalized();
    lights[1].dir = Eigen::Vector3d(-0.4, 0.1, 0.7).normalized();
    lights[1].color = Eigen::Vector3d(0.2, 1.0, 0.6);
    lights[2].dir = Eigen::Vector3d(0.05, -0.5, 0.8).normalized();
    lights[2].intensity = 0.7;
    return lights;
}

bool withinRank(const Model& m, int j, int b) {
    return j % m.k < m.rankOf(j / m.k, b);
}

// Linear domain: each channel's coefficient sums, within the rank, are the lights' weighted
// samples (to rounding), and 0 beyond it; `checked` counts the sums compared.
void expectLinearSums(const RelightEngine& engine, const std::vector<Light>& lights,
                      const LightCombination& comb, size_t& checked) {
    const Model& m = engine.model();
    const int nc = m.components(), blocks = m.layout.count();
    for (int c = 0; c < 3; ++c)
        for (int j = 0; j < nc; ++j)
            for (int b = 0; b < blocks; ++b) {
                const float got = comb.coeff[(size_t(c) * nc + j) * blocks + b];
                if (!withinRank(m, j, b)) {
                    ASSERT_EQ(got, 0.0f);
                    continue;
                }
                double want = 0;
                for (const Light& l : lights)
                    for (const SampleWeight& sw : engine.interpolator().weights(l.dir))
                        want +=
                            sw.weight * l.intensity * l.color[c] * m.coefficient(sw.sample, j, b);
                ASSERT_NEAR(got, want, 1e-5 * (1 + std::abs(want)));
                ++checked;
            }
}

// The float coefficients for a scope (these tests check the exact sums; the 16-bit copies have
// their own bound below).
struct FloatCoefficients {
    bool previous = setRelightCompactCoefficients(false);
    ~FloatCoefficients() { setRelightCompactCoefficients(previous); }
};

} // namespace

TEST(RelightCombine, PerLightCoefficientsAreTheWeightedSamplesWithinTheRank) {
    FloatCoefficients exact;
    for (ColorMode color : {ColorMode::Mixed, ColorMode::Separated}) {
        // Block 16: a sample's active coefficients in one stretch, summed on one thread; block
        // 4 (separated): several stretches over the threads.
        for (int block : {16, 4}) {
            const auto model = rankedModel(CodedDomain::Stored, color, block);
            const Model& m = *model;
            const RelightEngine engine(model);
            ASSERT_TRUE(engine.interpolator().isKernel());
            const auto lights = someLights();
            const LightCombination comb = engine.combine(lights, 1);
            ASSERT_EQ(comb.lights, 3);
            const int nc = m.components(), blocks = m.layout.count();
            ASSERT_EQ(comb.lightCoeff.size(), size_t(3) * nc * blocks);
            size_t beyond = 0;
            for (int l = 0; l < 3; ++l) {
                const auto weights = engine.interpolator().weights(lights[size_t(l)].dir);
                ASSERT_GT(weights.size(), size_t(3)); // the kernel weighs (nearly) every sample
                for (int j = 0; j < nc; ++j)
                    for (int b = 0; b < blocks; ++b) {
                        const float got = comb.lightCoeff[(size_t(l) * nc + j) * blocks + b];
                        if (!withinRank(m, j, b)) {
                            ++beyond;
                            ASSERT_EQ(got, 0.0f)
                                << "light " << l << " comp " << j << " block " << b;
                            continue;
                        }
                        double want = 0;
                        for (const SampleWeight& sw : weights)
                            if (sw.weight != 0)
                                want += sw.weight * m.coefficient(sw.sample, j, b);
                        ASSERT_EQ(got, float(want)) << "light " << l << " comp " << j;
                    }
            }
            EXPECT_GT(beyond, size_t(0));
            // Any thread count: the same values.
            for (int threads : {2, 3}) {
                const LightCombination again = engine.combine(lights, threads);
                EXPECT_EQ(again.lightCoeff, comb.lightCoeff);
                EXPECT_EQ(again.lightMean, comb.lightMean);
            }
        }
    }
}

TEST(RelightCombine, LinearSumWithinTheRankAndFramesIndependentOfThreads) {
    FloatCoefficients exact;
    const auto model = rankedModel(CodedDomain::Linear, ColorMode::Mixed, 4);
    const Model& m = *model;
    const RelightEngine engine(model);
    const auto lights = someLights();
    const LightCombination comb = engine.combine(lights, 1);
    const int nc = m.components(), blocks = m.layout.count();
    ASSERT_EQ(comb.coeff.size(), size_t(3) * nc * blocks);
    size_t checked = 0;
    expectLinearSums(engine, lights, comb, checked);
    EXPECT_GT(checked, size_t(0));
    EXPECT_EQ(engine.combine(lights, 2).coeff, comb.coeff);
    // The frame too, for the per-light path as well.
    const auto stored = rankedModel(CodedDomain::Stored, ColorMode::Mixed, 4);
    const RelightEngine perLight(stored);
    EXPECT_EQ(engine.relight(lights, 1).data, engine.relight(lights, 2).data);
    EXPECT_EQ(perLight.relight(lights, 1).data, perLight.relight(lights, 3).data);
}

TEST(RelightCombine, LightsOfOneColourSumTheSamplesOnceForTheThreeChannels) {
    FloatCoefficients exact;
    // Kernel weights on every sample; two lights of one colour: one pass over the coefficients,
    // scaled per channel, the same sums to rounding as the weights per channel give.
    const auto model = rankedModel(CodedDomain::Linear, ColorMode::Mixed, 4);
    const Model& m = *model;
    const RelightEngine engine(model);
    std::vector<Light> lights(2);
    lights[0].dir = Eigen::Vector3d(0.3, 0.2, 0.9).normalized();
    lights[1].dir = Eigen::Vector3d(-0.4, 0.1, 0.7).normalized();
    lights[1].intensity = 0.6;
    for (Light& l : lights)
        l.color = Eigen::Vector3d(0.9, 0.6, 0.3);
    const LightCombination comb = engine.combine(lights, 1);
    const int nc = m.components(), blocks = m.layout.count();
    ASSERT_EQ(comb.coeff.size(), size_t(3) * nc * blocks);
    size_t checked = 0;
    for (int c = 0; c < 3; ++c) {
        double mean = 0;
        for (const Light& l : lights)
            for (const SampleWeight& sw : engine.interpolator().weights(l.dir))
                mean += sw.weight * l.intensity * l.color[c];
        EXPECT_NEAR(comb.meanWeight[c], mean, 1e-6);
    }
    expectLinearSums(engine, lights, comb, checked);
    EXPECT_GT(checked, size_t(0));
    EXPECT_EQ(engine.combine(lights, 2).coeff, comb.coeff);
}

TEST(RelightCombine, SixteenBitCoefficientsStayWithinTheirBound) {
    // The default under kernel weights: 16-bit copies of the coefficients. Each sum within its
    // bound (the integers' rounding, scale / 2 per sample, plus the float sums' own), the same
    // whatever the threads, and not the float path by accident.
    const auto model = rankedModel(CodedDomain::Stored, ColorMode::Mixed, 4);
    const Model& m = *model;
    const RelightEngine engine(model);
    ASSERT_TRUE(engine.interpolator().isKernel());
    const auto lights = someLights();
    const LightCombination comb = engine.combine(lights, 1);
    const int nc = m.components(), blocks = m.layout.count();
    ASSERT_EQ(comb.lightCoeff.size(), size_t(3) * nc * blocks);
    double worst = 0;
    bool differs = false;
    for (int l = 0; l < 3; ++l) {
        const auto weights = engine.interpolator().weights(lights[size_t(l)].dir);
        for (int j = 0; j < nc; ++j)
            for (int b = 0; b < blocks; ++b) {
                const float got = comb.lightCoeff[(size_t(l) * nc + j) * blocks + b];
                if (!withinRank(m, j, b)) {
                    ASSERT_EQ(got, 0.0f);
                    continue;
                }
                double want = 0, weight = 0, largest = 0, size = 0;
                for (int s = 0; s < m.count; ++s)
                    largest = std::max(largest, std::abs(double(m.coefficient(s, j, b))));
                for (const SampleWeight& sw : weights) {
                    want += sw.weight * m.coefficient(sw.sample, j, b);
                    weight += std::abs(sw.weight);
                    size += std::abs(sw.weight * m.coefficient(sw.sample, j, b));
                }
                const double bound = weight * largest / 65534.0 + 64 * 6e-8 * size + 1e-7;
                const double err = std::abs(double(got) - want);
                worst = std::max(worst, err / bound);
                differs = differs || got != float(want);
                ASSERT_LE(err, bound) << "light " << l << " comp " << j << " block " << b;
            }
    }
    EXPECT_TRUE(differs) << "the 16-bit copies should round somewhere";
    EXPECT_EQ(engine.combine(lights, 3).lightCoeff, comb.lightCoeff);
    std::printf("16-bit coefficient sums: worst error %.2f of the bound\n", worst);
}
