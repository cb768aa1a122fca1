// Profile rd: the value coders (dead-zone quantisers with context models), the light path, and
// whole bundles: the coded domain, the quality knob, the decoder's mirror and bad input.
#include "codec/rd_codec.h"
#include "encode/encoder_rd.h"

#include "codec/dct.h"
#include "relume/bundle.h"
#include "relume/bundle_format.h"
#include "relume/color.h"
#include "relume/encoder.h"
#include "relume/rate_control.h"
#include "relume/relight.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>

using namespace relume;
using namespace relume::detail;

namespace {

std::vector<float> texturePlane(int w, int h, uint32_t seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> noise(0.0f, 0.02f);
    std::vector<float> p(size_t(w) * h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            p[size_t(y) * w + x] = 0.5f + 0.3f * std::sin(x * 0.21f) * std::cos(y * 0.13f) +
                                   (x > w / 2 ? 0.2f : 0.0f) + noise(rng);
    return p;
}

double mse(const std::vector<float>& a, const std::vector<float>& b) {
    double s = 0;
    for (size_t i = 0; i < a.size(); ++i)
        s += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
    return s / double(a.size());
}

} // namespace

TEST(RdPlane, RoundTripErrorFollowsTheStepAndBlocksWithoutAStepAreZero) {
    const int w = 48, h = 32;
    const std::vector<float> plane = texturePlane(w, h, 1);
    double lastMse = 1e9;
    size_t lastBytes = 0;
    for (float step : {0.2f, 0.05f, 0.01f}) {
        std::vector<float> steps(size_t(w / 8) * (h / 8), step);
        steps[3] = 0; // block 3 is not coded
        ByteWriter w1;
        std::vector<float> recon;
        std::vector<double> bits;
        ASSERT_TRUE(encodeRdPlane(plane.data(), w, h, steps, 2, RdQuantiser{}, w1, &recon, &bits));
        EXPECT_EQ(bits[3], 0.0);
        std::vector<float> decoded(plane.size(), -1.0f);
        ByteReader r(w1.buffer());
        ASSERT_TRUE(decodeRdPlane(r, w, h, steps, 2, decoded.data(), size_t(w)));
        EXPECT_EQ(r.remaining(), 0u);
        EXPECT_EQ(decoded, recon) << "the decoder mirrors the encoder";
        // Block 3 (x 24..31, y 0..7) decodes as zeros; elsewhere the error is about step^2 / 12
        // at most (dead zones round small values to 0, which removes less).
        std::vector<float> coded = plane, got = decoded;
        for (int y = 0; y < 8; ++y)
            for (int x = 24; x < 32; ++x) {
                EXPECT_EQ(decoded[size_t(y) * w + x], 0.0f);
                coded[size_t(y) * w + x] = got[size_t(y) * w + x] = 0;
            }
        const double e = mse(coded, got);
        EXPECT_LT(e, double(step) * step / 12.0 * 1.6) << step;
        EXPECT_LT(e, lastMse);
        EXPECT_GT(w1.size(), lastBytes) << "a finer step costs more";
        lastMse = e;
        lastBytes = w1.size();
    }
}

TEST(RdPlane, CorruptOrTruncatedStreamsAreRejected) {
    const int w = 32, h = 32;
    const std::vector<float> plane = texturePlane(w, h, 2);
    const std::vector<float> steps(16, 0.02f);
    ByteWriter wr;
    ASSERT_TRUE(encodeRdPlane(plane.data(), w, h, steps, 0, RdQuantiser{}, wr, nullptr, nullptr));
    const std::vector<uint8_t> good = wr.take();
    std::vector<float> out(plane.size());
    int rejected = 0;
    for (size_t cut = 0; cut + 1 < good.size(); cut += 3) {
        std::vector<uint8_t> bad(good.begin(), good.begin() + long(cut));
        ByteReader r(bad);
        const Status s = decodeRdPlane(r, w, h, steps, 0, out.data(), size_t(w));
        if (!s) {
            ++rejected;
            EXPECT_EQ(s.code(), ErrorCode::FormatError);
            EXPECT_FALSE(s.message().empty());
        }
        for (float v : out)
            ASSERT_TRUE(std::isfinite(v));
    }
    EXPECT_GT(rejected, 0);
    // NaN input is refused with a message, not coded.
    std::vector<float> nan = plane;
    nan[5] = NAN;
    ByteWriter w2;
    EXPECT_FALSE(encodeRdPlane(nan.data(), w, h, steps, 0, RdQuantiser{}, w2, nullptr, nullptr));
}

// Plane coder 2 (methods 4-6): a channel's planes in one stream. Each plane decodes as the
// encoder reconstructed it, exactly as plane coder 1 would quantise it; a plane with no step is
// skipped; many weak components (as the later eigenimages are) cost fewer bytes together than
// apart, where each stream learns its models from scratch.
TEST(RdPlaneSet, DecodesWhatTheEncoderReconstructedAndSharesItsModels) {
    const int w = 64, h = 48, nb = (w / 8) * (h / 8);
    std::vector<std::vector<float>> planes;
    for (int c = 0; c < 20; ++c) {
        std::vector<float> p = texturePlane(w, h, 10 + uint32_t(c));
        for (float& v : p)
            v *= 1.0f / float(c + 1); // weaker components, as eigenimages are
        planes.push_back(std::move(p));
    }
    std::vector<std::vector<float>> steps(planes.size(), std::vector<float>(size_t(nb), 0.02f));
    steps[2].assign(size_t(nb), 0.0f); // component 2 not coded anywhere
    steps[4][7] = 0;                   // one block of component 4 not coded
    std::vector<const float*> in;
    for (size_t i = 0; i < planes.size(); ++i)
        in.push_back(i == 2 ? nullptr : planes[i].data());
    ByteWriter set;
    std::vector<std::vector<float>> recon;
    std::vector<std::vector<double>> bits;
    ASSERT_TRUE(encodeRdPlaneSet(in, w, h, steps, 2, RdQuantiser{}, set, &recon, &bits));
    std::vector<std::vector<float>> out(planes.size(), std::vector<float>(size_t(w) * h, -1.0f));
    std::vector<float*> outs;
    for (auto& o : out)
        outs.push_back(o.data());
    ByteReader r(set.buffer());
    ASSERT_TRUE(decodeRdPlaneSet(r, w, h, steps, 2, outs, size_t(w)));
    EXPECT_EQ(r.remaining(), 0u);
    size_t apart = 0;
    for (size_t i = 0; i < planes.size(); ++i) {
        if (i == 2) {
            EXPECT_EQ(out[i], std::vector<float>(size_t(w) * h, 0.0f));
            for (double b : bits[i])
                EXPECT_EQ(b, 0.0);
            continue;
        }
        EXPECT_EQ(out[i], recon[i]) << "plane " << i;
        // The same indices as plane coder 1 gives: the same reconstruction.
        ByteWriter one;
        std::vector<float> recon1;
        ASSERT_TRUE(encodeRdPlane(planes[i].data(), w, h, steps[i], 2, RdQuantiser{}, one, &recon1,
                                  nullptr));
        EXPECT_EQ(recon1, recon[i]) << "plane " << i;
        apart += one.size();
        EXPECT_LT(mse(planes[i], recon[i]), 0.02 * 0.02 / 12.0 * 1.6 + (i == 4 ? 0.01 : 0.0));
    }
    EXPECT_LT(set.size(), apart) << "one stream with shared models against one per plane";
    // Truncated or corrupt: refused with a message, never a crash or a non-finite value.
    const std::vector<uint8_t> good = set.take();
    int rejected = 0;
    for (size_t cut = 0; cut + 1 < good.size(); cut += 5) {
        std::vector<uint8_t> bad(good.begin(), good.begin() + long(cut));
        ByteReader br(bad);
        const Status st = decodeRdPlaneSet(br, w, h, steps, 2, outs, size_t(w));
        if (!st) {
            ++rejected;
            EXPECT_EQ(st.code(), ErrorCode::FormatError);
        }
        for (const auto& o : out)
            for (float v : o)
                ASSERT_TRUE(std::isfinite(v));
    }
    EXPECT_GT(rejected, 0);
    std::vector<const float*> missing = in;
    missing[3] = nullptr; // component 3 has steps
    ByteWriter none;
    EXPECT_FALSE(encodeRdPlaneSet(missing, w, h, steps, 2, RdQuantiser{}, none, nullptr, nullptr))
        << "a plane with steps needs its values";
    std::vector<std::vector<float>> fewer(steps.begin(), steps.end() - 1);
    ByteReader br(good);
    EXPECT_FALSE(decodeRdPlaneSet(br, w, h, fewer, 2, outs, size_t(w)))
        << "one step list per output plane";
}

TEST(RdCoefficients, ClosedLoopPredictionKeepsEveryErrorWithinTheCell) {
    // A smooth function over a scattered dome, 3 blocks.
    const auto d = test::syntheticU8(8, 8, 40, [](int, int, int, int) { return 0; }).directions;
    const int n = int(d.size()), blocks = 3;
    std::vector<float> table(size_t(n) * blocks);
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < blocks; ++j)
            table[size_t(i) * blocks + j] =
                float(10.0 * d[size_t(i)].z() + 3.0 * j * d[size_t(i)].x() - 1.0 * j);
    const LightPath path = makeLightPath(d);
    ASSERT_EQ(path.order.size(), size_t(n));
    EXPECT_EQ(path.from[size_t(path.order[0])][0], -1) << "the first sample has no prediction";
    for (double step : {0.5, 0.05}) {
        ByteWriter w;
        std::vector<float> recon;
        ASSERT_TRUE(encodeRdCoefficients(table.data(), n, blocks, path, step, 0, RdQuantiser{}, w,
                                         &recon, nullptr));
        for (size_t i = 0; i < table.size(); ++i)
            ASSERT_LE(std::abs(recon[i] - table[i]), (0.5 + RdQuantiser{}.acOffset) * step + 1e-5)
                << i;
        std::vector<float> decoded(table.size());
        ByteReader r(w.buffer());
        ASSERT_TRUE(decodeRdCoefficients(r, n, blocks, path, step, 0, decoded.data()));
        EXPECT_EQ(decoded, recon);
        // Cut short: rejected.
        std::vector<uint8_t> cut(w.buffer().begin(), w.buffer().end() - 3);
        ByteReader rc(cut);
        EXPECT_FALSE(decodeRdCoefficients(rc, n, blocks, path, step, 0, decoded.data()));
    }
}

