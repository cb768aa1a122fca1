// META's method byte names the coder of the MEAN, EIGN and COEF chunks (BUNDLE_FORMAT.md, "Stream
// methods"): the seam for the quantiser and the entropy coder. A new coder is a new method value
// and an entry in the methods table of bundle.cpp (its encoder writes the byte), with no new
// bundle version: a reader that does not know the method refuses the bundle and says which.
#pragma once

#include <cstdint>

namespace relume::detail {

enum StreamMethod : uint8_t {
    kMethodLloydMax = 0,     // profile paper: Lloyd-Max planes, uniform coefficients
    kMethodRd = 1,           // profile rd: dead-zone quantisers with context models
    kMethodRdModes = 2,      // rd with block modes (the MODE chunk)
    kMethodRdLightBasis = 3, // rd with the light basis (the LBAS chunk; MODE where needed)
    // Methods 1-3 with the eigenimages as plane sets (one EIGN stream per channel, models shared
    // by its planes): what the encoder writes.
    kMethodRdSets = 4,
    kMethodRdSetsModes = 5,
    kMethodRdSetsLightBasis = 6,
    // Methods 4-6 with plane coder 3 (finer contexts, adaptive escape lengths, the DC predicted
    // across sample blocks): what the encoder writes.
    kMethodRdSets3 = 7,
    kMethodRdSets3Modes = 8,
    kMethodRdSets3LightBasis = 9,
    // Methods 7-8 with the coefficients' coder 2 (rd_codec.h, LightPath): what the encoder
    // writes where that coder costs less. (With the LBAS chunk the columns are transform-coded,
    // which coder 2 does not change: method 9.)
    kMethodRdSets3Coef2 = 10,
    kMethodRdSets3Coef2Modes = 11,
};
constexpr uint8_t kMaxStreamMethod = kMethodRdSets3Coef2Modes;

// The rd method's chunks (1: none, 2: MODE, 3: LBAS) and whether its eigenimages are plane sets.
constexpr int rdChunkMethod(int method) {
    return method > kMethodRdSets3LightBasis  ? method - 9
           : method > kMethodRdSetsLightBasis ? method - 6
           : method > kMethodRdLightBasis     ? method - 3
                                              : method;
}
constexpr bool rdPlaneSets(int method) {
    return method > kMethodRdLightBasis;
}
// The eigenimages' coder: 1 (one stream per plane), 2 or 3 (plane sets; rd_codec.h).
constexpr int rdEigenCoder(int method) {
    return method > kMethodRdSetsLightBasis ? 3 : method > kMethodRdLightBasis ? 2 : 1;
}
// The coefficients' coder: 2 for methods 10-11, else 1 (rd_codec.h, LightPath::coder).
constexpr int rdCoefficientCoder(int method) {
    return method > kMethodRdSets3LightBasis ? 2 : 1;
}

} // namespace relume::detail
