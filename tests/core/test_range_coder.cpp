#include "codec/range_coder.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <vector>

using namespace relume;

namespace {

std::vector<uint8_t> encodeAll(const std::vector<int>& symbols, int alphabet) {
    RangeEncoder enc;
    AdaptiveModel model(alphabet);
    for (int s : symbols)
        model.encode(enc, s);
    return enc.finish();
}

std::vector<int> decodeAll(const std::vector<uint8_t>& bytes, size_t count, int alphabet,
                           bool* failed = nullptr) {
    RangeDecoder dec(bytes.data(), bytes.size());
    AdaptiveModel model(alphabet);
    std::vector<int> out;
    out.reserve(count);
    for (size_t i = 0; i < count; ++i) {
        const int s = model.decode(dec);
        out.push_back(s);
        if (s < 0)
            break;
    }
    if (failed)
        *failed = dec.failed();
    return out;
}

void expectRoundTrip(const std::vector<int>& symbols, int alphabet) {
    const std::vector<uint8_t> bytes = encodeAll(symbols, alphabet);
    bool failed = true;
    const std::vector<int> decoded = decodeAll(bytes, symbols.size(), alphabet, &failed);
    EXPECT_FALSE(failed) << "alphabet " << alphabet;
    ASSERT_EQ(decoded.size(), symbols.size());
    for (size_t i = 0; i < symbols.size(); ++i)
        ASSERT_EQ(decoded[i], symbols[i]) << "symbol " << i << " of alphabet " << alphabet;
}

double empiricalEntropyBits(const std::vector<int>& symbols) {
    std::map<int, size_t> counts;
    for (int s : symbols)
        ++counts[s];
    double bits = 0;
    for (auto [s, c] : counts)
        bits -= double(c) * std::log2(double(c) / double(symbols.size()));
    return bits;
}

} // namespace

TEST(RangeCoder, RandomStreamsOfManyAlphabetSizes) {
    std::mt19937 rng(1);
    for (int alphabet : {1, 2, 3, 17, 256, 4097, 32768}) {
        std::uniform_int_distribution<int> pick(0, alphabet - 1);
        std::vector<int> symbols(50000);
        for (int& s : symbols)
            s = pick(rng);
        expectRoundTrip(symbols, alphabet);
    }
}

TEST(RangeCoder, UniformStreamCostsLog2OfAlphabet) {
    std::mt19937 rng(2);
    std::uniform_int_distribution<int> pick(0, 255);
    std::vector<int> symbols(200000);
    for (int& s : symbols)
        s = pick(rng);
    const double bits = 8.0 * double(encodeAll(symbols, 256).size());
    // The adaptive model's estimation noise costs a little over the 8 bits.
    EXPECT_LT(bits / double(symbols.size()), 8.08);
}

TEST(RangeCoder, SkewedIidSourceCodesNearItsEntropy) {
    std::mt19937 rng(3);
    std::discrete_distribution<int> pick({60, 20, 10, 5, 3, 1, 0.5, 0.5});
    std::vector<int> symbols(300000);
    for (int& s : symbols)
        s = pick(rng);
    const double entropy = empiricalEntropyBits(symbols);
    const double bits = 8.0 * double(encodeAll(symbols, 8).size());
    EXPECT_GT(bits, entropy * 0.999); // cannot beat the entropy (up to the empirical estimate)
    EXPECT_LT(bits, entropy * 1.02);
    expectRoundTrip(symbols, 8);
}

TEST(RangeCoder, StaticFrequenciesCodeNearTheirEntropy) {
    // The coder alone, without adaptation: a fixed 3-symbol table.
    const uint32_t freq[3] = {50000, 15000, 536}, cum[3] = {0, 50000, 65000}, total = 65536;
    std::mt19937 rng(4);
    std::discrete_distribution<int> pick({50000, 15000, 536});
    std::vector<int> symbols(200000);
    for (int& s : symbols)
        s = pick(rng);
    RangeEncoder enc;
    for (int s : symbols)
        enc.encode(cum[s], freq[s], total);
    const std::vector<uint8_t> bytes = enc.finish();
    double ideal = 0;
    for (int s : symbols)
        ideal -= std::log2(double(freq[s]) / total);
    EXPECT_LT(8.0 * double(bytes.size()), ideal * 1.001 + 64);

    RangeDecoder dec(bytes.data(), bytes.size());
    for (size_t i = 0; i < symbols.size(); ++i) {
        const uint32_t v = dec.decodeFreq(total);
        const int s = v < cum[1] ? 0 : v < cum[2] ? 1 : 2;
        ASSERT_EQ(s, symbols[i]) << i;
        dec.consume(cum[s], freq[s]);
    }
    EXPECT_FALSE(dec.failed());
}

