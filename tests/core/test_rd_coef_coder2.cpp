// The rd coefficients' coder 2 (META methods 10-11): the least-squares plane prediction over the
// light path, the per-level prediction scale and the level contexts (rd_codec.h, LightPath).
#include "bundle/stream_method.h"
#include "codec/range_coder.h"
#include "codec/rd_codec.h"

#include "relume/bundle.h"
#include "relume/bundle_format.h"
#include "relume/encoder.h"
#include "relume/metrics.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

using namespace relume;
using namespace relume::detail;

namespace {

// Smooth shading over a dome of n lights with a little noise (`noise` times more), `blocks`
// blocks.
struct Table {
    int n, blocks;
    std::vector<Eigen::Vector3d> dirs;
    std::vector<float> values;
    explicit Table(int lights = 200, int columns = 4, double noise = 1.0)
        : n(lights), blocks(columns), dirs(test::randomDome(lights, 1.2, 7)) {
        values.resize(size_t(n) * blocks);
        for (int i = 0; i < n; ++i)
            for (int j = 0; j < blocks; ++j) {
                const Eigen::Vector3d& d = dirs[size_t(i)];
                values[size_t(i) * blocks + j] =
                    float(10.0 * d.z() + 3.0 * j * d.x() - 2.0 * d.y() * d.y() +
                          0.01 * noise * std::sin(97.0 * i + j));
            }
    }
};

std::vector<uint8_t> encode(const Table& t, const LightPath& path, double step,
                            std::vector<float>& recon) {
    ByteWriter w;
    EXPECT_TRUE(encodeRdCoefficients(t.values.data(), t.n, t.blocks, path, step, 0, RdQuantiser{},
                                     w, &recon, nullptr));
    return w.take();
}

// The context set a coder 2 stream (u32 length, then the range-coded bytes) names in its
// first bit: 1 fine, 0 coarse.
int contextSet(const std::vector<uint8_t>& blob) {
    RangeDecoder d(blob.data() + 4, blob.size() - 4);
    return int(d.decodeFreq(2));
}

} // namespace

TEST(RdCoefficientCoder2, RoundTripStaysWithinTheCellAndCostsLessThanCoder1OnSmoothShading) {
    const Table t;
    const LightPath p1 = makeLightPath(t.dirs), p2 = makeLightPath(t.dirs, 2);
    // Coder 1's order and prediction are the same whichever coder the path is for.
    EXPECT_EQ(p2.order, p1.order);
    EXPECT_EQ(p2.from, p1.from);
    EXPECT_EQ(p2.weight, p1.weight);
    EXPECT_EQ(p2.coder, 2);
    int fitted = 0;
    for (int i = 0; i < t.n; ++i)
        fitted += p2.fitFrom[size_t(i)][3] >= 0;
    EXPECT_GT(fitted, t.n / 2) << "most samples are predicted by the plane through 4-6 neighbours";
    for (double step : {0.2, 0.02}) {
        std::vector<float> r1, r2;
        const std::vector<uint8_t> s1 = encode(t, p1, step, r1), s2 = encode(t, p2, step, r2);
        for (size_t i = 0; i < t.values.size(); ++i)
            ASSERT_LE(std::abs(r2[i] - t.values[i]), (0.5 + RdQuantiser{}.acOffset) * step + 1e-5)
                << "step " << step << " value " << i;
        std::vector<float> decoded(t.values.size());
        ByteReader r(s2);
        ASSERT_TRUE(decodeRdCoefficients(r, t.n, t.blocks, p2, step, 0, decoded.data()));
        EXPECT_EQ(r.remaining(), 0u);
        EXPECT_EQ(decoded, r2);
        EXPECT_LT(s2.size(), s1.size()) << "step " << step;
        if (step < 0.1) {
            EXPECT_LT(double(s2.size()), 0.9 * double(s1.size())) << "the plane predicts better";
        }
    }
}

// A long stream of smooth shading (400 lights x 60 blocks) takes the fine contexts and sign
// models, a short one of noise (24 x 2, whose levels tell nothing) the coarse ones; both decode
// as reconstructed.
TEST(RdCoefficientCoder2, LongStreamsTakeTheFineContextsShortOnesTheCoarse) {
    for (const auto& [lights, columns, noise, fine] :
         {std::tuple{400, 60, 1.0, 1}, std::tuple{24, 2, 300.0, 0}}) {
        const Table t(lights, columns, noise);
        const double step = 0.01;
        const LightPath p2 = makeLightPath(t.dirs, 2);
        std::vector<float> recon, decoded(t.values.size());
        const std::vector<uint8_t> s2 = encode(t, p2, step, recon);
        EXPECT_EQ(contextSet(s2), fine) << lights << " x " << columns << ", " << s2.size() << " B";
        ByteReader r(s2);
        ASSERT_TRUE(decodeRdCoefficients(r, t.n, t.blocks, p2, step, 0, decoded.data()));
        EXPECT_EQ(decoded, recon) << lights << " x " << columns;
    }
}