TEST(RdBundle, DefaultsCodeStoredValuesAndRecordTheDomainAndQuality) {
    const DataSet d = test::smallSample(48, 5, 6);
    auto r = encodeDataSet(d, EncodeSettings{});
    ASSERT_TRUE(r.isOk()) << r.status().message();
    EXPECT_EQ(r->model.domain, CodedDomain::Stored);
    auto info = readBundleInfo(r->bundle);
    ASSERT_TRUE(info.isOk());
    // rd, eigenimages as plane sets (plane coder 3); 10: with the coefficients' coder 2
    EXPECT_TRUE(info->settings.method == 7 || info->settings.method == 10)
        << int(info->settings.method);
    EXPECT_DOUBLE_EQ(info->settings.quality, EncodeSettings{}.quality);
    EXPECT_EQ(info->header.domain, CodedDomain::Stored);
    // What a reader decodes is what the encoder reconstructed.
    auto m = decodeBundle(r->bundle, 1);
    ASSERT_TRUE(m.isOk()) << m.status().message();
    EXPECT_EQ(m->coeff, r->model.coeff);
    EXPECT_EQ(m->eigenYcc, r->model.eigenYcc);
    EXPECT_EQ(m->meanYcc, r->model.meanYcc);
    // Linear stays an option, and the paper profile is the published method (META revision 1).
    EncodeSettings lin;
    lin.domain = CodedDomain::Linear;
    auto l = encodeDataSet(d, lin);
    ASSERT_TRUE(l.isOk());
    EXPECT_EQ(l->model.domain, CodedDomain::Linear);
    auto p = encodeDataSet(d, test::paperDefaults());
    ASSERT_TRUE(p.isOk());
    auto pi = readBundleInfo(p->bundle);
    ASSERT_TRUE(pi.isOk());
    EXPECT_EQ(pi->settings.method, 0);
    EXPECT_EQ(pi->header.domain, CodedDomain::Linear);
    // Coding the stored values beats coding linear radiance at the same quality, by far more
    // than the bytes it adds: PSNR is measured on the stored values (measured 35.68 dB at
    // 28005 bytes against 27.79 dB at 22487 bytes).
    EXPECT_GT(r->stats.metrics.psnr, l->stats.metrics.psnr + 4.0);
}