TEST(RangeCoder, AdversarialStreams) {
    const int n = 4097;
    std::vector<int> same(100000, n - 1);
    expectRoundTrip(same, n);
    // Adapts to a near-certain symbol: 256 symbols keep a count of at least 1 each, so the
    // certain one costs about log2(1 + 2 * 256 / 65536) bits, under 0.02.
    std::vector<int> same256(100000, 255);
    expectRoundTrip(same256, 256);
    EXPECT_LT(encodeAll(same256, 256).size(), 100000 * 0.02 / 8);

    std::vector<int> alternating(100000);
    for (size_t i = 0; i < alternating.size(); ++i)
        alternating[i] = i % 2 ? 0 : n - 1;
    expectRoundTrip(alternating, n);

    // A long run (rescaling again and again toward one symbol), then everything else.
    std::vector<int> run(1000000, 7);
    std::mt19937 rng(5);
    std::uniform_int_distribution<int> pick(0, 255);
    for (int i = 0; i < 20000; ++i)
        run.push_back(pick(rng));
    expectRoundTrip(run, 256);
}

TEST(RangeCoder, RescalingWithLargeAlphabet) {
    // Geometric symbols over 32768 values: many rescales, counts halved but never zero.
    std::mt19937 rng(6);
    std::geometric_distribution<int> geo(0.01);
    std::vector<int> symbols(300000);
    for (int& s : symbols)
        s = std::min(geo(rng), 32767);
    symbols.push_back(32767);
    symbols.push_back(0);
    expectRoundTrip(symbols, 32768);
}

TEST(RangeCoder, EmptyStream) {
    RangeEncoder enc;
    const std::vector<uint8_t> bytes = enc.finish();
    EXPECT_LE(bytes.size(), 1u);
    RangeDecoder dec(bytes.data(), bytes.size());
    EXPECT_FALSE(dec.failed());
    // The encoder is reset by finish(): it can code a second stream.
    expectRoundTrip({1, 2, 0}, 3);
}

TEST(RangeCoder, FlushIsShort) {
    // A handful of symbols needs only a few bytes: the flush does not pad to 5.
    const std::vector<uint8_t> bytes = encodeAll({0, 1, 0, 1}, 2);
    EXPECT_LE(bytes.size(), 2u);
    expectRoundTrip({0, 1, 0, 1}, 2);
}

TEST(RangeCoder, TruncatedInputFails) {
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> pick(0, 99);
    std::vector<int> symbols(20000);
    for (int& s : symbols)
        s = pick(rng);
    const std::vector<uint8_t> bytes = encodeAll(symbols, 100);
    for (size_t cut : {size_t(0), size_t(1), bytes.size() / 2, bytes.size() - 5}) {
        const std::vector<uint8_t> part(bytes.begin(), bytes.begin() + long(cut));
        bool failed = false;
        const std::vector<int> decoded = decodeAll(part, symbols.size(), 100, &failed);
        EXPECT_TRUE(failed) << "cut at " << cut;
        for (int s : decoded)
            EXPECT_TRUE(s == -1 || (s >= 0 && s < 100));
    }
}

TEST(RangeCoder, GarbageNeverDecodesOutOfRange) {
    std::mt19937 rng(8);
    std::uniform_int_distribution<int> byte(0, 255);
    for (int trial = 0; trial < 200; ++trial) {
        std::vector<uint8_t> junk(size_t(trial * 7));
        for (uint8_t& b : junk)
            b = uint8_t(byte(rng));
        if (trial % 3 == 0)
            std::fill(junk.begin(), junk.end(), 0xFF); // code at the very top of the range
        const int alphabet = 1 + trial * 37 % 5000;
        const std::vector<int> decoded = decodeAll(junk, 3000, alphabet);
        for (int s : decoded)
            ASSERT_TRUE(s == -1 || (s >= 0 && s < alphabet));
    }
}

TEST(RangeCoder, DecodeFreqClampsAndRejectsBadTotals) {
    std::vector<uint8_t> ones(64, 0xFF);
    RangeDecoder dec(ones.data(), ones.size());
    EXPECT_EQ(dec.decodeFreq(1000), 999u); // top of the range: only corrupt input gets there
    EXPECT_TRUE(dec.failed());

    RangeDecoder zero(ones.data(), ones.size());
    EXPECT_EQ(zero.decodeFreq(0), 0u);
    EXPECT_TRUE(zero.failed());
    zero.consume(0, 1); // still safe after failure

    RangeDecoder big(ones.data(), ones.size());
    big.decodeFreq(RangeEncoder::kMaxTotal + 1);
    EXPECT_TRUE(big.failed());
}

