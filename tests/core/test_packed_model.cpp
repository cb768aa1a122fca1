// Packed models (ModelPlanes::Packed): a profile-rd bundle decoded into the tiles each block
// keeps gives the same frames, images and (expanded) planes as the full decode, in less memory;
// profile paper decodes full; errors are the full decode's.
#include "relume/bundle.h"
#include "relume/bundle_format.h"
#include "relume/encoder.h"
#include "relume/relight.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <random>
#include <vector>

using namespace relume;

namespace {

std::vector<Light> someLights(int n, int seed) {
    std::vector<Light> lights;
    for (int i = 0; i < n; ++i) {
        Light l;
        const double a = 0.9 * i + 0.37 * seed;
        l.dir = Eigen::Vector3d(0.6 * std::cos(a), 0.6 * std::sin(a), 0.55).normalized();
        l.intensity = 1.5 / n;
        l.color = Eigen::Vector3d(1.0, 0.9, 0.8 + 0.05 * i);
        lights.push_back(l);
    }
    return lights;
}

// Bitwise equality (NaN where the other has NaN).
bool sameBits(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() &&
           (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

struct Decoded {
    Model full, packed;
};

Decoded decodeBoth(const std::vector<uint8_t>& bundle, int threads) {
    auto full = decodeBundle(bundle, threads);
    auto packed = decodeBundle(bundle, threads, ModelPlanes::Packed);
    EXPECT_TRUE(full.isOk()) << full.status().message();
    EXPECT_TRUE(packed.isOk()) << packed.status().message();
    return {full ? std::move(*full) : Model{}, packed ? std::move(*packed) : Model{}};
}

// Frames of both under 1, 3 and 8 lights, threads 1 and 2: bit for bit the same.
void expectSameFrames(const Model& full, const Model& packed) {
    RelightEngine a(std::make_shared<const Model>(full));
    RelightEngine b(std::make_shared<const Model>(packed));
    for (int n : {1, 3, 8})
        for (int threads : {1, 2}) {
            const std::vector<Light> lights = someLights(n, threads);
            ImageF fa, fb;
            a.relight(lights, fa, threads);
            b.relight(lights, fb, threads);
            ASSERT_FALSE(fa.data.empty());
            EXPECT_TRUE(sameBits(fa.data, fb.data)) << n << " lights, " << threads << " threads";
        }
}

// Images of independent noise (a PCA gains nothing): blocks keep their samples (MODE chunk).
DataSet noiseStack(int size, int m) {
    std::mt19937 rng(11);
    std::uniform_int_distribution<int> u(0, 255);
    std::vector<int> values(size_t(size) * size * 3 * m);
    for (int& v : values)
        v = u(rng);
    return test::syntheticU8(size, size, m, [&](int i, int x, int y, int c) {
        return values[((size_t(i) * size + y) * size + x) * 3 + size_t(c)];
    });
}

} // namespace

TEST(PackedModel, AdaptiveRanksRelightAndRebuildAsTheFullDecode) {
    EncodeSettings s; // profile rd: adaptive ranks (k up to 32 here), the deblocking filter
    s.evaluate = false;
    auto r = encodeDataSet(test::smallSample(80, 8, 10), s);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    const Decoded d = decodeBoth(r->bundle, 2);
    ASSERT_TRUE(d.full.hasPlanes());
    EXPECT_FALSE(d.full.packed());
    ASSERT_TRUE(d.packed.packed());
    EXPECT_FALSE(d.packed.hasPlanes());
    EXPECT_TRUE(d.packed.eigenYcc.empty() && d.packed.eigenRgb.empty());
    // The tiles each block keeps only: fewer values than one set of full planes when ranks vary.
    size_t kept = 0;
    for (int b = 0; b < d.packed.layout.count(); ++b)
        kept += size_t(d.packed.rankOf(0, b));
    const int B = d.packed.layout.block;
    EXPECT_EQ(d.packed.packedYcc.size(), kept * size_t(B) * B * 3);
    EXPECT_LT(d.packed.packedYcc.size(), d.full.eigenYcc.size());
    EXPECT_TRUE(sameBits(d.packed.coeff, d.full.coeff));
    EXPECT_TRUE(sameBits(d.packed.meanRgb, d.full.meanRgb));

    expectSameFrames(d.full, d.packed);
    for (int i : {0, 17, d.full.count - 1}) {
        EXPECT_TRUE(sameBits(d.full.reconstruct(i).data, d.packed.reconstruct(i).data)) << i;
        EXPECT_TRUE(sameBits(d.full.reconstructCoded(i).data, d.packed.reconstructCoded(i).data));
    }
    Model expanded = d.packed;
    expanded.expandPlanes(2);
    EXPECT_TRUE(expanded.hasPlanes());
    EXPECT_TRUE(sameBits(expanded.eigenYcc, d.full.eigenYcc));
    EXPECT_TRUE(sameBits(expanded.eigenRgb, d.full.eigenRgb));
}

TEST(PackedModel, SampleBlocksAndFixedRanksToo) {
    EncodeSettings s;
    s.evaluate = false;
    auto noisy = encodeDataSet(noiseStack(48, 10), s);
    ASSERT_TRUE(noisy.isOk()) << noisy.status().message();
    auto chunks = readChunks(noisy->bundle.data(), noisy->bundle.size());
    ASSERT_TRUE(chunks.isOk());
    ASSERT_NE(test::chunkOf(*chunks, bundle::kTagMode), nullptr) << "no block kept its samples";
    const Decoded d = decodeBoth(noisy->bundle, 1);
    ASSERT_TRUE(d.packed.packed());
    expectSameFrames(d.full, d.packed);
    EXPECT_TRUE(sameBits(d.full.reconstruct(4).data, d.packed.reconstruct(4).data));

    EncodeSettings fixed;
    fixed.evaluate = false;
    fixed.rank = RankMode::Fixed;
    fixed.k = 6;
    auto r = encodeDataSet(test::smallSample(64, 6, 8), fixed);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    const Decoded f = decodeBoth(r->bundle, 2);
    ASSERT_TRUE(f.packed.packed());
    // Every block keeps every component: the packed tiles hold as many values as the planes.
    EXPECT_EQ(f.packed.packedYcc.size(), f.full.eigenYcc.size());
    expectSameFrames(f.full, f.packed);
}

// EncodeSettings::packedModel: the encoder's own decode keeps the packed tiles. The bundle is
// byte for byte the same, its INTP chunk included (the interpolation is chosen from the tiles
// as from the planes), and the model relights as the full one does; with sample blocks too.
TEST(PackedModel, AnEncoderWithAPackedModelWritesTheSameBundle) {
    for (const bool noisy : {false, true}) {
        const DataSet data = noisy ? noiseStack(48, 10) : test::smallSample(80, 8, 10);
        EncodeSettings s;
        s.evaluate = false;
        auto full = encodeDataSet(data, s);
        s.packedModel = true;
        auto packed = encodeDataSet(data, s);
        ASSERT_TRUE(full.isOk()) << full.status().message();
        ASSERT_TRUE(packed.isOk()) << packed.status().message();
        EXPECT_EQ(packed->bundle, full->bundle) << (noisy ? "noise" : "sample");
        auto chunks = readChunks(packed->bundle.data(), packed->bundle.size());
        ASSERT_TRUE(chunks.isOk());
        if (!noisy) { // a grid of 80 lights: a kernel interpolation was chosen and written
            EXPECT_NE(test::chunkOf(*chunks, bundle::kTagInterp), nullptr);
        }
        EXPECT_TRUE(packed->model.packed());
        EXPECT_FALSE(packed->model.hasPlanes());
        EXPECT_TRUE(full->model.hasPlanes());
        EXPECT_EQ(packed->model.interpolation.kind, full->model.interpolation.kind);
        expectSameFrames(full->model, packed->model);
    }
}

TEST(PackedModel, TheFloatSwitchAndANonFiniteTileStillRelight) {
    EncodeSettings s;
    s.evaluate = false;
    auto r = encodeDataSet(test::smallSample(48, 6, 8), s);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    Decoded d = decodeBoth(r->bundle, 1);
    const std::vector<Light> lights = someLights(2, 5);
    {
        // With the 16-bit copy switched off a packed model (no planes to read) still relights
        // from it, as the full model does with the switch on.
        const bool before = setRelightCompact(false);
        RelightEngine b(std::make_shared<const Model>(d.packed));
        ImageF fb;
        b.relight(lights, fb, 1);
        setRelightCompact(before);
        RelightEngine a(std::make_shared<const Model>(d.full));
        ImageF fa;
        a.relight(lights, fa, 1);
        EXPECT_TRUE(sameBits(fa.data, fb.data));
    }
    // A NaN in a tile: no 16-bit copy can hold it, so the engine relights from full planes of
    // its own, as the full model does from its floats.
    const int B = d.packed.layout.block;
    d.packed.packedYcc[size_t(B) * B + 5] = std::nanf(""); // component 0 of block 0, Cr
    Model full = d.packed;
    full.expandPlanes(1);
    full.packedAt.clear();
    full.packedYcc.clear();
    ASSERT_TRUE(full.hasPlanes());
    RelightEngine a(std::make_shared<const Model>(full));
    RelightEngine b(std::make_shared<const Model>(d.packed));
    ImageF fa, fb;
    a.relight(lights, fa, 1);
    b.relight(lights, fb, 1);
    ASSERT_FALSE(fb.data.empty()); // (without those planes the engine would read none)
    EXPECT_TRUE(sameBits(fa.data, fb.data));
}

TEST(PackedModel, PaperBundlesDecodeFullAndErrorsAreTheSame) {
    auto paper = encodeDataSet(test::smallSample(48, 6, 8), test::paperDefaults());
    ASSERT_TRUE(paper.isOk()) << paper.status().message();
    auto m = decodeBundle(paper->bundle, 1, ModelPlanes::Packed);
    ASSERT_TRUE(m.isOk()) << m.status().message();
    EXPECT_FALSE(m->packed());
    EXPECT_TRUE(m->hasPlanes());

    EncodeSettings s;
    s.evaluate = false;
    auto r = encodeDataSet(test::smallSample(48, 6, 8), s);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    std::vector<uint8_t> cut(r->bundle.begin(), r->bundle.begin() + r->bundle.size() * 2 / 3);
    auto a = decodeBundle(cut, 1);
    auto b = decodeBundle(cut, 1, ModelPlanes::Packed);
    ASSERT_FALSE(a.isOk());
    ASSERT_FALSE(b.isOk());
    EXPECT_EQ(a.status().message(), b.status().message());
    // A flipped byte deep in the eigenimage stream, its checksum patched: the stream decoder's
    // own error, the same either way.
    auto chunks = readChunks(r->bundle.data(), r->bundle.size());
    ASSERT_TRUE(chunks.isOk());
    for (Chunk& c : *chunks)
        if (c.tag == bundle::kTagEigen)
            c.payload[c.payload.size() / 2] ^= 0x5a;
    const std::vector<uint8_t> bad = writeChunks(*chunks);
    auto fa = decodeBundle(bad, 1);
    auto fb = decodeBundle(bad, 1, ModelPlanes::Packed);
    EXPECT_EQ(fa.isOk(), fb.isOk());
    if (!fa.isOk() && !fb.isOk())
        EXPECT_EQ(fa.status().message(), fb.status().message());
    else if (fa.isOk() && fb.isOk()) // the coder did not notice: the same values either way
        expectSameFrames(*fa, *fb);
}
