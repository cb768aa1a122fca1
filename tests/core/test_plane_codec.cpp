#include "codec/plane_codec.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

using namespace relume;

namespace {

std::vector<float> smoothPlane(int w, int h, float offset = 0) {
    std::vector<float> p(size_t(w) * size_t(h));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double u = double(x) / w, v = double(y) / h;
            p[size_t(y) * size_t(w) + size_t(x)] =
                float(offset + 0.5 * std::sin(6.1 * u + 1.3) * std::cos(4.3 * v) +
                      0.3 * std::cos(9.7 * u * v + 2 * v) + 0.1 * std::sin(23 * u - 17 * v));
        }
    return p;
}

std::vector<float> noisyPlane(int w, int h, unsigned seed = 7) {
    std::vector<float> p = smoothPlane(w, h);
    std::mt19937 rng(seed);
    std::normal_distribution<float> g(0, 0.2f);
    for (float& v : p)
        v += g(rng);
    return p;
}

double psnr(const std::vector<float>& a, const std::vector<float>& b) {
    double err = 0, peak = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        err += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
        peak = std::max(peak, double(std::abs(a[i])));
    }
    err /= double(a.size());
    return err == 0 ? 1e9 : 10 * std::log10(peak * peak / err);
}

struct Coded {
    std::vector<uint8_t> bytes;
    std::vector<float> recon;
    PlaneStats stats;
    std::vector<double> bits;
};

Coded encode(const std::vector<float>& p, int w, int h, double rate) {
    Coded c;
    ByteWriter out;
    const Status s = encodePlane(p.data(), w, h, rate, out, &c.recon, &c.stats, &c.bits);
    EXPECT_TRUE(s.isOk()) << s.message();
    c.bytes = out.take();
    return c;
}

std::vector<float> decode(const std::vector<uint8_t>& bytes, int w, int h) {
    ByteReader in(bytes.data(), bytes.size());
    std::vector<float> out(size_t(w) * size_t(h), -1.0f);
    const Status s = decodePlane(in, w, h, out.data());
    EXPECT_TRUE(s.isOk()) << s.message();
    EXPECT_EQ(in.remaining(), 0u);
    return out;
}

void expectBitExact(const std::vector<float>& a, const std::vector<float>& b) {
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0);
}

} // namespace

TEST(PlaneCodec, PsnrRisesWithRate) {
    const int w = 128, h = 96;
    for (const std::vector<float>& plane : {smoothPlane(w, h), noisyPlane(w, h)}) {
        double previousPsnr = 0;
        size_t previousBytes = 0;
        for (double rate : {0.5, 1.0, 2.0, 3.0, 4.0, 6.0}) {
            const Coded c = encode(plane, w, h, rate);
            const std::vector<float> decoded = decode(c.bytes, w, h);
            expectBitExact(c.recon, decoded);
            const double q = psnr(plane, decoded);
            EXPECT_GT(q, previousPsnr) << "rate " << rate;
            // Below 1 bit every source still gets 2 levels, so 0.5 and 1 differ little; far
            // above any useful quality the stored codebook's precision caps the PSNR (~75 dB).
            if (rate >= 2 && previousPsnr < 60) {
                EXPECT_GT(q, previousPsnr + 1.0) << "rate " << rate;
            }
            EXPECT_GT(c.bytes.size(), previousBytes) << "rate " << rate;
            previousPsnr = q;
            previousBytes = c.bytes.size();
        }
    }
}

TEST(PlaneCodec, SmoothPlaneAtThreeBitsIsAbove35dB) {
    const int w = 256, h = 256;
    const std::vector<float> plane = smoothPlane(w, h, 0.2f);
    const Coded c = encode(plane, w, h, 3.0);
    const std::vector<float> decoded = decode(c.bytes, w, h);
    expectBitExact(c.recon, decoded);
    EXPECT_GT(psnr(plane, decoded), 35.0);
}

