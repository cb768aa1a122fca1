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
    void encode(uint32_t cumFreq, uint32_t freq, uint32_t totFreq) {
        const uint32_t r = range_ / totFreq;
        low_ += uint64_t(r) * cumFreq;
        range_ = r * freq;
        while (range_ < (1u << 24)) {
            range_ <<= 8;
            shiftLow();
        }
    }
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
    uint32_t decodeFreq(uint32_t totFreq) {
        if (totFreq == 0 || totFreq > RangeEncoder::kMaxTotal) [[unlikely]]
            return badTotal();
        lastRangeDiv_ = divideByTotal(range_, totFreq);
        const uint32_t v = code_ / lastRangeDiv_;
        if (v >= totFreq) [[unlikely]] {
            // Only corrupt input lands in the unused top of the range.
            failed_ = true;
            return totFreq - 1;
        }
        return v;
    }
    // Consumes the interval found with decodeFreq.
    void consume(uint32_t cumFreq, uint32_t freq) {
        const uint32_t r = lastRangeDiv_;
        const uint64_t start = uint64_t(r) * cumFreq;
        const uint64_t size = uint64_t(r) * freq;
        if (freq == 0 || start > code_ || code_ - start >= size || start + size > range_)
            [[unlikely]] {
            badInterval();
        } else {
            code_ -= uint32_t(start);
            range_ = uint32_t(size);
        }
        while (range_ < kTop) {
            code_ = (code_ << 8) | nextByte();
            range_ <<= 8;
        }
    }
    // decodeFreq(2) and consume(bit, 1) of the bit it finds, exactly (the same state after,
    // corrupt input included), without their division: a bypass bit's range is half the range.
    uint32_t decodeHalf() {
        const uint32_t r = range_ >> 1; // divideByTotal(range_, 2), exactly
        lastRangeDiv_ = r;
        uint32_t bit = code_ >= r ? 1u : 0u;
        if (bit && code_ - r >= r) [[unlikely]]
            failed_ = true; // decodeFreq's value 2: it gives 1, which consume then rejects
        consume(bit, 1);
        return bit;
    }
    bool failed() const { return failed_; }

private:
    static constexpr uint32_t kTop = 1u << 24;
    const uint8_t* data_;
    size_t size_;
    size_t pos_ = 0;
    uint32_t code_ = 0;
    uint32_t range_ = 0xFFFFFFFFu;
    uint32_t lastRangeDiv_ = 0;
    bool failed_ = false;
    uint8_t nextByte() {
        if (pos_ < size_) [[likely]]
            return data_[pos_++];
        return pastEnd();
    }
    uint8_t pastEnd();
    uint32_t badTotal();
    // n / d for 1 <= d <= kMaxTotal, exactly, as a multiplication by m = ceil(2^48 / d) (from a
    // table made once), so no division by the model's total sits on the decoder's critical
    // path. Exact: n * (m * d - 2^48) < 2^32 * d <= 2^48. n * m < 2^80 is formed from its two
    // halves, (n * (m >> 16) + (n * (m & 0xffff) >> 16)) >> 32, which stays below 2^64.
    uint32_t divideByTotal(uint32_t n, uint32_t d) const {
        const uint64_t m = reciprocal_[d];
        return uint32_t((uint64_t(n) * (m >> 16) + ((uint64_t(n) * (m & 0xffff)) >> 16)) >> 32);
    }
    const uint64_t* reciprocal_;
    static const uint64_t* reciprocals();
    void badInterval();
};

// An encoder that writes nothing: coding into it only adapts the models, as coding into a
// RangeEncoder would (the encoder's trial passes, which keep the bit estimates, not the stream).
struct NoStream {
    void encode(uint32_t, uint32_t, uint32_t) {}
};

// Adaptive frequency model over symbols 0..n-1 (n up to 2^15): counts start equal and grow
// with each coded symbol; halved when the total would exceed the coder's limit. Up to
// kLinearSymbols symbols, or with Search::Linear (an alphabet whose likely symbols come first,
// so a lookup costs the symbol's rank), the counts are searched in order; otherwise a Fenwick
// tree keeps encode and decode O(log n). Both find the same intervals: the coded bytes do not
// depend on the form.
class AdaptiveModel {
public:
    enum class Search : uint8_t { Auto, Linear };
    explicit AdaptiveModel(int symbols, uint32_t increment = 24, Search search = Search::Auto);
    void encode(RangeEncoder& enc, int symbol) {
        enc.encode(cumulative(symbol), freq_[size_t(symbol)], total_);
        update(symbol);
    }
    // The model's update alone (what encode does to it).
    void encode(NoStream&, int symbol) { update(symbol); }
    // Returns the symbol, or -1 (and the decoder's failed flag) on corrupt input.
    int decode(RangeDecoder& dec) {
        const uint32_t target = dec.decodeFreq(total_);
        uint32_t cum = 0;
        const int symbol = find(target, cum);
        dec.consume(cum, freq_[size_t(symbol)]);
        if (dec.failed()) [[unlikely]]
            return -1;
        update(symbol);
        return symbol;
    }
    int symbols() const { return n_; }
    static constexpr int kLinearSymbols = 32;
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
    bool linear_ = false; // n <= kLinearSymbols: no tree
    // Sum of freq_[0..symbol).
    uint32_t cumulative(int symbol) const {
        uint32_t sum = 0;
        if (linear_) {
            const uint32_t* f = freq_.data();
            for (int i = 0; i < symbol; ++i)
                sum += f[i];
            return sum;
        }
        const uint32_t* tree = tree_.data();
        for (int i = symbol; i > 0; i -= i & -i)
            sum += tree[i];
        return sum;
    }
    // Largest pos with cumulative(pos) <= target; the symbol is pos (0-based). Every count is
    // at least 1, so for target < total it is the symbol whose interval holds target.
    int find(uint32_t target, uint32_t& cumOut) const {
        if (linear_) {
            const uint32_t* f = freq_.data();
            const int last = n_ - 1;
            uint32_t cum = 0;
            int s = 0;
            while (s < last && cum + f[s] <= target)
                cum += f[s++];
            cumOut = cum;
            return s;
        }
        const uint32_t* tree = tree_.data();
        int pos = 0;
        uint32_t cum = 0;
        for (int step = topBit_ / 2; step > 0; step >>= 1) {
            const uint32_t c = cum + tree[pos + step];
            if (c <= target) {
                pos += step;
                cum = c;
            }
        }
        cumOut = cum;
        return pos;
    }
    void add(int symbol, uint32_t delta) {
        freq_[size_t(symbol)] += delta;
        total_ += delta;
        if (linear_)
            return;
        uint32_t* tree = tree_.data();
        for (int i = symbol + 1; i <= topBit_; i += i & -i)
            tree[i] += delta;
    }
    void update(int symbol) {
        if (total_ + increment_ > RangeEncoder::kMaxTotal) [[unlikely]]
            halve();
        add(symbol, increment_);
    }
    void halve();
    void rebuild();
};

} // namespace relume