TEST(RdBundle, QualityIsOneKnobForSizeAndPsnr) {
    const DataSet d = test::smallSample(48, 5, 6);
    EncoderSession session(d);
    double lastPsnr = 0;
    uint64_t lastBytes = 0;
    for (double q : {26.0, 34.0, 42.0, 50.0}) {
        EncodeSettings s;
        s.quality = q;
        auto r = session.encode(s);
        ASSERT_TRUE(r.isOk()) << r.status().message();
        EXPECT_GT(r->stats.metrics.psnr, lastPsnr) << q;
        EXPECT_GT(r->stats.bundleBytes, lastBytes) << q;
        lastPsnr = r->stats.metrics.psnr;
        lastBytes = r->stats.bundleBytes;
    }
    EXPECT_GT(lastPsnr, 40.0);
}

TEST(RdBundle, FloatInputIsCodedInTheLogDomain) {
    // Radiance spanning 1e-3 .. 10: the log domain keeps the dark half.
    const auto dirs = test::syntheticU8(8, 8, 10, [](int, int, int, int) { return 0; }).directions;
    DataSet d;
    d.source = "float";
    d.stack.allocate(32, 16, int(dirs.size()), SampleFormat::Float, Transfer::Linear);
    for (int i = 0; i < int(dirs.size()); ++i) {
        float* img = d.stack.f32Image(i);
        for (int y = 0; y < 16; ++y)
            for (int x = 0; x < 32; ++x)
                for (int c = 0; c < 3; ++c)
                    img[(size_t(y) * 32 + x) * 3 + c] =
                        float(std::pow(10.0, -3.0 + 4.0 * x / 31.0) *
                              (0.6 + 0.4 * dirs[size_t(i)].z()) * (1.0 + 0.1 * c));
        d.names.push_back("img_" + std::to_string(i) + ".exr");
        d.directions.push_back(dirs[size_t(i)]);
    }
    d.grid = detectGrid(d.directions);
    auto r = encodeDataSet(d, EncodeSettings{});
    ASSERT_TRUE(r.isOk()) << r.status().message();
    EXPECT_EQ(r->model.domain, CodedDomain::Log);
    const ImageF img = r->model.reconstruct(0);
    // Relative error stays small at both ends of the range.
    for (int x : {0, 31}) {
        const double want = d.stack.f32Image(0)[size_t(x) * 3];
        EXPECT_NEAR(img.at(x, 0, 0) / want, 1.0, 0.08) << x;
    }
    EXPECT_NEAR(domainToLinear(CodedDomain::Log, Transfer::Linear,
                               linearToDomain(CodedDomain::Log, Transfer::Linear, 3.5f)),
                3.5f, 1e-4f);
}

