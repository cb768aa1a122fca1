#include "codec/coefficient_codec.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <random>
#include <tuple>

using namespace relume;

namespace {

struct Table {
    int samples, sources, blocks;
    std::vector<float> values;
    float& at(int s, int j, int b) {
        return values[(size_t(s) * sources + size_t(j)) * blocks + size_t(b)];
    }
};

// Coefficients like a block PCA's: Laplacian-like across blocks, falling scale with the order,
// varying smoothly along the samples of a light grid (rows of `row` samples).
Table smoothTable(int rows, int row, int sources, int blocks, unsigned seed = 1) {
    Table t{rows * row, sources, blocks, {}};
    t.values.resize(size_t(t.samples) * sources * blocks);
    std::mt19937 rng(seed);
    std::exponential_distribution<double> e(1.0);
    std::uniform_real_distribution<double> u(0, 2 * std::numbers::pi);
    std::normal_distribution<double> g(0, 1);
    for (int j = 0; j < sources; ++j)
        for (int b = 0; b < blocks; ++b) {
            const double amp = e(rng) / (1 + j), f1 = 1 + j % 3, f2 = 1 + j % 2;
            const double p1 = u(rng), p2 = u(rng);
            for (int s = 0; s < t.samples; ++s) {
                const double th = double(s / row) / rows * std::numbers::pi,
                             ph = double(s % row) / row * 2 * std::numbers::pi;
                t.at(s, j, b) =
                    float(amp * (std::sin(f1 * ph + p1) * std::cos(f2 * th + p2)) + 0.002 * g(rng));
            }
        }
    return t;
}

Table randomTable(int samples, int sources, int blocks, unsigned seed = 2) {
    Table t{samples, sources, blocks, {}};
    t.values.resize(size_t(samples) * sources * blocks);
    std::mt19937 rng(seed);
    std::exponential_distribution<float> e(1.0f);
    std::bernoulli_distribution sign(0.5);
    for (int s = 0; s < samples; ++s)
        for (int j = 0; j < sources; ++j)
            for (int b = 0; b < blocks; ++b)
                t.at(s, j, b) = (sign(rng) ? 1.0f : -1.0f) * e(rng) / float(1 + j);
    return t;
}

struct Coded {
    std::vector<uint8_t> bytes;
    std::vector<float> recon;
    CoefficientStats stats;
};

Coded encode(const Table& t, double rate, int threads = 1, int row = 0) {
    Coded c;
    ByteWriter out;
    const Status s = encodeCoefficients(t.values, t.samples, t.sources, t.blocks, rate, threads,
                                        out, &c.recon, &c.stats, row);
    EXPECT_TRUE(s.isOk()) << s.message();
    c.bytes = out.take();
    return c;
}

std::vector<float> decode(const Coded& c, const Table& t, int threads = 1) {
    ByteReader in(c.bytes.data(), c.bytes.size());
    std::vector<float> out;
    const Status s = decodeCoefficients(in, t.samples, t.sources, t.blocks, threads, out);
    EXPECT_TRUE(s.isOk()) << s.message();
    EXPECT_EQ(in.remaining(), 0u);
    return out;
}

bool bitExact(const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() &&
           (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

double maxAbsOfSource(Table& t, int j) {
    double m = 0;
    for (int s = 0; s < t.samples; ++s)
        for (int b = 0; b < t.blocks; ++b)
            m = std::max(m, double(std::abs(t.at(s, j, b))));
    return m;
}

} // namespace

TEST(CoefficientCodec, RoundTripWithinHalfAStep) {
    Table t = randomTable(40, 5, 37);
    for (double rate : {1.0, 3.0, 4.0, 8.0}) {
        const Coded c = encode(t, rate);
        const std::vector<float> decoded = decode(c, t);
        EXPECT_TRUE(bitExact(c.recon, decoded)) << rate;
        ASSERT_EQ(c.stats.rates.size(), 5u);
        for (int j = 0; j < t.sources; ++j) {
            const double r = c.stats.rates[size_t(j)];
            const double maxAbs = maxAbsOfSource(t, j);
            const double step = r > 0 ? maxAbs / std::exp2(r) : 0;
            for (int s = 0; s < t.samples; ++s)
                for (int b = 0; b < t.blocks; ++b) {
                    const double v = t.at(s, j, b);
                    const double d =
                        decoded[(size_t(s) * t.sources + size_t(j)) * t.blocks + size_t(b)];
                    if (r > 0)
                        ASSERT_LE(std::abs(d - v), step / 2 * (1 + 1e-6) + 1e-7)
                            << rate << " " << j;
                    else
                        ASSERT_EQ(d, 0.0f);
                }
        }
    }
}

TEST(CoefficientCodec, RatesFollowTheAllocation) {
    Table t = randomTable(30, 4, 50);
    const Coded c = encode(t, 4.0);
    double sum = 0;
    for (double r : c.stats.rates)
        sum += r;
    EXPECT_NEAR(sum / 4, 4.0, 1e-9);
    // Larger sources get more bits.
    for (size_t j = 1; j < 4; ++j)
        EXPECT_GT(c.stats.rates[j - 1], c.stats.rates[j]);
    size_t bytes = 0;
    for (size_t b : c.stats.bytes)
        bytes += b;
    EXPECT_EQ(bytes + 4, c.bytes.size()); // plus the shared row-length field
}

TEST(CoefficientCodec, RateZeroGivesZeros) {
    Table t = randomTable(10, 3, 8);
    const Coded c = encode(t, 0.0);
    for (float v : decode(c, t))
        ASSERT_EQ(v, 0.0f);
    EXPECT_LE(c.bytes.size(), 4u + 3 * 2);
}

TEST(CoefficientCodec, MoreRateLessError) {
    Table t = smoothTable(6, 10, 3, 40);
    double previousMse = 1e300;
    size_t previousBytes = 0;
    for (double rate : {1.0, 2.0, 3.0, 4.0, 6.0, 8.0}) {
        const Coded c = encode(t, rate);
        EXPECT_LT(c.stats.mse, previousMse) << rate;
        EXPECT_GT(c.bytes.size(), previousBytes) << rate;
        double err = 0;
        for (size_t i = 0; i < t.values.size(); ++i)
            err += (double(t.values[i]) - c.recon[i]) * (double(t.values[i]) - c.recon[i]);
        EXPECT_NEAR(c.stats.mse, err / double(t.values.size()), 1e-12);
        previousMse = c.stats.mse;
        previousBytes = c.bytes.size();
    }
}

TEST(CoefficientCodec, PredictionAlongTheLightGridPays) {
    // Smoothly varying coefficients: predicting from earlier samples codes far smaller than
    // the values themselves would, and knowing the grid rows helps more. Same values either way.
    Table t = smoothTable(12, 20, 3, 64);
    const Coded plainOrder = encode(t, 5.0, 1, 0);
    const Coded grid = encode(t, 5.0, 1, 20);
    EXPECT_TRUE(bitExact(plainOrder.recon, grid.recon));
    EXPECT_TRUE(bitExact(decode(grid, t), grid.recon));
    EXPECT_LT(grid.bytes.size(), plainOrder.bytes.size());
    // Shuffled sample order removes the correlation: much larger.
    Table shuffled = t;
    std::mt19937 rng(3);
    std::vector<int> perm(size_t(t.samples));
    for (int i = 0; i < t.samples; ++i)
        perm[size_t(i)] = i;
    std::shuffle(perm.begin(), perm.end(), rng);
    for (int s = 0; s < t.samples; ++s)
        for (int j = 0; j < t.sources; ++j)
            for (int b = 0; b < t.blocks; ++b)
                shuffled.at(s, j, b) = t.at(perm[size_t(s)], j, b);
    const Coded noOrder = encode(shuffled, 5.0, 1, 0);
    EXPECT_TRUE(bitExact(decode(noOrder, shuffled), noOrder.recon));
    EXPECT_LT(1.3 * double(plainOrder.bytes.size()), double(noOrder.bytes.size()));
}

TEST(CoefficientCodec, LargeIndexRangesUseEscapes) {
    // Rates high enough for index ranges past 255 (escape tokens) and up to the 16383 cap.
    Table t = randomTable(20, 2, 64);
    for (double rate : {9.0, 12.0, 20.0}) {
        for (int row : {0, 5}) {
            const Coded c = encode(t, rate, 1, row);
            EXPECT_TRUE(bitExact(decode(c, t), c.recon)) << rate << " row " << row;
        }
    }
}

TEST(CoefficientCodec, ThreadCountDoesNotChangeTheResult) {
    Table t = smoothTable(5, 8, 6, 30);
    const Coded one = encode(t, 4.0, 1, 8), two = encode(t, 4.0, 2, 8), many = encode(t, 4.0, 7, 8);
    EXPECT_EQ(one.bytes, two.bytes);
    EXPECT_EQ(one.bytes, many.bytes);
    EXPECT_TRUE(bitExact(decode(one, t, 1), decode(one, t, 2)));
    EXPECT_TRUE(bitExact(decode(one, t, 3), one.recon));
}

TEST(CoefficientCodec, EdgeShapes) {
    for (auto [samples, sources, blocks] :
         {std::tuple{1, 1, 1}, std::tuple{0, 3, 4}, std::tuple{5, 0, 4}, std::tuple{2, 9, 0},
          std::tuple{3, 1, 1}}) {
        Table t = randomTable(samples, sources, blocks);
        const Coded c = encode(t, 4.0, 2, 2);
        EXPECT_TRUE(bitExact(decode(c, t), c.recon)) << samples << " " << sources << " " << blocks;
    }
    // A constant-zero source next to live ones.
    Table t = randomTable(8, 3, 16);
    for (int s = 0; s < 8; ++s)
        for (int b = 0; b < 16; ++b)
            t.at(s, 1, b) = 0;
    const Coded c = encode(t, 4.0);
    EXPECT_EQ(c.stats.rates[1], 0.0);
    EXPECT_TRUE(bitExact(decode(c, t), c.recon));
}

TEST(CoefficientCodec, RejectsBadArguments) {
    Table t = randomTable(4, 2, 3);
    ByteWriter out;
    EXPECT_EQ(encodeCoefficients(t.values, 4, 2, 4, 3.0, 1, out, nullptr, nullptr).code(),
              ErrorCode::InvalidArgument);
    EXPECT_EQ(encodeCoefficients(t.values, 4, 2, 3, std::nan(""), 1, out, nullptr, nullptr).code(),
              ErrorCode::InvalidArgument);
    EXPECT_EQ(encodeCoefficients(t.values, 4, 2, 3, 3.0, 1, out, nullptr, nullptr, -1).code(),
              ErrorCode::InvalidArgument);
    t.values[5] = INFINITY;
    EXPECT_EQ(encodeCoefficients(t.values, 4, 2, 3, 3.0, 1, out, nullptr, nullptr).code(),
              ErrorCode::InvalidArgument);
    t.values[5] = 1e35f;
    EXPECT_EQ(encodeCoefficients(t.values, 4, 2, 3, 3.0, 1, out, nullptr, nullptr).code(),
              ErrorCode::InvalidArgument);
    EXPECT_EQ(out.size(), 0u);
    std::vector<float> dec;
    ByteReader in(nullptr, 0);
    EXPECT_EQ(decodeCoefficients(in, -1, 2, 3, 1, dec).code(), ErrorCode::InvalidArgument);
    EXPECT_EQ(decodeCoefficients(in, 1 << 20, 1 << 12, 1 << 20, 1, dec).code(),
              ErrorCode::InvalidArgument);
}

TEST(CoefficientCodec, TruncatedInputIsRejected) {
    Table t = smoothTable(4, 10, 3, 20);
    const Coded c = encode(t, 4.0, 1, 10);
    std::vector<float> out;
    for (size_t cut = 0; cut + 1 < c.bytes.size(); cut += 1 + c.bytes.size() / 60) {
        ByteReader in(c.bytes.data(), cut);
        const Status s = decodeCoefficients(in, t.samples, t.sources, t.blocks, 2, out);
        ASSERT_EQ(s.code(), ErrorCode::FormatError) << "cut at " << cut;
        EXPECT_NE(s.message().find("coefficients"), std::string::npos);
    }
}

TEST(CoefficientCodec, CorruptInputNeverCrashes) {
    Table t = smoothTable(4, 10, 3, 20);
    const Coded c = encode(t, 5.0, 1, 10);
    std::mt19937 rng(5);
    std::uniform_int_distribution<size_t> pos(0, c.bytes.size() - 1);
    std::uniform_int_distribution<int> bit(0, 7), byte(0, 255);
    int rejected = 0;
    for (int trial = 0; trial < 300; ++trial) {
        std::vector<uint8_t> bad = c.bytes;
        if (trial < 250)
            bad[pos(rng)] ^= uint8_t(1 << bit(rng));
        else
            for (size_t i = 4; i < bad.size(); ++i)
                bad[i] = uint8_t(byte(rng));
        ByteReader in(bad.data(), bad.size());
        std::vector<float> out;
        const Status s = decodeCoefficients(in, t.samples, t.sources, t.blocks, 2, out);
        if (!s.isOk()) {
            ++rejected;
            EXPECT_EQ(s.code(), ErrorCode::FormatError);
            continue;
        }
        ASSERT_EQ(out.size(), t.values.size());
        for (float v : out)
            ASSERT_TRUE(std::isfinite(v));
    }
    EXPECT_GT(rejected, 0);
}

TEST(CoefficientCodec, EveryHeaderBitFlipDecodesFiniteOrFails) {
    Table t = smoothTable(3, 10, 4, 12);
    const Coded c = encode(t, 6.0, 1, 10);
    const size_t header = 4 + 4 * (2 + 8 + 1) + 4; // and the first stream's length
    for (size_t i = 0; i < header; ++i)
        for (int bit = 0; bit < 8; ++bit) {
            std::vector<uint8_t> bad = c.bytes;
            bad[i] ^= uint8_t(1 << bit);
            ByteReader in(bad.data(), bad.size());
            std::vector<float> out;
            if (!decodeCoefficients(in, t.samples, t.sources, t.blocks, 1, out).isOk())
                continue;
            for (float v : out)
                ASSERT_TRUE(std::isfinite(v)) << "byte " << i << " bit " << bit;
        }
}

TEST(CoefficientCodec, HeaderFieldsAreValidated) {
    Table t = randomTable(6, 1, 4);
    const Coded c = encode(t, 4.0);
    auto decodeWith = [&](std::vector<uint8_t> bytes) {
        ByteReader in(bytes.data(), bytes.size());
        std::vector<float> out;
        return decodeCoefficients(in, t.samples, t.sources, t.blocks, 1, out);
    };
    // Layout: u32 row length, u16 max index, f64 step, u8 predictor, then the stream blob.
    std::vector<uint8_t> b = c.bytes;
    b[4] = 0xFF, b[5] = 0xFF; // max index 65535
    EXPECT_NE(decodeWith(b).message().find("index range"), std::string::npos);
    b = c.bytes;
    const double negative = -1.0;
    std::memcpy(&b[6], &negative, 8);
    EXPECT_NE(decodeWith(b).message().find("step"), std::string::npos);
    b = c.bytes;
    const double huge = 1e300; // finite, but step * index would not fit a float
    std::memcpy(&b[6], &huge, 8);
    EXPECT_NE(decodeWith(b).message().find("step"), std::string::npos);
    b = c.bytes;
    b[14] = 7;
    EXPECT_NE(decodeWith(b).message().find("predictor"), std::string::npos);
    b = c.bytes;
    b[14] = 2; // grid prediction without a grid row length
    EXPECT_NE(decodeWith(b).message().find("row length"), std::string::npos);
    b = c.bytes;
    b[15] = 0xFF, b[16] = 0xFF, b[17] = 0xFF; // stream length past the end
    EXPECT_NE(decodeWith(b).message().find("exceeds"), std::string::npos);
}

TEST(CoefficientCodec, DecodingIntoALargerTableMatchesTheTableDecode) {
    // One source (as the bundle codes each component) under every predictor: planar on a
    // grid, previous-sample and none on random values.
    for (int variant = 0; variant < 3; ++variant) {
        const Table t = variant == 0   ? smoothTable(6, 10, 1, 13)
                        : variant == 1 ? randomTable(40, 1, 9)
                                       : smoothTable(1, 50, 1, 7);
        const Coded c = encode(t, variant == 1 ? 2.0 : 5.0, 1, variant == 0 ? 10 : 0);
        const std::vector<float> table = decode(c, t);
        ASSERT_TRUE(bitExact(table, c.recon));
        // Blocks land at offsets 3 * b + 1 of rows of 64 floats per sample.
        std::vector<size_t> offsets(size_t(t.blocks));
        for (int b = 0; b < t.blocks; ++b)
            offsets[size_t(b)] = 3 * size_t(b) + 1;
        const size_t stride = 64;
        std::vector<float> big(size_t(t.samples) * stride, -3.0f);
        ByteReader in(c.bytes.data(), c.bytes.size());
        const Status s = decodeCoefficientsInto(in, t.samples, offsets, stride, big.data());
        ASSERT_TRUE(s.isOk()) << s.message();
        EXPECT_EQ(in.remaining(), 0u);
        for (int smp = 0; smp < t.samples; ++smp)
            for (size_t i = 0; i < stride; ++i) {
                const float got = big[size_t(smp) * stride + i];
                if (i % 3 == 1 && i / 3 < size_t(t.blocks)) {
                    const float want = table[size_t(smp) * t.blocks + i / 3];
                    ASSERT_EQ(std::memcmp(&got, &want, sizeof got), 0) << variant << " " << smp;
                } else {
                    ASSERT_EQ(got, -3.0f);
                }
            }
    }
}

TEST(CoefficientCodec, DecodingIntoRejectsWhatTheTableDecodeRejects) {
    const Table t = smoothTable(4, 8, 1, 5);
    Coded c = encode(t, 4.0, 1, 8);
    c.bytes.resize(c.bytes.size() - 3);
    std::vector<size_t> offsets{0, 1, 2, 3, 4};
    std::vector<float> out(size_t(t.samples) * 5);
    ByteReader a(c.bytes.data(), c.bytes.size()), b(c.bytes.data(), c.bytes.size());
    std::vector<float> table;
    const Status sa = decodeCoefficients(a, t.samples, 1, t.blocks, 1, table);
    const Status sb = decodeCoefficientsInto(b, t.samples, offsets, 5, out.data());
    EXPECT_FALSE(sa.isOk());
    EXPECT_FALSE(sb.isOk());
    EXPECT_EQ(sa.code(), sb.code());
}
