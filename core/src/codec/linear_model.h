// An adaptive frequency model for small alphabets whose likely symbols come first: lookup is a
// linear scan from symbol 0, so its cost is the rank of the symbol, not log2 of the alphabet.
// Same counting rule as AdaptiveModel (counts start at 1, halved past the coder's limit).
// Private to the codecs.
#pragma once

#include "codec/range_coder.h"

#include <algorithm>
#include <cstdint>
#include <vector>

namespace relume {

class LinearModel {
public:
    explicit LinearModel(int symbols, uint32_t increment = 24)
        : freq_(size_t(std::max(symbols, 1)), 1), total_(uint32_t(freq_.size())),
          increment_(std::clamp<uint32_t>(increment, 1, 1u << 14)) {}

    void encode(RangeEncoder& enc, int symbol) {
        uint32_t cum = 0;
        for (int i = 0; i < symbol; ++i)
            cum += freq_[size_t(i)];
        enc.encode(cum, freq_[size_t(symbol)], total_);
        update(symbol);
    }

    // The symbol, or -1 when the decoder has failed.
    int decode(RangeDecoder& dec) {
        const uint32_t target = dec.decodeFreq(total_);
        uint32_t cum = 0;
        size_t s = 0;
        // target < total_, so the scan stops inside the alphabet.
        while (cum + freq_[s] <= target)
            cum += freq_[s++];
        dec.consume(cum, freq_[s]);
        if (dec.failed())
            return -1;
        update(int(s));
        return int(s);
    }

    int symbols() const { return int(freq_.size()); }

private:
    std::vector<uint32_t> freq_;
    uint32_t total_;
    uint32_t increment_;

    void update(int symbol) {
        while (total_ + increment_ > RangeEncoder::kMaxTotal) {
            total_ = 0;
            for (uint32_t& f : freq_) {
                f = (f + 1) / 2;
                total_ += f;
            }
        }
        freq_[size_t(symbol)] += increment_;
        total_ += increment_;
    }
};

} // namespace relume
