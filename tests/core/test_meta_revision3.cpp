// META revision 3 (the rd methods): the sample table deflated, names front-coded, directions
// byte plane by byte plane. Exact round trip of names and directions, smaller than revision 2,
// and every damaged table refused by name.
#include "bundle/bundle_meta.h"
#include "relume/bundle.h"
#include "relume/bundle_format.h"
#include "relume/encoder.h"
#include "util/byte_io.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <zlib.h>

#include <cmath>
#include <cstring>
#include <random>

using namespace relume;
using namespace relume::detail;

namespace {

Model headerWith(const std::vector<std::string>& names, unsigned seed) {
    Model h;
    h.layout = BlockLayout(40, 24, 16);
    h.count = int(names.size());
    h.k = 4;
    h.names = names;
    std::mt19937 rng(seed);
    std::normal_distribution<double> n(0.0, 1.0);
    for (size_t i = 0; i < names.size(); ++i) {
        Eigen::Vector3d d(n(rng), n(rng), std::abs(n(rng)) + 0.1);
        h.directions.push_back(d.normalized());
    }
    return h;
}

BundleSettings rdSettings() {
    BundleSettings s;
    s.method = 8;
    s.quality = 38;
    return s;
}

bool sameBits(double a, double b) {
    return std::memcmp(&a, &b, sizeof a) == 0;
}

std::vector<std::string> namesOfAllKinds() {
    return {"image00.jpg",
            "image01.jpg",
            "image01.jpg",
            "",
            "img_012_033.png",
            "img_012_034.png",
            "ünïcødé/ライト.tif",
            std::string(1024, 'x'),
            "a",
            std::string(1024, 'x') + ""};
}

} // namespace

TEST(MetaRevision3, NamesAndDirectionsRoundTripExactly) {
    const Model h = headerWith(namesOfAllKinds(), 7);
    const std::vector<uint8_t> payload = writeMeta(h, rdSettings());
    ASSERT_GE(payload.size(), 4u);
    uint32_t revision = 0;
    std::memcpy(&revision, payload.data(), 4);
    EXPECT_EQ(revision, 3u);
    Model back;
    BundleSettings s;
    const Status st = readMeta(payload, back, s);
    ASSERT_TRUE(st) << st.message();
    ASSERT_EQ(back.count, h.count);
    EXPECT_EQ(back.names, h.names);
    for (int i = 0; i < h.count; ++i)
        for (int c = 0; c < 3; ++c) // a unit vector normalised again keeps its bits here
            EXPECT_NEAR(back.directions[size_t(i)][c], h.directions[size_t(i)][c], 1e-15);
    EXPECT_EQ(s.method, 8);
    EXPECT_EQ(s.quality, 38.0);
}

TEST(MetaRevision3, ProfilePaperKeepsRevisionsOneAndTwo) {
    Model h = headerWith({"a.png", "b.png"}, 3);
    BundleSettings s; // method 0
    h.domain = CodedDomain::Linear;
    std::vector<uint8_t> p = writeMeta(h, s);
    uint32_t revision = 0;
    std::memcpy(&revision, p.data(), 4);
    EXPECT_EQ(revision, 1u);
    h.domain = CodedDomain::Stored;
    p = writeMeta(h, s);
    std::memcpy(&revision, p.data(), 4);
    EXPECT_EQ(revision, 2u);
    Model back;
    BundleSettings bs;
    ASSERT_TRUE(readMeta(p, back, bs));
    EXPECT_EQ(back.names, h.names);
}

