// The rd encoder's trial passes code without a stream (estimateRdPlane): the bits and the
// reconstruction must be those of the coding that writes one, bit for bit, or the ranks and the
// block modes (and so the bundle) would change.
#include "codec/rd_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace relume;
using namespace relume::detail;

namespace {

// Texture with edges, noise and large values (escapes past the 15 direct magnitudes).
std::vector<float> testPlane(int w, int h, uint32_t seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> noise(0.0f, 0.05f);
    std::vector<float> p(size_t(w) * h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            p[size_t(y) * w + x] = 0.5f + 0.4f * std::sin(x * 0.37f) * std::cos(y * 0.23f) +
                                   ((x / 8 + y / 8) % 3 == 0 ? 3.0f : 0.0f) + noise(rng);
    return p;
}

} // namespace

TEST(RdEstimate, BitsAndReconstructionAreThoseOfTheCodedStream) {
    const int w = 64, h = 48;
    const std::vector<float> plane = testPlane(w, h, 3);
    for (bool rdoq : {false, true})
        for (float step : {0.3f, 0.05f, 0.004f}) {
            RdQuantiser q;
            q.rdoq = rdoq;
            std::vector<float> steps(size_t(w / 8) * (h / 8), step);
            steps[5] = 0;           // not coded
            steps[9] = 4.0f * step; // a coarser block
            ByteWriter out;
            std::vector<float> recon, recon2;
            std::vector<double> bits, bits2;
            ASSERT_TRUE(encodeRdPlane(plane.data(), w, h, steps, 2, q, out, &recon, &bits));
            ASSERT_TRUE(estimateRdPlane(plane.data(), w, h, steps, 2, q, &recon2, &bits2));
            EXPECT_GT(out.buffer().size(), 0u);
            ASSERT_EQ(bits.size(), bits2.size());
            for (size_t b = 0; b < bits.size(); ++b)
                ASSERT_EQ(bits[b], bits2[b]) << "block " << b << ", step " << step;
            EXPECT_EQ(bits[5], 0.0);
            ASSERT_EQ(recon, recon2) << "step " << step;
        }
}

TEST(RdEstimate, RejectsANonFiniteValueLikeTheCoder) {
    const int w = 16, h = 16;
    std::vector<float> plane = testPlane(w, h, 4);
    plane[size_t(9) * w + 3] = std::nanf("");
    const std::vector<float> steps(4, 0.1f);
    ByteWriter out;
    const Status coded =
        encodeRdPlane(plane.data(), w, h, steps, 0, RdQuantiser{}, out, nullptr, nullptr);
    const Status estimated =
        estimateRdPlane(plane.data(), w, h, steps, 0, RdQuantiser{}, nullptr, nullptr);
    EXPECT_FALSE(coded);
    EXPECT_FALSE(estimated);
    EXPECT_EQ(estimated.message(), coded.message());
    EXPECT_NE(estimated.message().find("NaN"), std::string::npos) << estimated.message();
}
