// The block size of EncodeSettings::block 0 (auto): a trial on a sample of the image picks 32
// where it codes at a lower D + lambda R (smooth shading), and 8 where 16 beats 32 and 8 beats
// 16 (the sample scene's hard shadows); a given block, profile paper and small images skip the
// trial; the encode codes exactly the bundle of the block chosen.
#include "relume/encoder.h"
#include "relume/rate_control.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

using namespace relume;
using namespace relume::test;

namespace {

// Smooth shading: a gently curved surface with a slowly varying albedo, Lambertian under m
// lights (what a 32-pixel block codes as well as four 16-pixel ones, in fewer coefficients).
DataSet smoothShading(int size, int m) {
    DataSet d = syntheticU8(size, size, m, [](int, int, int, int) { return 0; });
    for (int i = 0; i < m; ++i) {
        const Eigen::Vector3d l = d.directions[size_t(i)];
        uint8_t* img = d.stack.u8Image(i);
        for (int y = 0; y < size; ++y)
            for (int x = 0; x < size; ++x) {
                const double u = (x - size / 2.0) / size, v = (y - size / 2.0) / size;
                const Eigen::Vector3d n = Eigen::Vector3d(-0.8 * u, -0.8 * v, 1.0).normalized();
                const double shade = std::max(0.0, n.dot(l));
                const double albedo[3] = {0.55 + 0.2 * std::sin(3.0 * u), 0.5 + 0.15 * v,
                                          0.45 + 0.1 * std::cos(2.0 * v)};
                for (int c = 0; c < 3; ++c)
                    img[(size_t(y) * size + x) * 3 + c] =
                        uint8_t(std::lround(std::min(255.0, 255.0 * albedo[c] * shade)));
            }
    }
    return d;
}

} // namespace

TEST(BlockChoice, TheTrialRegionsAreSpreadOverTheImage) {
    const auto r = blockTrialRegions(1024, 1000); // 16 x 15 regions of 64: 240, one in 16 -> 15
    ASSERT_EQ(r.size(), 15u);
    std::set<std::pair<int, int>> seen(r.begin(), r.end());
    EXPECT_EQ(seen.size(), r.size());
    std::set<int> rows, cols;
    for (const auto& [x, y] : r) {
        EXPECT_GE(x, 0);
        EXPECT_LT(x, 16);
        EXPECT_GE(y, 0);
        EXPECT_LT(y, 15);
        rows.insert(y);
        cols.insert(x);
    }
    EXPECT_EQ(rows.size(), 15u);                          // one region on every row
    EXPECT_GE(cols.size(), 8u);                           // not one column
    EXPECT_EQ(blockTrialRegions(487, 439).size(), 4u);    // 42 regions: at least 4
    EXPECT_EQ(blockTrialRegions(128, 128).size(), 4u);    // all 4
    EXPECT_EQ(blockTrialRegions(4096, 4096).size(), 64u); // at most 64
    EXPECT_TRUE(blockTrialRegions(63, 500).empty());      // no 64 x 64 region
}

TEST(BlockChoice, SmoothShadingCodes32AndTheEncodeIsThatOfBlock32) {
    const DataSet d = smoothShading(128, 24);
    EncodeSettings s;
    s.threads = 2;
    ASSERT_EQ(s.block, 0); // auto is the default
    auto c = chooseBlockSize(d, s);
    ASSERT_TRUE(c.isOk()) << c.status().message();
    EXPECT_TRUE(c->trial);
    EXPECT_EQ(c->regions, 4);
    EXPECT_LT(c->cost32, c->cost16);
    EXPECT_EQ(c->cost8, 0.0); // 32 beat 16: 8 is not tried
    EXPECT_EQ(c->block, 32);

    auto autoEnc = encodeDataSet(d, s);
    s.block = 32;
    auto fixed = encodeDataSet(d, s);
    ASSERT_TRUE(autoEnc.isOk() && fixed.isOk());
    EXPECT_EQ(autoEnc->model.layout.block, 32);
    EXPECT_TRUE(autoEnc->stats.block.trial);
    EXPECT_EQ(autoEnc->stats.block.block, 32);
    EXPECT_FALSE(fixed->stats.block.trial);
    EXPECT_EQ(autoEnc->bundle, fixed->bundle); // the trial leaves no trace in the bundle
    ASSERT_FALSE(autoEnc->stats.phases.empty());
    EXPECT_EQ(autoEnc->stats.phases.front().name, "block size");
}