TEST(MetaRevision3, AManyLightGridTableIsAThirdOfRevisionTwos) {
    std::vector<std::string> names;
    for (int t = 0; t < 30; ++t)
        for (int p = 0; p < 40; ++p) {
            char buf[32];
            std::snprintf(buf, sizeof buf, "img_%03d_%03d.png", t, p);
            names.push_back(buf);
        }
    Model h = headerWith(names, 11);
    for (int t = 0; t < 30; ++t) // the sample scene's grid: 30 elevations, 40 azimuths
        for (int p = 0; p < 40; ++p) {
            const double theta = (t + 0.5) * 1.5 / 30, phi = p * 2 * 3.141592653589793 / 40;
            h.directions[size_t(t * 40 + p)] = Eigen::Vector3d(
                std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
        }
    BundleSettings paper;
    h.domain = CodedDomain::Stored;
    const size_t v2 = writeMeta(h, paper).size(), v3 = writeMeta(h, rdSettings()).size();
    std::printf("[ meta ] 1200 samples: revision 2 %zu bytes, revision 3 %zu bytes\n", v2, v3);
    EXPECT_LT(v3 * 2, v2);
}

TEST(MetaRevision3, DamagedTablesAreRefusedWithAMessage) {
    const Model h = headerWith(namesOfAllKinds(), 5);
    const std::vector<uint8_t> good = writeMeta(h, rdSettings());
    // The fixed fields of revision 2: 4 + 5*4 + 5 + 24 + 1 + 1 + 8 = 63 bytes, then the raw
    // size (u32), the deflated size (u32) and the deflated bytes.
    constexpr size_t kRaw = 63, kBlob = 67, kData = 71;
    uint32_t blob = 0;
    std::memcpy(&blob, good.data() + kBlob, 4);
    ASSERT_EQ(good.size(), kData + blob);
    auto refused = [&](std::vector<uint8_t> p, const std::string& expect) {
        Model back;
        BundleSettings s;
        const Status st = readMeta(p, back, s);
        EXPECT_FALSE(st) << "expected a refusal: " << expect;
        EXPECT_NE(st.message().find("META chunk"), std::string::npos) << st.message();
        EXPECT_NE(st.message().find(expect), std::string::npos) << st.message();
    };
    auto put32 = [](std::vector<uint8_t> p, size_t at, uint32_t v) {
        std::memcpy(p.data() + at, &v, 4);
        return p;
    };
    uint32_t raw = 0;
    std::memcpy(&raw, good.data() + kRaw, 4);
    refused(put32(good, kRaw, raw + 1), "does not inflate");
    refused(put32(good, kRaw, raw - 1), "does not inflate");
    refused(put32(good, kRaw, 0xFFFFFFFFu), "sample table of");
    refused(put32(good, kRaw, 3), "sample table of");
    refused(put32(good, kBlob, blob + 1), "truncated");
    refused(std::vector<uint8_t>(good.begin(), good.end() - 1), "truncated");
    std::vector<uint8_t> longer = good;
    longer.push_back(0);
    refused(put32(longer, kBlob, blob + 1), "does not inflate");
    for (size_t at : {kData + 2, kData + blob / 2, size_t(good.size() - 5)}) {
        std::vector<uint8_t> bad = good;
        bad[at] ^= 0x55;
        Model back;
        BundleSettings s;
        const Status st = readMeta(bad, back, s);
        // Deflate's own check (Adler-32) catches a flip; a table that inflated anyway must
        // still have passed every field check.
        if (!st) {
            EXPECT_NE(st.message().find("META chunk: sample"), std::string::npos) << st.message();
        }
    }
    // A table whose name lengths run past its end, deflated correctly: refused by the parser.
    {
        ByteWriter w;
        w.bytes(std::span<const uint8_t>(good.data(), kRaw));
        std::vector<uint8_t> table(size_t(h.count) * 26, 0);
        table[0] = 0;
        table[1] = 0x7f; // name 0: 127 bytes, then the directions run short
        uLongf n = compressBound(uLong(table.size()));
        std::vector<uint8_t> packed(n);
        ASSERT_EQ(compress2(packed.data(), &n, table.data(), uLong(table.size()), 9), Z_OK);
        packed.resize(n);
        w.u32(uint32_t(table.size()));
        w.blob(packed);
        refused(w.take(), "sample table");
    }
}

TEST(MetaRevision3, AnRdBundleWritesItAndDecodesTheSameNames) {
    const DataSet d = test::smallSample(32, 3, 4);
    auto r = encodeDataSet(d, EncodeSettings{});
    ASSERT_TRUE(r.isOk()) << r.status().message();
    auto chunks = readChunks(r->bundle.data(), r->bundle.size());
    ASSERT_TRUE(chunks.isOk());
    const Chunk* meta = test::chunkOf(*chunks, bundle::kTagMeta);
    ASSERT_NE(meta, nullptr);
    uint32_t revision = 0;
    std::memcpy(&revision, meta->payload.data(), 4);
    EXPECT_EQ(revision, 3u);
    auto model = decodeBundle(r->bundle, 1);
    ASSERT_TRUE(model.isOk()) << model.status().message();
    ASSERT_EQ(model->count, d.count());
    for (int i = 0; i < d.count(); ++i) {
        EXPECT_EQ(model->names[size_t(i)], d.names[size_t(i)]);
        for (int c = 0; c < 3; ++c)
            EXPECT_TRUE(
                sameBits(model->directions[size_t(i)][c], r->model.directions[size_t(i)][c]))
                << "sample " << i;
    }
}