TEST(RdCoefficientCoder2, CorruptOrTruncatedStreamsAreRejected) {
    const Table t;
    const LightPath p2 = makeLightPath(t.dirs, 2);
    std::vector<float> recon, decoded(t.values.size());
    const std::vector<uint8_t> good = encode(t, p2, 0.02, recon);
    ASSERT_GT(good.size(), 16u);
    // Cut short (the length no longer matches, or the stream ends early).
    for (size_t cut : {size_t(3), good.size() / 2}) {
        std::vector<uint8_t> shorter(good.begin(), good.end() - long(cut));
        ByteReader r(shorter);
        const Status s = decodeRdCoefficients(r, t.n, t.blocks, p2, 0.02, 0, decoded.data());
        ASSERT_FALSE(s) << cut;
        EXPECT_NE(s.message().find("rd coefficients"), std::string::npos) << s.message();
    }
    std::vector<uint8_t> stream(good.begin() + 4, good.end()); // the range-coded bytes
    std::vector<uint8_t> cutStream(stream.begin(), stream.begin() + 4);
    ByteWriter w;
    w.blob(cutStream);
    ByteReader rc(w.buffer());
    EXPECT_FALSE(decodeRdCoefficients(rc, t.n, t.blocks, p2, 0.02, 0, decoded.data()));
    // A path without coder 2's neighbours is refused, not read out of bounds.
    LightPath broken = p2;
    broken.fitFrom.clear();
    ByteReader rg(good);
    EXPECT_FALSE(decodeRdCoefficients(rg, t.n, t.blocks, broken, 0.02, 0, decoded.data()));
}

// 48 lights without the light transform: the coefficients go along the light path, in coder 2
// (method 10, or 11 with sample blocks) where it costs less, which it does on the sample
// scene; the reader decodes what the encoder reconstructed, and a damaged COEF chunk is refused
// with a message that names it.
TEST(RdCoefficientCoder2, TheEncoderWritesMethod10And11AndAReaderDecodesThem) {
    const DataSet d = test::smallSample(32, 6, 8);
    EncodeSettings s;
    s.lightTransform = false;
    s.threads = 2;
    auto r = encodeDataSet(d, s);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    auto info = readBundleInfo(r->bundle);
    ASSERT_TRUE(info.isOk());
    const int method = info->settings.method;
    EXPECT_TRUE(method == kMethodRdSets3Coef2 || method == kMethodRdSets3Coef2Modes) << method;
    EXPECT_EQ(rdCoefficientCoder(method), 2);
    auto model = decodeBundle(r->bundle, 1);
    ASSERT_TRUE(model.isOk()) << model.status().message();
    EXPECT_EQ(model->coeff, r->model.coeff);
    auto metrics = evaluateModel(d, *model, 1);
    ASSERT_TRUE(metrics.isOk());
    EXPECT_NEAR(metrics->psnr, r->stats.metrics.psnr, 1e-9);
    EXPECT_GT(metrics->psnr, 30.0);

    auto cut =
        decodeBundle(test::withPayload(r->bundle, bundle::kTagCoeff,
                                       [](std::vector<uint8_t>& p) { p.resize(p.size() - 5); }),
                     1);
    ASSERT_FALSE(cut.isOk());
    EXPECT_NE(cut.status().message().find("COEF"), std::string::npos) << cut.status().message();
}

// A bundle of the build before coder 2 (method 7: coder 1 along the light path) decodes as it
// did: the PSNR that build printed for it, to 1e-6 dB (tests/data/bundles/README.md).
TEST(RdCoefficientCoder2, Method7BundleOfTheBuildBeforeDecodesAsItDid) {
    const std::vector<uint8_t> bytes = test::storedBundle("rd-method7-16x16.relume");
    ASSERT_FALSE(bytes.empty()) << "tests/data/bundles/rd-method7-16x16.relume";
    auto info = readBundleInfo(bytes);
    ASSERT_TRUE(info.isOk()) << info.status().message();
    EXPECT_EQ(info->settings.method, kMethodRdSets3);
    auto model = decodeBundle(bytes, 1);
    ASSERT_TRUE(model.isOk()) << model.status().message();
    const DataSet d = test::smallSample(16, 6, 8);
    auto metrics = evaluateModel(d, *model, 1);
    ASSERT_TRUE(metrics.isOk()) << metrics.status().message();
    EXPECT_NEAR(metrics->psnr, 28.170616798982294, 1e-6);
}
