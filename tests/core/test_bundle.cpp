// The bundle container: framing, checksums, and rejection of damaged files.
#include "relume/bundle.h"
#include "relume/bundle_format.h"
#include "relume/encoder.h"
#include "util/byte_io.h"

#include "test_util.h"

#include <gtest/gtest.h>

#include <cstring>

using namespace relume;

namespace {

std::vector<uint8_t> smallBundle() {
    static std::vector<uint8_t> bytes = [] {
        DataSet d = test::smallSample(32, 3, 4);
        EncodeSettings s;
        s.k = 4;
        s.sampleBlocks = false; // k stays 4 (sample blocks would keep all 12 samples)
        s.evaluate = false;
        auto r = encodeDataSet(d, s);
        EXPECT_TRUE(r.isOk()) << r.status().message();
        return r->bundle;
    }();
    return bytes;
}

} // namespace

TEST(Bundle, ChunksRoundTrip) {
    std::vector<Chunk> chunks = {{bundle::kTagMeta, {1, 2, 3}},
                                 {bundle::kTagMean, {}},
                                 {bundle::kTagCoeff, std::vector<uint8_t>(1000, 7)}};
    auto bytes = writeChunks(chunks);
    auto back = readChunks(bytes.data(), bytes.size());
    ASSERT_TRUE(back.isOk()) << back.status().message();
    ASSERT_EQ(back->size(), 3u);
    EXPECT_EQ((*back)[0].payload, chunks[0].payload);
    EXPECT_EQ((*back)[2].payload, chunks[2].payload);
    EXPECT_EQ((*back)[1].tag, bundle::kTagMean);
}

TEST(Bundle, Crc32KnownValue) {
    const char* s = "123456789";
    EXPECT_EQ(crc32(reinterpret_cast<const uint8_t*>(s), 9), 0xCBF43926u);
}

TEST(Bundle, RejectsBadMagicVersionAndChecksum) {
    auto good = smallBundle();
    ASSERT_TRUE(decodeBundle(good).isOk());

    auto bad = good;
    bad[0] = 'X';
    auto r = decodeBundle(bad);
    ASSERT_FALSE(r.isOk());
    EXPECT_NE(r.status().message().find("bad magic"), std::string::npos);

    bad = good;
    bad[8] = 99; // version, and the header checksum is fixed up so the version is what fails
    const uint32_t crc = crc32(bad.data(), 16);
    std::memcpy(bad.data() + 16, &crc, 4);
    r = decodeBundle(bad);
    ASSERT_FALSE(r.isOk());
    EXPECT_NE(r.status().message().find("unsupported bundle version 99"), std::string::npos);

    bad = good;
    bad[bad.size() / 2] ^= 0x10;
    r = decodeBundle(bad);
    ASSERT_FALSE(r.isOk());
    EXPECT_NE(r.status().message().find("checksum mismatch"), std::string::npos);

    bad = good;
    bad.push_back(0);
    r = decodeBundle(bad);
    ASSERT_FALSE(r.isOk());
    EXPECT_NE(r.status().message().find("after the last chunk"), std::string::npos);
}

TEST(Bundle, EveryTruncationIsRejected) {
    auto good = smallBundle();
    for (size_t n = 0; n < good.size(); n += std::max<size_t>(1, good.size() / 997)) {
        std::vector<uint8_t> cut(good.begin(), good.begin() + long(n));
        auto r = decodeBundle(cut);
        ASSERT_FALSE(r.isOk()) << "truncated at " << n;
        EXPECT_EQ(r.status().code(), ErrorCode::FormatError);
    }
}

TEST(Bundle, AbsurdSizeInChunkHeaderIsRejectedWithoutAllocating) {
    auto good = smallBundle();
    auto bad = good;
    const uint64_t huge = uint64_t(1) << 40;
    std::memcpy(bad.data() + bundle::kHeaderSize + 4, &huge, 8);
    auto r = decodeBundle(bad);
    ASSERT_FALSE(r.isOk());
    EXPECT_NE(r.status().message().find("truncated"), std::string::npos);
}

TEST(Bundle, InfoReadsHeaderOnly) {
    auto info = readBundleInfo(smallBundle());
    ASSERT_TRUE(info.isOk()) << info.status().message();
    EXPECT_EQ(info->header.count, 12);
    EXPECT_EQ(info->header.k, 4);
    EXPECT_EQ(info->header.layout.width, 32);
    EXPECT_TRUE(info->header.grid.isGrid);
    // META RANK MEAN EIGN COEF, and INTP when the encoder chose the kernel interpolation.
    const bool kernel = info->header.interpolation.kind == InterpolationParams::Kind::Kernel;
    EXPECT_EQ(info->chunkBytes.size(), kernel ? 6u : 5u);
}