TEST(RdBundle, TruncatedAndCorruptBundlesAreRejectedOrDecodeFinite) {
    const DataSet d = test::smallSample(32, 4, 5);
    EncodeSettings s;
    s.evaluate = false;
    auto r = encodeDataSet(d, s);
    ASSERT_TRUE(r.isOk());
    const std::vector<uint8_t>& good = r->bundle;
    for (size_t cut = 0; cut < good.size(); cut += 97) {
        std::vector<uint8_t> bad(good.begin(), good.begin() + long(cut));
        auto m = decodeBundle(bad);
        EXPECT_FALSE(m.isOk()) << "cut at " << cut;
        if (!m.isOk()) {
            EXPECT_FALSE(m.status().message().empty());
        }
    }
}

TEST(RdRateControl, ATargetAboveWhatKGivesRaisesK) {
    const DataSet d = test::smallSample(48, 5, 6);
    EncoderSession session(d);
    EncodeSettings s;
    s.k = 2;
    s.sampleBlocks = false; // the PCA's cap alone (sample blocks would reach it at k 2)
    auto low = session.encode(s);
    ASSERT_TRUE(low.isOk());
    const double target = low->stats.metrics.psnr + 4.0;
    auto rc = encodeToTarget(session, s, {RateTarget::Kind::Psnr, target});
    ASSERT_TRUE(rc.isOk()) << rc.status().message();
    EXPECT_TRUE(rc->reached) << rc->note;
    EXPECT_GT(rc->settings.k, 2);
    EXPECT_NEAR(rc->result.stats.metrics.psnr, target, kPsnrTolerance);
}