TEST(PlaneCodec, NoisyPlaneSpendsAboutTheRateAskedFor) {
    const int w = 256, h = 256;
    const std::vector<float> plane = noisyPlane(w, h);
    for (double rate : {2.0, 3.0, 4.0}) {
        const Coded c = encode(plane, w, h, rate);
        const double bpp = 8.0 * double(c.bytes.size()) / (w * h);
        EXPECT_GT(bpp, 0.8 * rate) << rate;
        EXPECT_LT(bpp, 1.1 * rate) << rate;
    }
}

TEST(PlaneCodec, StatsDescribeThePayload) {
    const int w = 256, h = 256;
    const std::vector<float> plane = noisyPlane(w, h);
    ByteWriter out;
    out.u32(0xABCD); // planes are appended after whatever precedes them
    PlaneStats stats;
    std::vector<float> recon;
    std::vector<double> bits;
    ASSERT_TRUE(encodePlane(plane.data(), w, h, 3.0, out, &recon, &stats, &bits).isOk());
    EXPECT_EQ(stats.bytes, out.size() - 4);
    EXPECT_EQ(stats.rate, 3.0);
    EXPECT_GT(stats.sourcesSent, 0);
    EXPECT_LE(stats.sourcesSent, 64);
    double err = 0, energy = 0;
    for (size_t i = 0; i < plane.size(); ++i) {
        err += (double(plane[i]) - recon[i]) * (double(plane[i]) - recon[i]);
        energy += double(plane[i]) * plane[i];
    }
    EXPECT_NEAR(stats.mse, err / double(plane.size()), 1e-12);
    EXPECT_NEAR(stats.variance, energy / double(plane.size()), 1e-9);
    // The per-block estimate adds up to the coded index stream (the codebooks are extra).
    ASSERT_EQ(bits.size(), size_t(w / 8 * h / 8));
    double total = 0;
    for (double b : bits) {
        EXPECT_GE(b, 0.0);
        total += b;
    }
    EXPECT_LT(total, 8.0 * double(stats.bytes));
    EXPECT_GT(total, 0.85 * 8.0 * double(stats.bytes));
}

TEST(PlaneCodec, ZeroAndConstantPlanes) {
    const int w = 32, h = 24;
    const std::vector<float> zeros(size_t(w * h), 0.0f);
    Coded c = encode(zeros, w, h, 3.0);
    EXPECT_LE(c.bytes.size(), 64 * 2 + 4u); // 64 empty codebook headers, an empty stream
    EXPECT_EQ(c.stats.sourcesSent, 0);
    for (float v : decode(c.bytes, w, h))
        ASSERT_EQ(v, 0.0f);

    const std::vector<float> constant(size_t(w * h), 0.625f);
    c = encode(constant, w, h, 3.0);
    EXPECT_LE(c.bytes.size(), 64 * 2 + 4 + 4u); // only the DC is kept, as a constant
    EXPECT_EQ(c.stats.sourcesSent, 0);
    const std::vector<float> decoded = decode(c.bytes, w, h);
    expectBitExact(c.recon, decoded);
    for (float v : decoded)
        ASSERT_NEAR(v, 0.625f, 1e-6f);
}

TEST(PlaneCodec, RateZeroSendsNothing) {
    const int w = 32, h = 32;
    const std::vector<float> plane = smoothPlane(w, h, 1.0f);
    const Coded c = encode(plane, w, h, 0.0);
    for (float v : decode(c.bytes, w, h))
        ASSERT_EQ(v, 0.0f);
    EXPECT_EQ(c.stats.sourcesSent, 0);
}

TEST(PlaneCodec, SequentialPlanesInOneBuffer) {
    const int w = 48, h = 40;
    const std::vector<float> a = smoothPlane(w, h), b = noisyPlane(w, h);
    ByteWriter out;
    std::vector<float> ra, rb;
    ASSERT_TRUE(encodePlane(a.data(), w, h, 2.5, out, &ra, nullptr).isOk());
    ASSERT_TRUE(encodePlane(b.data(), w, h, 1.5, out, &rb, nullptr).isOk());
    const std::vector<uint8_t> bytes = out.take();
    ByteReader in(bytes.data(), bytes.size());
    std::vector<float> da(a.size()), db(b.size());
    ASSERT_TRUE(decodePlane(in, w, h, da.data()).isOk());
    ASSERT_TRUE(decodePlane(in, w, h, db.data()).isOk());
    EXPECT_EQ(in.remaining(), 0u);
    expectBitExact(ra, da);
    expectBitExact(rb, db);
}

