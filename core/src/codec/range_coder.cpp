// Range coder after LZMA's: a 33-bit low with a one-byte cache and a count of pending 0xFF
// bytes resolves carries; range is renormalised a byte at a time below 2^24.
//
// Stream conventions (see CODED_STREAMS.md): the first byte LZMA would write is always 0 and is
// not stored; the flush picks the value with the most trailing zero bytes inside the final
// interval and drops up to kMaxOverread trailing zero bytes, which the decoder reads back as 0.
#include "codec/range_coder.h"

#include <algorithm>

namespace relume {

namespace {
constexpr uint32_t kTop = 1u << 24;
// Bytes the decoder may read past the end of its input (as zeros) before it reports failure.
constexpr size_t kMaxOverread = 4;
} // namespace

void RangeEncoder::shiftLow() {
    if (uint32_t(low_) < 0xFF000000u || (low_ >> 32) != 0) {
        const uint8_t carry = uint8_t(low_ >> 32);
        uint8_t temp = cache_;
        do {
            out_.push_back(uint8_t(temp + carry));
            temp = 0xFF;
        } while (--cacheSize_ != 0);
        cache_ = uint8_t(low_ >> 24);
    }
    ++cacheSize_;
    low_ = (low_ & 0x00FFFFFFu) << 8;
}

std::vector<uint8_t> RangeEncoder::finish() {
    // Any value in [low, low + range) identifies the stream; take the one with the most
    // trailing zero bits so that the flushed tail is mostly zero bytes.
    const uint64_t hi = low_ + range_; // exclusive
    for (int bits = 32; bits >= 0; --bits) {
        const uint64_t mask = (uint64_t(1) << bits) - 1;
        const uint64_t v = (low_ + mask) & ~mask;
        if (v < hi) {
            low_ = v;
            break;
        }
    }
    for (int i = 0; i < 5; ++i)
        shiftLow();
    std::vector<uint8_t> bytes = std::move(out_);
    // bytes[0] is the initial cache byte, always 0: a carry into it would mean a code value
    // >= 1, outside every interval.
    bytes.erase(bytes.begin());
    size_t trimmed = 0;
    while (!bytes.empty() && bytes.back() == 0 && trimmed < kMaxOverread) {
        bytes.pop_back();
        ++trimmed;
    }
    low_ = 0;
    range_ = 0xFFFFFFFFu;
    cache_ = 0;
    cacheSize_ = 1;
    out_.clear();
    return bytes;
}

RangeDecoder::RangeDecoder(const uint8_t* data, size_t size)
    : data_(data), size_(size), reciprocal_(reciprocals()) {
    for (int i = 0; i < 4; ++i)
        code_ = (code_ << 8) | nextByte();
}

const uint64_t* RangeDecoder::reciprocals() {
    static const std::vector<uint64_t> table = [] {
        std::vector<uint64_t> t(size_t(RangeEncoder::kMaxTotal) + 1, 0);
        for (uint64_t d = 1; d <= RangeEncoder::kMaxTotal; ++d)
            t[d] = ((uint64_t(1) << 48) + d - 1) / d;
        return t;
    }();
    return table.data();
}

uint8_t RangeDecoder::pastEnd() {
    if (++pos_ - size_ > kMaxOverread)
        failed_ = true;
    return 0;
}

uint32_t RangeDecoder::badTotal() {
    failed_ = true;
    lastRangeDiv_ = range_; // consume() then keeps a consistent state
    return 0;
}

void RangeDecoder::badInterval() {
    // Not the interval decodeFreq found: keep going from a valid state, but flag it.
    failed_ = true;
    code_ = 0;
    range_ = std::max<uint32_t>(lastRangeDiv_, kTop);
}

// ---------------------------------------------------------------------------------------------

AdaptiveModel::AdaptiveModel(int symbols, uint32_t increment, Search search)
    : n_(std::clamp(symbols, 1, 1 << 15)), increment_(std::clamp<uint32_t>(increment, 1, 1u << 14)),
      freq_(size_t(n_), 1) {
    // The tree spans a power of two (padding symbols have count 0 and are never found), so the
    // descent in find() needs no bounds test.
    linear_ = search == Search::Linear || n_ <= kLinearSymbols;
    while (topBit_ < n_)
        topBit_ *= 2;
    if (!linear_)
        tree_.assign(size_t(topBit_) + 1, 0);
    rebuild();
}

void AdaptiveModel::rebuild() {
    total_ = 0;
    if (linear_) {
        for (uint32_t f : freq_)
            total_ += f;
        return;
    }
    std::fill(tree_.begin(), tree_.end(), 0);
    for (int i = 0; i < n_; ++i) {
        tree_[size_t(i) + 1] = freq_[size_t(i)];
        total_ += freq_[size_t(i)];
    }
    for (int i = 1; i <= topBit_; ++i) {
        const int parent = i + (i & -i);
        if (parent <= topBit_)
            tree_[size_t(parent)] += tree_[size_t(i)];
    }
}

void AdaptiveModel::halve() {
    do {
        for (uint32_t& f : freq_)
            f = (f + 1) / 2; // stays >= 1
        rebuild();
    } while (total_ + increment_ > RangeEncoder::kMaxTotal);
}

} // namespace relume