namespace {

// m images whose 8x8 blocks each hold a DC and two DCT basis functions of their own, drawn
// independently for every image (like a JPEG capture's own noise, on the JPEG grid): nothing a
// block's PCA over the lights could share, everything an 8x8 DCT codes in a few values.
DataSet sparseDctNoise(int w, int h, int m, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> pos(1, 63);
    std::uniform_real_distribution<float> amp(-0.5f, 0.5f);
    std::vector<float> planes(size_t(m) * w * h);
    for (int i = 0; i < m; ++i)
        for (int by = 0; by < h / 8; ++by)
            for (int bx = 0; bx < w / 8; ++bx) {
                float f[64] = {}, px[64];
                f[0] = 4.0f;
                f[pos(rng)] = amp(rng);
                f[pos(rng)] = amp(rng);
                inverseDct8x8(f, px);
                for (int y = 0; y < 8; ++y)
                    for (int x = 0; x < 8; ++x)
                        planes[(size_t(i) * h + by * 8 + y) * w + bx * 8 + x] = px[y * 8 + x];
            }
    return test::syntheticU8(w, h, m, [&](int i, int x, int y, int) {
        return int(std::clamp(std::lround(255.0f * planes[(size_t(i) * h + y) * w + x]), 0L, 255L));
    });
}

using test::chunkOf;

} // namespace

TEST(RdSampleBlocks, BlocksNoBasisSharesKeepTheirSamplesAtFewerBytes) {
    const int m = 12;
    const DataSet d = sparseDctNoise(32, 32, m, 7);
    auto with = encodeDataSet(d, EncodeSettings{});
    EncodeSettings off;
    off.sampleBlocks = false;
    auto without = encodeDataSet(d, off);
    ASSERT_TRUE(with.isOk()) << with.status().message();
    ASSERT_TRUE(without.isOk()) << without.status().message();
    auto chunks = readChunks(with->bundle.data(), with->bundle.size());
    ASSERT_TRUE(chunks.isOk());
    const Chunk* mode = chunkOf(*chunks, bundle::kTagMode);
    ASSERT_NE(mode, nullptr) << "no block kept its samples";
    int sampleBlocks = 0;
    for (int b = 0; b < int(mode->payload.size()); ++b)
        if (mode->payload[size_t(b)] == kBlockSamples) {
            ++sampleBlocks;
            EXPECT_EQ(with->model.rankOf(0, b), m) << b;
        }
    EXPECT_GT(sampleBlocks, 0);
    EXPECT_EQ(with->model.k, m);
    auto info = readBundleInfo(with->bundle);
    ASSERT_TRUE(info.isOk());
    EXPECT_TRUE(info->settings.method == 8 || info->settings.method == 11) // 11: coder 2
        << "an older reader must refuse it, not misread it: " << int(info->settings.method);
    auto offChunks = readChunks(without->bundle.data(), without->bundle.size());
    ASSERT_TRUE(offChunks.isOk());
    EXPECT_EQ(chunkOf(*offChunks, bundle::kTagMode), nullptr);
    // Fewer bytes, and no worse (the samples' own DCT zeros are exact).
    EXPECT_LT(with->stats.bundleBytes, without->stats.bundleBytes);
    EXPECT_GT(with->stats.metrics.psnr, without->stats.metrics.psnr - 0.1);
    EXPECT_GT(with->stats.metrics.psnr, 36.0);
    // What a reader decodes is what the encoder reconstructed, and a light at a sample's
    // direction gives that sample's image.
    auto model = decodeBundle(with->bundle, 1);
    ASSERT_TRUE(model.isOk()) << model.status().message();
    EXPECT_EQ(model->coeff, with->model.coeff);
    EXPECT_EQ(model->eigenYcc, with->model.eigenYcc);
    const auto shared = std::make_shared<const Model>(std::move(*model));
    const RelightEngine engine(shared);
    for (int i : {0, 5, 11}) {
        Light l;
        l.dir = d.directions[size_t(i)];
        const ImageF lit = engine.relight(std::span<const Light>(&l, 1), 1);
        const ImageF want = shared->reconstruct(i);
        ASSERT_EQ(lit.data.size(), want.data.size());
        double err = 0;
        for (size_t p = 0; p < lit.data.size(); ++p)
            err += std::abs(double(lit.data[p]) - want.data[p]);
        EXPECT_LT(err / double(lit.data.size()), 1.0 / 255) << i;
    }
}