TEST(PlaneCodec, HighRateIsNearlyLossless) {
    const int w = 64, h = 64;
    const std::vector<float> plane = noisyPlane(w, h, 3);
    const Coded c = encode(plane, w, h, 12.0);
    const std::vector<float> decoded = decode(c.bytes, w, h);
    expectBitExact(c.recon, decoded);
    EXPECT_GT(psnr(plane, decoded), 60.0);
}

TEST(PlaneCodec, RejectsBadArguments) {
    std::vector<float> plane(64 * 64, 0.0f);
    ByteWriter out;
    EXPECT_EQ(encodePlane(plane.data(), 60, 64, 3, out, nullptr, nullptr).code(),
              ErrorCode::InvalidArgument);
    EXPECT_EQ(encodePlane(plane.data(), 0, 64, 3, out, nullptr, nullptr).code(),
              ErrorCode::InvalidArgument);
    EXPECT_EQ(encodePlane(plane.data(), 64, 64, std::nan(""), out, nullptr, nullptr).code(),
              ErrorCode::InvalidArgument);
    plane[77] = 1e35f; // its DCT could overflow the decoder's bound
    EXPECT_EQ(encodePlane(plane.data(), 64, 64, 3, out, nullptr, nullptr).code(),
              ErrorCode::InvalidArgument);
    plane[77] = std::nanf("");
    const Status s = encodePlane(plane.data(), 64, 64, 3, out, nullptr, nullptr);
    EXPECT_EQ(s.code(), ErrorCode::InvalidArgument);
    EXPECT_NE(s.message().find("NaN"), std::string::npos);
    EXPECT_EQ(out.size(), 0u);
    ByteReader in(nullptr, 0);
    EXPECT_EQ(decodePlane(in, 8, 12, plane.data()).code(), ErrorCode::InvalidArgument);
}

TEST(PlaneCodec, TruncatedPayloadIsRejected) {
    const int w = 64, h = 64;
    const Coded c = encode(noisyPlane(w, h), w, h, 3.0);
    std::vector<float> out(size_t(w * h));
    for (size_t cut = 0; cut < c.bytes.size(); cut += std::max<size_t>(1, c.bytes.size() / 97)) {
        ByteReader in(c.bytes.data(), cut);
        const Status s = decodePlane(in, w, h, out.data());
        ASSERT_FALSE(s.isOk()) << "cut at " << cut;
        EXPECT_EQ(s.code(), ErrorCode::FormatError);
        EXPECT_NE(s.message().find("plane"), std::string::npos);
    }
}

TEST(PlaneCodec, CorruptPayloadNeverCrashes) {
    const int w = 64, h = 64;
    const Coded c = encode(noisyPlane(w, h), w, h, 3.0);
    std::mt19937 rng(11);
    std::uniform_int_distribution<size_t> pos(0, c.bytes.size() - 1);
    std::uniform_int_distribution<int> bit(0, 7), byte(0, 255);
    int rejected = 0;
    for (int trial = 0; trial < 400; ++trial) {
        std::vector<uint8_t> bad = c.bytes;
        if (trial < 300) {
            bad[pos(rng)] ^= uint8_t(1 << bit(rng));
        } else {
            for (uint8_t& b : bad)
                b = uint8_t(byte(rng));
        }
        std::vector<float> out(size_t(w * h));
        ByteReader in(bad.data(), bad.size());
        const Status s = decodePlane(in, w, h, out.data());
        if (!s.isOk()) {
            ++rejected;
            EXPECT_EQ(s.code(), ErrorCode::FormatError);
            continue;
        }
        for (float v : out)
            ASSERT_TRUE(std::isfinite(v));
    }
    EXPECT_GT(rejected, 0);
}

