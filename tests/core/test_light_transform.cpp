// The light transform of the rd coefficients (META method 3, LBAS chunk).
#include "codec/light_transform.h"
#include "codec/rd_codec.h"

#include "relume/bundle.h"
#include "relume/bundle_format.h"
#include "relume/encoder.h"

#include "test_util.h"

#include <Eigen/Core>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

using namespace relume;
using namespace relume::detail;

namespace {

// Modes of random columns that live mostly in a few smooth directions over m samples.
LightModes someModes(int m, int columns, uint32_t seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, 1.0);
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(m, m);
    for (int j = 0; j < columns; ++j) {
        Eigen::VectorXd x(m);
        const double a = n(rng), b = n(rng), c = 0.05 * n(rng);
        for (int i = 0; i < m; ++i)
            x[i] = a * std::cos(0.3 * i) + b * std::sin(0.11 * i) + c * n(rng);
        G += x * x.transpose();
    }
    return principalLightModes(G, columns);
}

double orthonormalityError(const Eigen::MatrixXd& W) {
    return (W.transpose() * W - Eigen::MatrixXd::Identity(W.cols(), W.cols()))
        .cwiseAbs()
        .maxCoeff();
}

// The spiral test::syntheticU8 puts its lights on.
std::vector<Eigen::Vector3d> someDirections(int m) {
    std::vector<Eigen::Vector3d> d;
    for (int i = 0; i < m; ++i)
        d.push_back(anglesToDirection(0.2 + 1.2 * (i + 0.5) / m, 2.4 * i));
    return d;
}

using test::chunkOf;

} // namespace

TEST(LightTransform, TheDecodedBasisIsTheEncodersAndOrthonormal) {
    const LightModes lm = someModes(40, 300, 3);
    EXPECT_GT(lm.energy[0], 10 * lm.energy[3]) << "the columns hold few strong modes";
    Eigen::MatrixXd written, read;
    const std::vector<uint8_t> payload = writeLightBasis(lm, 0.04, written);
    ASSERT_TRUE(readLightBasis(payload, 40, read).isOk());
    EXPECT_EQ(written, read) << "both sides must use the very same basis";
    EXPECT_LT(orthonormalityError(read), 1e-12);
    // The strong modes survive their quantisation: the basis still compacts the columns.
    EXPECT_GT(std::abs(read.col(0).dot(lm.modes.col(0))), 0.999);
    EXPECT_GT(std::abs(read.col(1).dot(lm.modes.col(1))), 0.999);
}

TEST(LightTransform, ModesThatQuantiseToNothingStillGiveABasis) {
    // At a huge step every weak mode rounds to zero or to a copy of a stronger one.
    const LightModes lm = someModes(24, 50, 5);
    Eigen::MatrixXd written, read;
    const std::vector<uint8_t> payload = writeLightBasis(lm, 1e3, written);
    ASSERT_TRUE(readLightBasis(payload, 24, read).isOk());
    EXPECT_EQ(written, read);
    EXPECT_LT(orthonormalityError(read), 1e-12);
    EXPECT_TRUE(read.allFinite());
}

TEST(LightTransform, CorruptBasesAreRejectedNamingTheChunk) {
    const LightModes lm = someModes(16, 40, 9);
    Eigen::MatrixXd w, r;
    const std::vector<uint8_t> payload = writeLightBasis(lm, 0.04, w);
    auto expectRejected = [&](std::vector<uint8_t> p, int m, const std::string& what) {
        const Status s = readLightBasis(p, m, r);
        ASSERT_FALSE(s.isOk()) << what;
        EXPECT_EQ(s.code(), ErrorCode::FormatError) << what;
        EXPECT_NE(s.message().find("LBAS chunk"), std::string::npos) << s.message();
    };
    expectRejected(payload, 17, "another sample count");
    std::vector<uint8_t> badExp = payload;
    badExp[2] = 40; // the first mode's step exponent
    expectRejected(badExp, 16, "exponent out of range");
    for (size_t cut : {size_t(1), size_t(10), payload.size() - 3})
        expectRejected(std::vector<uint8_t>(payload.begin(), payload.begin() + long(cut)), 16,
                       "truncated at " + std::to_string(cut));
    std::vector<uint8_t> longer = payload;
    longer.push_back(0);
    expectRejected(longer, 16, "trailing byte");
}

TEST(LightTransform, TransformCodedColumnsDecodeAsTheEncoderReconstructedThem) {
    const int m = 30, blocks = 20;
    const LightModes lm = someModes(m, 200, 11);
    Eigen::MatrixXd basis;
    writeLightBasis(lm, 0.02, basis);
    LightPath path = makeLightPath(someDirections(m));
    path.transform = std::make_shared<const Eigen::MatrixXd>(basis);
    std::mt19937 rng(2);
    std::normal_distribution<double> n(0.0, 1.0);
    std::vector<float> table(size_t(m) * blocks);
    for (int j = 0; j < blocks; ++j) {
        const double a = n(rng), b = n(rng);
        for (int i = 0; i < m; ++i)
            table[size_t(i) * blocks + j] = float(a * std::cos(0.3 * i) + b * std::sin(0.11 * i));
    }
    const double step = 0.02;
    ByteWriter w;
    std::vector<float> recon;
    ASSERT_TRUE(encodeRdCoefficients(table.data(), m, blocks, path, step, 0, RdQuantiser{}, w,
                                     &recon, nullptr)
                    .isOk());
    const std::vector<uint8_t> bytes = w.take();
    std::vector<float> decoded(table.size());
    ByteReader r(bytes);
    ASSERT_TRUE(decodeRdCoefficients(r, m, blocks, path, step, 0, decoded.data()).isOk());
    EXPECT_EQ(decoded, recon);
    // The basis is orthonormal: the error is the quantisers' (at most about step / 2 per mode,
    // rounding toward zero by the dead zone's 0.1).
    double se = 0;
    for (size_t i = 0; i < table.size(); ++i)
        se += (double(decoded[i]) - table[i]) * (double(decoded[i]) - table[i]);
    EXPECT_LT(std::sqrt(se / double(table.size())), 0.6 * step);
    // Truncated: an error, not a crash.
    std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + long(bytes.size() / 2));
    ByteReader rc(cut);
    EXPECT_FALSE(decodeRdCoefficients(rc, m, blocks, path, step, 0, decoded.data()).isOk());
}