TEST(RangeCoder, BitFlipsNeverCrash) {
    std::mt19937 rng(9);
    std::uniform_int_distribution<int> pick(0, 40);
    std::vector<int> symbols(5000);
    for (int& s : symbols)
        s = pick(rng);
    const std::vector<uint8_t> bytes = encodeAll(symbols, 41);
    int detected = 0;
    for (size_t i = 0; i < bytes.size(); i += 13) {
        std::vector<uint8_t> flipped = bytes;
        flipped[i] ^= uint8_t(1u << (i % 8));
        bool failed = false;
        const std::vector<int> decoded = decodeAll(flipped, symbols.size(), 41, &failed);
        for (int s : decoded)
            ASSERT_TRUE(s == -1 || (s >= 0 && s < 41));
        detected += failed || decoded != symbols;
    }
    EXPECT_GT(detected, 0);
}

// The model's two forms (counts searched in order up to kLinearSymbols symbols, a Fenwick tree
// above) code exactly what plain counts give: the same bytes as a reference model, on skewed
// and uniform streams long enough to halve the counts many times, and they decode back.
TEST(RangeCoder, BothModelFormsCodeThePlainCountsIntervals) {
    std::mt19937 rng(7);
    constexpr uint32_t kIncrement = 24;
    for (int alphabet :
         {2, 16, AdaptiveModel::kLinearSymbols, AdaptiveModel::kLinearSymbols + 1, 300}) {
        for (bool skewed : {true, false}) {
            std::geometric_distribution<int> geo(0.45);
            std::uniform_int_distribution<int> uni(0, alphabet - 1);
            std::vector<int> symbols(40000);
            for (int& s : symbols)
                s = skewed ? std::min(geo(rng), alphabet - 1) : uni(rng);
            // Reference: counts from 1, + increment per symbol, halved (rounding up) while the
            // total would pass the coder's limit.
            std::vector<uint32_t> freq(size_t(alphabet), 1);
            uint32_t total = uint32_t(alphabet);
            RangeEncoder ref;
            for (int s : symbols) {
                uint32_t cum = 0;
                for (int i = 0; i < s; ++i)
                    cum += freq[size_t(i)];
                ref.encode(cum, freq[size_t(s)], total);
                while (total + kIncrement > RangeEncoder::kMaxTotal) {
                    total = 0;
                    for (uint32_t& f : freq) {
                        f = (f + 1) / 2;
                        total += f;
                    }
                }
                freq[size_t(s)] += kIncrement;
                total += kIncrement;
            }
            RangeEncoder enc;
            AdaptiveModel model(alphabet, kIncrement);
            for (int s : symbols)
                model.encode(enc, s);
            const std::vector<uint8_t> bytes = enc.finish();
            EXPECT_EQ(bytes, ref.finish()) << "alphabet " << alphabet << (skewed ? " skewed" : "");
            expectRoundTrip(symbols, alphabet);
        }
    }
}

// decodeHalf is decodeFreq(2) then consume(bit, 1), state for state: on a coded stream of
// bypass bits, and on garbage (where both must fail alike, not just both fail).
TEST(RangeCoder, DecodeHalfIsTheTwoSymbolDecodeExactly) {
    std::mt19937 rng(11);
    std::vector<std::vector<uint8_t>> inputs;
    {
        RangeEncoder enc;
        for (int i = 0; i < 20000; ++i)
            enc.encode(rng() & 1, 1, 2);
        inputs.push_back(enc.finish());
    }
    for (int g = 0; g < 20; ++g) {
        std::vector<uint8_t> garbage(size_t(64 + g * 37));
        for (uint8_t& b : garbage)
            b = uint8_t(rng());
        if (g % 4 == 0)
            std::fill(garbage.begin(), garbage.begin() + 8, uint8_t(0xff));
        inputs.push_back(garbage);
    }
    for (const auto& in : inputs) {
        RangeDecoder a(in.data(), in.size()), b(in.data(), in.size());
        for (int i = 0; i < 30000; ++i) {
            const uint32_t bitA = a.decodeHalf();
            const uint32_t bitB = b.decodeFreq(2);
            b.consume(bitB, 1);
            ASSERT_EQ(bitA, bitB) << "bit " << i << " of " << in.size() << " bytes";
            ASSERT_EQ(a.failed(), b.failed()) << "bit " << i << " of " << in.size() << " bytes";
        }
        // The decoders' states went the same way: the next multi-symbol decode agrees too.
        EXPECT_EQ(a.decodeFreq(1000), b.decodeFreq(1000));
    }
}
