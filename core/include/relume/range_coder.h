// Our arithmetic coder: a multi-symbol range coder with carry propagation (32-bit range, byte
// output) and adaptive frequency models. The decoder keeps a sticky error flag: reading past
// the end of its input or decoding an impossible value sets failed() instead of crashing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace relume {

class RangeEncoder {
public:
    // Encodes the interval [cumFreq, cumFreq + freq) of totFreq. Requires freq > 0,
    // cumFreq + freq <= totFreq <= kMaxTotal.
    void encode(uint32_t cumFreq, uint32_t freq, uint32_t totFreq);
    // Flushes and returns the bytes; the encoder is reset.
    std::vector<uint8_t> finish();

    static constexpr uint32_t kMaxTotal = 1u << 16;

private:
    uint64_t low_ = 0;
    uint32_t range_ = 0xFFFFFFFFu;
    uint8_t cache_ = 0;
    uint64_t cacheSize_ = 1;
    std::vector<uint8_t> out_;
    void shiftLow();
};

class RangeDecoder {
public:
    RangeDecoder(const uint8_t* data, size_t size);
    // Returns the cumulative frequency the next symbol's interval contains (< totFreq).
    uint32_t decodeFreq(uint32_t totFreq);
    // Consumes the interval found with decodeFreq.
    void consume(uint32_t cumFreq, uint32_t freq);
    bool failed() const { return failed_; }

private:
    const uint8_t* data_;
    size_t size_;
    size_t pos_ = 0;
    uint32_t code_ = 0;
    uint32_t range_ = 0xFFFFFFFFu;
    uint32_t lastRangeDiv_ = 0;
    bool failed_ = false;
    uint8_t nextByte();
};

// Adaptive frequency model over symbols 0..n-1 (n up to 2^15): counts start equal and grow
// with each coded symbol; halved when the total would exceed the coder's limit. A Fenwick tree
// keeps encode and decode O(log n).
class AdaptiveModel {
public:
    explicit AdaptiveModel(int symbols, uint32_t increment = 24);
    void encode(RangeEncoder& enc, int symbol);
    // Returns the symbol, or -1 (and the decoder's failed flag) on corrupt input.
    int decode(RangeDecoder& dec);
    int symbols() const { return n_; }
    // Current count of a symbol and the total: the next coding of `symbol` costs
    // log2(total() / frequency(symbol)) bits.
    uint32_t frequency(int symbol) const { return freq_[size_t(symbol)]; }
    uint32_t total() const { return total_; }

private:
    int n_;
    uint32_t increment_;
    uint32_t total_ = 0;
    std::vector<uint32_t> freq_;
    std::vector<uint32_t> tree_; // Fenwick tree over freq_
    int topBit_ = 1;
    uint32_t cumulative(int symbol) const; // sum of freq_[0..symbol)
    int find(uint32_t target, uint32_t& cumOut) const;
    void add(int symbol, uint32_t delta);
    void update(int symbol);
    void rebuild();
};

} // namespace relume