TEST(RdSampleBlocks, ASmoothSceneKeepsItsPcaEverywhere) {
    auto r = encodeDataSet(test::smallSample(48, 5, 6), EncodeSettings{});
    ASSERT_TRUE(r.isOk()) << r.status().message();
    auto chunks = readChunks(r->bundle.data(), r->bundle.size());
    ASSERT_TRUE(chunks.isOk());
    EXPECT_EQ(chunkOf(*chunks, bundle::kTagMode), nullptr);
}

TEST(RdSampleBlocks, BadModeChunksAreRejectedWithTheReason) {
    EncodeSettings s;
    s.evaluate = false;
    auto r = encodeDataSet(sparseDctNoise(32, 32, 12, 7), s);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    auto chunks = readChunks(r->bundle.data(), r->bundle.size());
    ASSERT_TRUE(chunks.isOk());
    auto withMode = [&](const std::function<void(std::vector<uint8_t>&)>& edit) {
        std::vector<Chunk> c = *chunks;
        for (Chunk& x : c)
            if (x.tag == bundle::kTagMode)
                edit(x.payload);
        return decodeBundle(writeChunks(c), 1);
    };
    auto unknown = withMode([](std::vector<uint8_t>& p) { p[0] = 7; });
    ASSERT_FALSE(unknown.isOk());
    EXPECT_NE(unknown.status().message().find("MODE chunk: unknown block mode 7"),
              std::string::npos)
        << unknown.status().message();
    // Without its MODE chunk a method-5 bundle is refused (it would decode the wrong images).
    {
        std::vector<Chunk> c;
        for (const Chunk& x : *chunks)
            if (x.tag != bundle::kTagMode)
                c.push_back(x);
        auto lacking = decodeBundle(writeChunks(c), 1);
        ASSERT_FALSE(lacking.isOk());
        EXPECT_NE(lacking.status().message().find("lacks its MODE chunk"), std::string::npos)
            << lacking.status().message();
    }
    auto shorter = withMode([](std::vector<uint8_t>& p) { p.pop_back(); });
    ASSERT_FALSE(shorter.isOk());
    EXPECT_NE(shorter.status().message().find("MODE chunk"), std::string::npos);
    // A sample block must keep all m samples.
    const Chunk* rank = chunkOf(*chunks, bundle::kTagRank);
    ASSERT_NE(rank, nullptr);
    int pcaBlock = -1;
    for (size_t b = 0; b < rank->payload.size(); ++b)
        if (rank->payload[b] < 12)
            pcaBlock = int(b);
    if (pcaBlock >= 0) {
        auto wrongRank = withMode([&](std::vector<uint8_t>& p) { p[size_t(pcaBlock)] = 1; });
        ASSERT_FALSE(wrongRank.isOk());
        EXPECT_NE(wrongRank.status().message().find("needs rank m"), std::string::npos)
            << wrongRank.status().message();
    }
}
