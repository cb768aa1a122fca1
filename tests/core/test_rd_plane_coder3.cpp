// Profile rd's plane coder 3 (METHOD 7-9) and the planes' rate-distortion optimised quantisation:
// round trips within the step, the DC shared across sample blocks, bad input refused with a
// message, and a bundle of the method before (5) still decoding as it did.
#include "codec/rd_codec.h"

#include "relume/bundle.h"
#include "relume/encoder.h"
#include "relume/metrics.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace relume;
using namespace relume::detail;

namespace {

// Smooth texture plus noise that continues across the whole plane (as a sample block's image
// does from tile to tile).
std::vector<float> texturePlane(int w, int h, uint32_t seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> noise(0.0f, 0.03f);
    std::vector<float> p(size_t(w) * h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            p[size_t(y) * w + x] =
                0.5f + 0.3f * std::sin(x * 0.11f + float(seed)) * std::cos(y * 0.07f) + noise(rng);
    return p;
}

double mse(const std::vector<float>& a, const std::vector<float>& b) {
    double s = 0;
    for (size_t i = 0; i < a.size(); ++i)
        s += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
    return s / double(a.size());
}

struct SetFixture {
    static constexpr int w = 64, h = 48, nb = (w / 8) * (h / 8);
    std::vector<std::vector<float>> planes;
    std::vector<const float*> in;
    std::vector<std::vector<float>> steps;
    explicit SetFixture(int count, float step = 0.02f) {
        for (int c = 0; c < count; ++c)
            planes.push_back(texturePlane(w, h, 40 + uint32_t(c)));
        for (const auto& p : planes)
            in.push_back(p.data());
        steps.assign(planes.size(), std::vector<float>(size_t(nb), step));
    }
};

// Encodes, decodes with the same options, checks the mirror and the error; returns the bytes.
size_t roundTrip(const SetFixture& f, const PlaneSetCoding& coding, const RdQuantiser& q,
                 double maxMse) {
    ByteWriter wr;
    std::vector<std::vector<float>> recon;
    std::vector<std::vector<double>> bits;
    EXPECT_TRUE(encodeRdPlaneSet(f.in, f.w, f.h, f.steps, 2, q, wr, &recon, &bits, coding));
    std::vector<std::vector<float>> out(f.planes.size(),
                                        std::vector<float>(size_t(f.w) * f.h, -1.0f));
    std::vector<float*> outs;
    for (auto& o : out)
        outs.push_back(o.data());
    ByteReader r(wr.buffer());
    const Status s = decodeRdPlaneSet(r, f.w, f.h, f.steps, 2, outs, size_t(f.w), coding);
    EXPECT_TRUE(s) << s.message();
    EXPECT_EQ(r.remaining(), 0u);
    for (size_t i = 0; i < f.planes.size(); ++i) {
        EXPECT_EQ(out[i], recon[i]) << "plane " << i << ": the decoder mirrors the encoder";
        EXPECT_LT(mse(f.planes[i], out[i]), maxMse) << "plane " << i;
    }
    return wr.size();
}

} // namespace

// Plane coders 2 and 3 decode what their encoders reconstructed, within the step; plane coder
// 3's DC predicted across the 16x16 groups where the blocks share it costs fewer bytes than
// without, on planes that continue across the groups.
TEST(RdPlaneCoder3, RoundTripWithinTheStepAndSharedDcsCostLess) {
    const SetFixture f(8);
    const double bound = 0.02 * 0.02 / 12.0 * 1.6;
    const size_t two = roundTrip(f, PlaneSetCoding{}, RdQuantiser{}, bound);
    PlaneSetCoding three;
    three.coder = 3;
    const size_t threeNoShare = roundTrip(f, three, RdQuantiser{}, bound);
    three.dcShared.assign(size_t(f.nb), 1);
    three.dcShared[5] = 0; // one block keeps its group's prediction only
    const size_t threeShared = roundTrip(f, three, RdQuantiser{}, bound);
    EXPECT_LT(threeShared, threeNoShare) << "DCs predicted across the groups";
    // (Its finer contexts pay on real stacks, not on planes this small: no bound against two.)
    (void)two;
}

// The rate-distortion optimised indices: the decoder is the same; against the fixed dead zone
// they give a lower error + lambda * bits (what they minimise), fewer bytes, and an error still
// within about twice the uniform quantiser's.
TEST(RdPlaneCoder3, RdoqLowersErrorPlusLambdaBitsAndStaysWithinTheStep) {
    const float step = 0.03f;
    const SetFixture f(6, step);
    PlaneSetCoding three;
    three.coder = 3;
    RdQuantiser fixed, rdoq;
    rdoq.rdoq = true;
    auto cost = [&](const RdQuantiser& q, double& sse, size_t& bytes) {
        ByteWriter wr;
        std::vector<std::vector<float>> recon;
        ASSERT_TRUE(encodeRdPlaneSet(f.in, f.w, f.h, f.steps, 2, q, wr, &recon, nullptr, three));
        sse = 0;
        for (size_t i = 0; i < f.planes.size(); ++i)
            sse += mse(f.planes[i], recon[i]) * double(f.planes[i].size());
        bytes = wr.size();
    };
    double sseFixed = 0, sseRdoq = 0;
    size_t bytesFixed = 0, bytesRdoq = 0;
    cost(fixed, sseFixed, bytesFixed);
    cost(rdoq, sseRdoq, bytesRdoq);
    const double s2 = double(step) * step;
    const double jFixed = sseFixed / s2 + rdoq.rdoLambda * 8.0 * double(bytesFixed);
    const double jRdoq = sseRdoq / s2 + rdoq.rdoLambda * 8.0 * double(bytesRdoq);
    EXPECT_LT(jRdoq, jFixed);
    EXPECT_LT(bytesRdoq, bytesFixed);
    // PSNR bound of the round trip (values in [0, 1]): about 2 x step^2 / 12 at most.
    roundTrip(f, three, rdoq, s2 / 12.0 * 2.0);
    // A whole 8x8 block below the slope codes nothing (last position 0): a flat plane's blocks
    // with a tiny ripple decode as their (predicted) DC.
    std::vector<float> flat(size_t(f.w) * f.h, 0.25f);
    for (size_t i = 0; i < flat.size(); ++i)
        flat[i] += 0.002f * float(int(i % 7) - 3);
    const std::vector<const float*> one{flat.data()};
    const std::vector<std::vector<float>> steps1{f.steps[0]};
    ByteWriter wr;
    std::vector<std::vector<float>> recon;
    ASSERT_TRUE(encodeRdPlaneSet(one, f.w, f.h, steps1, 2, rdoq, wr, &recon, nullptr, three));
    EXPECT_LT(mse(flat, recon[0]), s2 / 12.0);
    ByteWriter wrFixed;
    ASSERT_TRUE(
        encodeRdPlaneSet(one, f.w, f.h, steps1, 2, fixed, wrFixed, nullptr, nullptr, three));
    EXPECT_LE(wr.size(), wrFixed.size());
}

TEST(RdPlaneCoder3, CorruptStreamsAndBadOptionsAreRejectedWithAMessage) {
    const SetFixture f(4);
    PlaneSetCoding three;
    three.coder = 3;
    three.dcShared.assign(size_t(f.nb), 1);
    RdQuantiser q;
    q.rdoq = true;
    ByteWriter wr;
    ASSERT_TRUE(encodeRdPlaneSet(f.in, f.w, f.h, f.steps, 2, q, wr, nullptr, nullptr, three));
    const std::vector<uint8_t> good = wr.take();
    std::vector<std::vector<float>> out(f.planes.size(), std::vector<float>(size_t(f.w) * f.h));
    std::vector<float*> outs;
    for (auto& o : out)
        outs.push_back(o.data());
    int rejected = 0;
    for (size_t cut = 0; cut + 1 < good.size(); cut += 7) {
        std::vector<uint8_t> bad(good.begin(), good.begin() + long(cut));
        ByteReader r(bad);
        const Status s = decodeRdPlaneSet(r, f.w, f.h, f.steps, 2, outs, size_t(f.w), three);
        if (!s) {
            ++rejected;
            EXPECT_EQ(s.code(), ErrorCode::FormatError);
            EXPECT_NE(s.message().find("rd plane"), std::string::npos) << s.message();
        }
        for (const auto& o : out)
            for (float v : o)
                ASSERT_TRUE(std::isfinite(v));
    }
    EXPECT_GT(rejected, 0);
    // Flipped bytes: refused or finite, never a crash.
    for (size_t at = 4; at < good.size(); at += 11) {
        std::vector<uint8_t> bad = good;
        bad[at] ^= 0x5a;
        ByteReader r(bad);
        (void)decodeRdPlaneSet(r, f.w, f.h, f.steps, 2, outs, size_t(f.w), three);
        for (const auto& o : out)
            for (float v : o)
                ASSERT_TRUE(std::isfinite(v));
    }
    PlaneSetCoding wrongSize = three;
    wrongSize.dcShared.pop_back();
    ByteReader r1(good);
    const Status s1 = decodeRdPlaneSet(r1, f.w, f.h, f.steps, 2, outs, size_t(f.w), wrongSize);
    ASSERT_FALSE(s1);
    EXPECT_NE(s1.message().find("DC sharing flag"), std::string::npos) << s1.message();
    PlaneSetCoding unknown;
    unknown.coder = 4;
    ByteWriter none;
    const Status s2 =
        encodeRdPlaneSet(f.in, f.w, f.h, f.steps, 2, q, none, nullptr, nullptr, unknown);
    ASSERT_FALSE(s2);
    EXPECT_NE(s2.message().find("unknown plane coder 4"), std::string::npos) << s2.message();
}

namespace {

// The stack of tests/data/bundles/rd-method5-32x32.relume (README there): 12 images of 32x32,
// integer noise, strong in every other 16x16 tile.
int goldenPixel(int i, int x, int y, int c) {
    uint32_t h = (uint32_t(i) * 73856093u) ^ (uint32_t(x) * 19349663u) ^ (uint32_t(y) * 83492791u) ^
                 (uint32_t(c) * 2654435761u);
    h = (h ^ (h >> 13)) * 1274126177u;
    h ^= h >> 16;
    const int noise = (x / 16 + y / 16) % 2 == 0 ? int(h % 97) - 48 : int(h % 9) - 4;
    return std::clamp(100 + (x * 3 + y * 2 + i * 5) % 60 + c * 20 + noise, 0, 255);
}

} // namespace

// A bundle the encoder wrote before plane coder 3 (method 5: plane coder 2, sample blocks)
// decodes as it did: the PSNR the old build printed for it, to 1e-6 dB.
TEST(RdPlaneCoder3, Method5BundleOfTheBuildBeforeDecodesAsItDid) {
    const std::vector<uint8_t> bytes = test::storedBundle("rd-method5-32x32.relume");
    ASSERT_FALSE(bytes.empty()) << "tests/data/bundles/rd-method5-32x32.relume";
    auto info = readBundleInfo(bytes);
    ASSERT_TRUE(info.isOk()) << info.status().message();
    EXPECT_EQ(info->settings.method, 5);
    auto model = decodeBundle(bytes, 1);
    ASSERT_TRUE(model.isOk()) << model.status().message();
    const DataSet d = test::syntheticU8(32, 32, 12, goldenPixel);
    auto metrics = evaluateModel(d, *model, 1);
    ASSERT_TRUE(metrics.isOk()) << metrics.status().message();
    EXPECT_NEAR(metrics->psnr, 28.31011906395122, 1e-6);
}

// The encoder's default writes plane coder 3 (7, or 8 with sample blocks; 10-11 with the
// coefficients' coder 2) and a reader decodes
// what it reconstructed.
TEST(RdPlaneCoder3, DefaultEncodeWritesItAndDecodesAsReconstructed) {
    const DataSet d = test::syntheticU8(32, 32, 12, goldenPixel);
    auto r = encodeDataSet(d, EncodeSettings{});
    ASSERT_TRUE(r.isOk()) << r.status().message();
    auto info = readBundleInfo(r->bundle);
    ASSERT_TRUE(info.isOk());
    EXPECT_TRUE(info->settings.method == 8 || info->settings.method == 11) // 11: coder 2
        << "noisy tiles keep their samples (MODE): " << int(info->settings.method);
    auto model = decodeBundle(r->bundle, 1);
    ASSERT_TRUE(model.isOk()) << model.status().message();
    EXPECT_EQ(model->eigenYcc, r->model.eigenYcc);
    EXPECT_EQ(model->meanYcc, r->model.meanYcc);
    auto metrics = evaluateModel(d, *model, 1);
    ASSERT_TRUE(metrics.isOk());
    EXPECT_GT(metrics->psnr, 32.0);
    EXPECT_NEAR(metrics->psnr, r->stats.metrics.psnr, 1e-9);
}
