#include "codec/exp_golomb_model.h"

#include <algorithm>
#include <bit>

namespace relume {

void encodeRawBits(RangeEncoder& enc, uint32_t value, int count) {
    while (count > 0) {
        const int chunk = std::min(count, 16);
        count -= chunk;
        enc.encode((value >> count) & ((1u << chunk) - 1), 1, 1u << chunk);
    }
}

uint32_t decodeRawBits(RangeDecoder& dec, int count) {
    uint32_t value = 0;
    while (count > 0) {
        const int chunk = std::min(count, 16);
        count -= chunk;
        const uint32_t v = dec.decodeFreq(1u << chunk);
        dec.consume(v, 1);
        value = (value << chunk) | v;
    }
    return value;
}

ExpGolombModel::ExpGolombModel(int maxBits, uint32_t increment)
    : lengths_(std::clamp(maxBits, 1, 31), increment), maxBits_(std::clamp(maxBits, 1, 31)) {}

void ExpGolombModel::encode(RangeEncoder& enc, uint32_t value) {
    const uint32_t v = value + 1;
    const int length = std::bit_width(v); // >= 1
    lengths_.encode(enc, length - 1);
    encodeRawBits(enc, v, length - 1); // the leading one is implied
}

uint32_t ExpGolombModel::decode(RangeDecoder& dec) {
    const int symbol = lengths_.decode(dec);
    if (symbol < 0)
        return 0;
    const uint32_t low = decodeRawBits(dec, symbol);
    return ((1u << symbol) | low) - 1;
}

} // namespace relume