TEST(PlaneCodec, EveryHeaderBitFlipDecodesFiniteOrFails) {
    const int w = 32, h = 32;
    const Coded c = encode(noisyPlane(w, h), w, h, 4.0);
    std::vector<float> out(size_t(w * h));
    for (size_t i = 0; i < std::min<size_t>(c.bytes.size(), 64 * 7 + 16); ++i)
        for (int bit = 0; bit < 8; ++bit) {
            std::vector<uint8_t> bad = c.bytes;
            bad[i] ^= uint8_t(1 << bit);
            ByteReader in(bad.data(), bad.size());
            if (!decodePlane(in, w, h, out.data()).isOk())
                continue;
            for (float v : out)
                ASSERT_TRUE(std::isfinite(v)) << "byte " << i << " bit " << bit;
        }
}

TEST(PlaneCodec, HugeLevelsAreRejected) {
    // A constant level of 1e35 is finite, but 64 of them through the inverse DCT might not be.
    ByteWriter out;
    out.u16(1);
    out.f32(1e35f);
    for (int mu = 1; mu < 64; ++mu)
        out.u16(0);
    out.u32(0);
    const std::vector<uint8_t> bytes = out.take();
    ByteReader in(bytes.data(), bytes.size());
    std::vector<float> plane(64);
    const Status s = decodePlane(in, 8, 8, plane.data());
    EXPECT_EQ(s.code(), ErrorCode::FormatError);
    EXPECT_NE(s.message().find("source 0"), std::string::npos) << s.message();
}

TEST(PlaneCodec, OversizedLevelCountIsRejected) {
    ByteWriter out;
    out.u16(5000);
    const std::vector<uint8_t> bytes = out.take();
    ByteReader in(bytes.data(), bytes.size());
    std::vector<float> plane(64);
    const Status s = decodePlane(in, 8, 8, plane.data());
    EXPECT_EQ(s.code(), ErrorCode::FormatError);
    EXPECT_NE(s.message().find("5000 levels"), std::string::npos) << s.message();
}

TEST(PlaneCodec, BlocksDecodeToTheirOffsetsExactlyAsThePlane) {
    const int w = 40, h = 24; // 5 x 3 blocks
    const std::vector<float> p = noisyPlane(w, h, 11);
    const Coded c = encode(p, w, h, 3.0);
    std::vector<float> full(size_t(w) * h);
    {
        ByteReader in(c.bytes.data(), c.bytes.size());
        ASSERT_TRUE(decodePlane(in, w, h, full.data()).isOk());
    }
    // Scatter every block into a wider plane, in reverse order, dropping blocks 4 and 7.
    const int bw = w / 8, blocks = bw * (h / 8), stride = 64;
    std::vector<ptrdiff_t> offsets(static_cast<size_t>(blocks));
    for (int b = 0; b < blocks; ++b) {
        const int to = blocks - 1 - b;
        offsets[size_t(b)] =
            b == 4 || b == 7 ? -1 : ptrdiff_t((to / 8) * 8 * stride + (to % 8) * 8);
    }
    std::vector<float> wide(size_t(stride) * 16, -7.0f);
    ByteReader in(c.bytes.data(), c.bytes.size());
    ASSERT_TRUE(decodePlaneBlocks(in, w, h, offsets, size_t(stride), wide.data()).isOk());
    EXPECT_EQ(in.remaining(), 0u);
    for (int b = 0; b < blocks; ++b)
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 8; ++x) {
                const float want = full[size_t((b / bw) * 8 + y) * w + size_t((b % bw) * 8 + x)];
                if (offsets[size_t(b)] < 0)
                    continue;
                const float got = wide[size_t(offsets[size_t(b)]) + size_t(y) * stride + size_t(x)];
                ASSERT_EQ(std::memcmp(&got, &want, sizeof got), 0) << b << " " << x << "," << y;
            }
    // Nothing but the placed blocks was written.
    size_t untouched = 0;
    for (float v : wide)
        untouched += v == -7.0f;
    EXPECT_EQ(untouched, wide.size() - size_t(blocks - 2) * 64);
    // The reconstruction the encoder reports is the decoder's, bit for bit.
    EXPECT_EQ(std::memcmp(full.data(), c.recon.data(), full.size() * sizeof(float)), 0);
}
