// Adaptive coding of signed integers in [-maxAbs, maxAbs] under a few contexts. Magnitudes up
// to kDirect are one token each (in the order 0, -1, 1, -2, 2, ...: likely first); larger ones
// are an escape token per sign and octave, then the octave's top two bits under an adaptive
// model and the rest raw. Private to the coefficient codec.
#pragma once

#include "codec/range_coder.h"

#include <vector>

namespace relume {

class SignedIndexCoder {
public:
    static constexpr int kDirect = 15;
    static constexpr int kMaxAbs = (1 << 15) - 1;

    SignedIndexCoder(int maxAbs, int contexts);
    // Requires |value| <= maxAbs and 0 <= context < contexts.
    void encode(RangeEncoder& enc, int value, int context);
    // False (the value left 0) when the input is corrupt: decoder failure or out of range.
    bool decode(RangeDecoder& dec, int context, int& value);

private:
    int maxAbs_;
    int direct_;                          // magnitudes coded as one token: min(maxAbs, kDirect)
    int escapeBase_;                      // first escape token: 2 * direct_ + 1
    std::vector<AdaptiveModel> tokens_;   // one per context (likely tokens first: Search::Linear)
    std::vector<AdaptiveModel> mantissa_; // one per escape octave: the top two bits
};

} // namespace relume
