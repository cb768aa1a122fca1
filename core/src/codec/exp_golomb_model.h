// Adaptive Elias-gamma style code for unbounded non-negative integers: the bit length of v + 1
// is coded with an adaptive model, the bits below its leading one are coded raw. Signed values
// go through a zigzag map. Private to the codecs.
#pragma once

#include "codec/range_coder.h"

#include <cstdint>

namespace relume {

class ExpGolombModel {
public:
    // Values up to 2^maxBits - 2 (maxBits <= 31).
    explicit ExpGolombModel(int maxBits = 24, uint32_t increment = 16);
    void encode(RangeEncoder& enc, uint32_t value);
    // Returns the value, or sets the decoder's failed flag (and returns 0) on corrupt input.
    uint32_t decode(RangeDecoder& dec);

    void encodeSigned(RangeEncoder& enc, int32_t value) { encode(enc, zigzag(value)); }
    int32_t decodeSigned(RangeDecoder& dec) { return unzigzag(decode(dec)); }

    static uint32_t zigzag(int32_t v) {
        return v >= 0 ? uint32_t(v) * 2 : uint32_t(-(v + 1)) * 2 + 1;
    }
    static int32_t unzigzag(uint32_t u) { return u & 1 ? -int32_t(u >> 1) - 1 : int32_t(u >> 1); }

private:
    AdaptiveModel lengths_; // bit length of value + 1, minus one
    int maxBits_;
};

// Raw bits (count <= 31), coded as equiprobable chunks of at most 16 bits.
void encodeRawBits(RangeEncoder& enc, uint32_t value, int count);
uint32_t decodeRawBits(RangeDecoder& dec, int count);

} // namespace relume
