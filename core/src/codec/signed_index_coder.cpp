#include "codec/signed_index_coder.h"

#include "codec/exp_golomb_model.h"

#include <algorithm>
#include <bit>
#include <cstdlib>

namespace relume {

namespace {
constexpr int kFirstOctave = std::bit_width(unsigned(SignedIndexCoder::kDirect)); // 2^4 = 16
int octaveOf(int magnitude) {
    return std::bit_width(unsigned(magnitude)) - 1;
}
// 0, -1, 1, -2, 2, ... -> 0, 1, 2, 3, 4, ...
int tokenOf(int v) {
    return v > 0 ? 2 * v : v < 0 ? -2 * v - 1 : 0;
}
int valueOf(int token) {
    return token % 2 == 0 ? token / 2 : -(token + 1) / 2;
}
} // namespace

SignedIndexCoder::SignedIndexCoder(int maxAbs, int contexts)
    : maxAbs_(std::clamp(maxAbs, 0, kMaxAbs)), direct_(std::min(maxAbs_, kDirect)),
      escapeBase_(2 * direct_ + 1) {
    const int octaves = maxAbs_ > kDirect ? octaveOf(maxAbs_) - kFirstOctave + 1 : 0;
    tokens_.reserve(size_t(std::max(contexts, 1)));
    for (int c = 0; c < std::max(contexts, 1); ++c)
        tokens_.emplace_back(escapeBase_ + 2 * octaves, 24, AdaptiveModel::Search::Linear);
    for (int o = 0; o < octaves; ++o)
        mantissa_.emplace_back(4);
}

void SignedIndexCoder::encode(RangeEncoder& enc, int value, int context) {
    AdaptiveModel& tokens = tokens_[size_t(context)];
    const int magnitude = std::abs(value);
    if (magnitude <= direct_) {
        tokens.encode(enc, tokenOf(value));
        return;
    }
    const int octave = octaveOf(magnitude);
    tokens.encode(enc, escapeBase_ + 2 * (octave - kFirstOctave) + (value < 0));
    const int rest = magnitude - (1 << octave);
    const int low = octave - 2;
    mantissa_[size_t(octave - kFirstOctave)].encode(enc, rest >> low);
    encodeRawBits(enc, uint32_t(rest) & ((1u << low) - 1), low);
}

bool SignedIndexCoder::decode(RangeDecoder& dec, int context, int& value) {
    value = 0;
    const int token = tokens_[size_t(context)].decode(dec);
    if (token < 0)
        return false;
    if (token < escapeBase_) {
        value = valueOf(token);
        return true;
    }
    const int octave = kFirstOctave + (token - escapeBase_) / 2;
    const bool negative = (token - escapeBase_) % 2 != 0;
    const int top = mantissa_[size_t(octave - kFirstOctave)].decode(dec);
    if (top < 0)
        return false;
    const int low = octave - 2;
    const int magnitude = (1 << octave) + (top << low) + int(decodeRawBits(dec, low));
    if (dec.failed() || magnitude > maxAbs_)
        return false;
    value = negative ? -magnitude : magnitude;
    return true;
}

} // namespace relume