TEST(BlockChoice, TheSampleScenesHardShadowsTakeSmallerBlocks) {
    // 128 x 128 under 6 x 8 lights: at 8, 99,101 B at 39.70 dB; at 16, 108,536 B at 38.82 dB; at
    // 32, 121,073 B at 37.90 dB (relume-cli encode --block B on the same scene).
    const DataSet d = smallSample(128, 6, 8);
    EncodeSettings s;
    s.threads = 2;
    auto c = chooseBlockSize(d, s);
    ASSERT_TRUE(c.isOk()) << c.status().message();
    EXPECT_TRUE(c->trial);
    EXPECT_LT(c->cost16, c->cost32);
    EXPECT_GT(c->cost8, 0.0); // 16 beat 32: 8 was tried
    EXPECT_LT(c->cost8, c->cost16);
    EXPECT_EQ(c->block, 8);
    auto enc = encodeDataSet(d, s);
    ASSERT_TRUE(enc.isOk()) << enc.status().message();
    EXPECT_EQ(enc->model.layout.block, 8);
}

TEST(BlockChoice, AGivenBlockThePaperProfileAndSmallImagesSkipTheTrial) {
    const DataSet d = smoothShading(128, 12);
    EncodeSettings s;
    s.block = 8;
    auto given = chooseBlockSize(d, s);
    ASSERT_TRUE(given.isOk());
    EXPECT_FALSE(given->trial);
    EXPECT_EQ(given->block, 8);

    EncodeSettings paper = paperDefaults();
    paper.block = 0;
    auto p = chooseBlockSize(d, paper);
    ASSERT_TRUE(p.isOk());
    EXPECT_FALSE(p->trial);
    EXPECT_EQ(p->block, 16);
    auto enc = encodeDataSet(d, paper);
    ASSERT_TRUE(enc.isOk()) << enc.status().message();
    EXPECT_EQ(enc->model.layout.block, 16);

    const DataSet small = smoothShading(48, 12); // no 64 x 64 region
    auto sm = chooseBlockSize(small, EncodeSettings{});
    ASSERT_TRUE(sm.isOk());
    EXPECT_FALSE(sm->trial);
    EXPECT_EQ(sm->block, 16);
}

TEST(BlockChoice, ACancelDuringTheTrialCancelsTheEncode) {
    const DataSet d = smoothShading(128, 12);
    EncodeSettings s;
    s.threads = 1;
    bool sawTrial = false;
    auto r = encodeDataSet(d, s, [&](std::string_view stage, double f) {
        EXPECT_GE(f, 0.0);
        EXPECT_LE(f, 0.1 + 1e-9); // the trial is the first tenth
        sawTrial = sawTrial || stage == "block size";
        return f < 0.05;
    });
    ASSERT_FALSE(r.isOk());
    EXPECT_EQ(r.status().code(), ErrorCode::Cancelled);
    EXPECT_TRUE(sawTrial);
}

TEST(BlockChoice, RateControlChoosesTheBlockOnceAndReportsIt) {
    const DataSet d = smoothShading(128, 24);
    EncoderSession session(d);
    EncodeSettings s;
    s.threads = 2;
    RateTarget target;
    target.kind = RateTarget::Kind::Psnr;
    target.value = 40.0;
    auto r = encodeToTarget(session, s, target);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    EXPECT_GE(r->trials.size(), 1u);
    EXPECT_EQ(r->result.model.layout.block, 32);
    EXPECT_TRUE(r->result.stats.block.trial);
    EXPECT_EQ(r->result.stats.block.block, 32);
    EXPECT_NEAR(r->result.stats.metrics.psnr, 40.0, 0.3);
}
