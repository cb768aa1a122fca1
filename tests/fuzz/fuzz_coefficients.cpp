// libFuzzer target: decodeCoefficients, the paper profile's reader of a whole coefficient table.
// (The bundle's COEF chunk reads each component's table with decodeCoefficientsInto, which
// shares the stream and its checks; fuzz_bundle reaches that one through the bundle reader.)
// Input: u16 samples, u16 sources, u16 blocks (little-endian), then the coded table
// (CODED_STREAMS.md 3).
#include "fuzz_util.h"

#include "codec/coefficient_codec.h"

using namespace relume;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 6)
        return 0;
    const int samples = data[0] | data[1] << 8, sources = data[2] | data[3] << 8,
              blocks = data[4] | data[5] << 8;
    if (uint64_t(samples) * uint64_t(sources) * uint64_t(blocks) > (uint64_t(1) << 20))
        return 0; // valid but slow to fuzz
    ByteReader in(data + 6, size - 6);
    std::vector<float> coeff;
    const Status s = decodeCoefficients(in, samples, sources, blocks, 1, coeff);
    if (s.isOk() && (coeff.size() != size_t(samples) * sources * blocks || !fuzz::allFinite(coeff)))
        __builtin_trap(); // a table that decodes must be complete and finite
    return 0;
}