TEST(LightTransform, FewLightsGetTheBasisWhereItIsSmallerAndDecode) {
    // A bumpy matte surface under 40 scattered lights: every pixel's shading is a smooth
    // function of the light, the same few functions everywhere.
    const int m = 40;
    const std::vector<Eigen::Vector3d> dirs = someDirections(m);
    const DataSet d = test::syntheticU8(96, 96, m, [&](int i, int x, int y, int c) {
        const Eigen::Vector3d n =
            Eigen::Vector3d(0.4 * std::sin(0.31 * x + 0.2 * y), 0.4 * std::cos(0.27 * y), 1.0)
                .normalized();
        const double albedo =
            (0.5 + 0.3 * std::sin(0.5 * x) * std::cos(0.4 * y)) * (c == 0   ? 1.0
                                                                   : c == 1 ? 0.8
                                                                            : 0.6);
        return int(std::lround(230.0 * albedo * std::max(0.0, n.dot(dirs[size_t(i)]))));
    });
    EncodeSettings on, off;
    off.lightTransform = false;
    on.block = off.block = 16; // the same blocks both ways: only the coefficients' coding differs
    auto with = encodeDataSet(d, on);
    auto without = encodeDataSet(d, off);
    ASSERT_TRUE(with.isOk()) << with.status().message();
    ASSERT_TRUE(without.isOk()) << without.status().message();
    auto chunks = readChunks(with->bundle.data(), with->bundle.size());
    ASSERT_TRUE(chunks.isOk());
    ASSERT_NE(chunkOf(*chunks, bundle::kTagLightBasis), nullptr) << "smooth shading: a basis";
    auto info = readBundleInfo(with->bundle);
    ASSERT_TRUE(info.isOk());
    EXPECT_EQ(info->settings.method, 9); // LBAS, eigenimages as plane sets (plane coder 3)
    auto offChunks = readChunks(without->bundle.data(), without->bundle.size());
    ASSERT_TRUE(offChunks.isOk());
    EXPECT_EQ(chunkOf(*offChunks, bundle::kTagLightBasis), nullptr);
    const Chunk* coefOn = chunkOf(*chunks, bundle::kTagCoeff);
    const Chunk* coefOff = chunkOf(*offChunks, bundle::kTagCoeff);
    ASSERT_TRUE(coefOn && coefOff);
    const size_t basisBytes = chunkOf(*chunks, bundle::kTagLightBasis)->payload.size();
    std::printf("COEF %zu + LBAS %zu B against COEF %zu B; bundle %llu B %.2f dB against %llu B "
                "%.2f dB\n",
                coefOn->payload.size(), basisBytes, coefOff->payload.size(),
                (unsigned long long)with->stats.bundleBytes, with->stats.metrics.psnr,
                (unsigned long long)without->stats.bundleBytes, without->stats.metrics.psnr);
    EXPECT_LT(coefOn->payload.size() + basisBytes, coefOff->payload.size());
    EXPECT_LT(with->stats.bundleBytes, without->stats.bundleBytes);
    EXPECT_GT(with->stats.metrics.psnr, without->stats.metrics.psnr - 0.1);
    // A reader decodes what the encoder reconstructed.
    auto model = decodeBundle(with->bundle, 1);
    ASSERT_TRUE(model.isOk()) << model.status().message();
    EXPECT_EQ(model->coeff, with->model.coeff);
    EXPECT_EQ(model->eigenYcc, with->model.eigenYcc);
    // Without its basis a method-6 bundle is refused; a basis in a method-4 bundle too.
    std::vector<Chunk> lacking;
    for (const Chunk& c : *chunks)
        if (c.tag != bundle::kTagLightBasis)
            lacking.push_back(c);
    auto refused = decodeBundle(writeChunks(lacking), 1);
    ASSERT_FALSE(refused.isOk());
    EXPECT_NE(refused.status().message().find("lacks its LBAS chunk"), std::string::npos)
        << refused.status().message();
    std::vector<Chunk> extra = *offChunks;
    extra.push_back(*chunkOf(*chunks, bundle::kTagLightBasis));
    auto stray = decodeBundle(writeChunks(extra), 1);
    ASSERT_FALSE(stray.isOk());
    EXPECT_NE(stray.status().message().find("LBAS chunk in a bundle of method"), std::string::npos)
        << stray.status().message();
}
