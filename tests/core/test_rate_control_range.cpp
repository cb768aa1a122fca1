// Rate control under the paper profile moves the three rates within 0.25..12 bits. A rate given
// outside that range is clamped by every trial; the result says so (it was silent).
#include "relume/rate_control.h"

#include "test_util.h"

#include <gtest/gtest.h>

using namespace relume;

TEST(RateControlRange, RatesOutsideTheSearchRangeAreStated) {
    DataSet d = test::smallSample(32, 4, 5);
    EncoderSession session(d);
    EncodeSettings s = test::paperDefaults();
    s.rank = RankMode::Fixed;
    s.k = 4;
    s.rates.eigen = 0;   // under 0.25
    s.rates.coeff = 12;  // at the top: fine
    s.rates.mean = 14.5; // over 12
    auto r = encodeToTarget(session, s, {RateTarget::Kind::Size, 6000});
    ASSERT_TRUE(r.isOk()) << r.status().message();
    ASSERT_EQ(r->warnings.size(), 2u);
    EXPECT_NE(r->warnings[0].find("R_B 0.00 bits"), std::string::npos) << r->warnings[0];
    EXPECT_NE(r->warnings[0].find("starting from 0.25"), std::string::npos) << r->warnings[0];
    EXPECT_NE(r->warnings[1].find("the mean rate 14.50 bits"), std::string::npos) << r->warnings[1];
    EXPECT_NE(r->warnings[1].find("starting from 12.00"), std::string::npos) << r->warnings[1];
    // Every trial's rates lie in the range, whatever was given.
    EXPECT_GE(r->settings.rates.eigen, kMinShiftedRate);
    EXPECT_LE(r->settings.rates.mean, kMaxShiftedRate);
}

TEST(RateControlRange, RatesInsideTheRangeGiveNoWarning) {
    DataSet d = test::smallSample(32, 4, 5);
    EncoderSession session(d);
    EncodeSettings s = test::paperDefaults();
    s.rank = RankMode::Fixed;
    s.k = 4;
    auto r = encodeToTarget(session, s, {RateTarget::Kind::Size, 4000});
    ASSERT_TRUE(r.isOk()) << r.status().message();
    EXPECT_TRUE(r->warnings.empty()) << r->warnings.front();
}
