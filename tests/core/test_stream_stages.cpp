// The encoder's named stream stages (encode/paper_stages.h), the channel split written once
// (relume/stream_rates.h) and the stream-method seam of the bundle reader (META's method byte,
// bundle/stream_method.h).
#include "bundle/bundle_meta.h"
#include "bundle/stream_method.h"
#include "encode/paper_stages.h"
#include "encode/rate_split.h"
#include "relume/bench_sweeps.h"
#include "relume/bundle.h"
#include "relume/bundle_format.h"
#include "relume/encoder.h"
#include "relume/stream_rates.h"
#include "test_util.h"

#include <gtest/gtest.h>

namespace relume {
namespace {

TEST(StreamStages, ChannelSplitIsTwoToOneToOneAroundTheStreamRate) {
    EXPECT_DOUBLE_EQ(channelRate(3.0, 0), 4.5);
    EXPECT_DOUBLE_EQ(channelRate(3.0, 1), 2.25);
    EXPECT_DOUBLE_EQ(channelRate(3.0, 2), 2.25);
    EXPECT_DOUBLE_EQ((channelRate(2.0, 0) + channelRate(2.0, 1) + channelRate(2.0, 2)) / 3, 2.0);
    const std::vector<double> r = detail::planeRates(2.0, 6); // two components' Y, Cr, Cb
    ASSERT_EQ(r.size(), 6u);
    for (size_t i = 0; i < r.size(); ++i)
        EXPECT_DOUBLE_EQ(r[i], channelRate(2.0, int(i % 3))) << "plane " << i;
}

// The split by name is the split of the three streams in the order mean, eigenimages,
// coefficients.
TEST(StreamStages, SplitStreamRatesNamesTheThreeStreams) {
    const detail::StreamProbes p{{3.0, 9000, 40, 3.5, 10500, 25},
                                 {2.0, 50000, 300, 2.5, 60000, 150},
                                 {4.0, 20000, 90, 4.5, 22000, 70}};
    const double budget = 9000 + 50000 + 20000;
    const detail::BalancedStreamRates named = detail::splitStreamRates(p, budget, 0.25, 12);
    const detail::BalancedRates plain =
        detail::splitRates({p.mean, p.eigen, p.coeff}, budget, 0.25, 12);
    ASSERT_EQ(plain.rates.size(), 3u);
    EXPECT_EQ(named.rates.mean, plain.rates[0]);
    EXPECT_EQ(named.rates.eigen, plain.rates[1]);
    EXPECT_EQ(named.rates.coeff, plain.rates[2]);
    EXPECT_EQ(named.slope, plain.slope);
    EXPECT_GT(named.slope, 0);
    // The eigenimages buy the most error per bit here: they get more than their given rate.
    EXPECT_GT(named.rates.eigen, 2.0);
}

// The stage coders the bench calls are the encoder's: on an unquantised model (the encoder's own
// PCA, every block at full rank) they write the paper bundle's MEAN, EIGN and COEF chunks byte
// for byte.
TEST(StreamStages, StageCodersWriteTheEncodersChunks) {
    const DataSet d = test::smallSample(32, 4, 5);
    EncodeSettings s = test::paperDefaults();
    s.k = 3;
    s.rank = RankMode::Fixed;
    s.split = RateSplit::Manual;
    s.evaluate = false;
    auto enc = encodeDataSet(d, s);
    ASSERT_TRUE(enc) << enc.status().message();
    auto exact = unquantizedModel(d, s);
    ASSERT_TRUE(exact) << exact.status().message();
    const Model& m = *exact;
    for (uint8_t r : enc->model.rank)
        ASSERT_EQ(r, s.k) << "the test needs full ranks";
    auto chunks = readChunks(enc->bundle.data(), enc->bundle.size());
    ASSERT_TRUE(chunks);
    auto chunk = [&](uint32_t tag) {
        for (const Chunk& c : *chunks)
            if (c.tag == tag)
                return c.payload;
        return std::vector<uint8_t>();
    };
    const ProgressFn none;
    detail::SerialProgress rep(none);
    auto mean = detail::codePlanes(m.layout, m.meanYcc, 3, detail::wholePlanes(m.layout, 3),
                                   detail::planeRates(s.rates.mean, 3), false, 1, rep, "", 0, 0);
    ASSERT_TRUE(mean) << mean.status().message();
    EXPECT_EQ(detail::writeParts(mean->payloads), chunk(bundle::kTagMean));
    for (int c = 0; c < 3; ++c)
        EXPECT_DOUBLE_EQ(mean->stats[size_t(c)].rate, channelRate(s.rates.mean, c));
    const int planes = m.components() * 3;
    auto eigen =
        detail::codePlanes(m.layout, m.eigenYcc, planes, detail::wholePlanes(m.layout, planes),
                           detail::planeRates(s.rates.eigen, planes), false, 2, rep, "", 0, 0);
    ASSERT_TRUE(eigen) << eigen.status().message();
    EXPECT_EQ(detail::writeParts(eigen->payloads), chunk(bundle::kTagEigen));
    auto coeff = detail::codeCoefficients(m, enc->model.rank, m.coeff, s.rates.coeff, 2, false);
    ASSERT_TRUE(coeff) << coeff.status().message();
    EXPECT_EQ(coeff->payload, chunk(bundle::kTagCoeff));
}

// META's method byte is the seam: a method this build does not know is refused with a message
// that names it, whatever the rest of the bundle holds; the known ones decode.
TEST(StreamStages, UnknownStreamMethodIsRefusedByName) {
    const DataSet d = test::smallSample(32, 4, 5);
    EncodeSettings s; // profile rd: META revision 2 carries the method byte
    s.evaluate = false;
    auto enc = encodeDataSet(d, s);
    ASSERT_TRUE(enc) << enc.status().message();
    auto chunks = readChunks(enc->bundle.data(), enc->bundle.size());
    ASSERT_TRUE(chunks);
    Chunk* meta = nullptr;
    for (Chunk& c : *chunks)
        if (c.tag == bundle::kTagMeta)
            meta = &c;
    ASSERT_NE(meta, nullptr);
    // revision u32, 5 x u32 sizes, 5 x u8 modes, 3 x f64 rates, then the method.
    const size_t at = 4 + 5 * 4 + 5 + 3 * 8;
    ASSERT_GT(meta->payload.size(), at);
    const uint8_t known = meta->payload[at];
    EXPECT_GE(known, 1);
    EXPECT_LE(known, detail::kMaxStreamMethod);
    meta->payload[at] = uint8_t(detail::kMaxStreamMethod + 1);
    auto bad = decodeBundle(writeChunks(*chunks));
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.status().code(), ErrorCode::FormatError);
    EXPECT_NE(bad.status().message().find("unknown coding method 12 (this build reads 0 to 11)"),
              std::string::npos)
        << bad.status().message();
    meta->payload[at] = known;
    auto good = decodeBundle(writeChunks(*chunks));
    ASSERT_TRUE(good) << good.status().message();
    EXPECT_EQ(good->meanYcc, enc->model.meanYcc);
}

} // namespace
} // namespace relume
