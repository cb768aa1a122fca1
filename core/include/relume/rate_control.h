// Rate control: ask for a quality or a size instead of knobs. One scalar q shifts the three
// rates together (R_B + q, R_A + q, mean + q); the PCA is computed once and reused by every
// trial. The search follows an RD model, not blind trial and error:
//  - target PSNR: display MSE D(q) = T + Q 2^(-2q) (truncation T, which rates cannot remove,
//    plus quantisation noise that falls 6 dB per bit), fitted to the trials so far and solved
//    for the target;
//  - target size: log(bytes) linear in q, fitted and solved the same way (secant).
#pragma once

#include "relume/encoder.h"

#include <cstdint>
#include <vector>

namespace relume {

struct RateTarget {
    enum class Kind { Psnr, Size } kind = Kind::Psnr;
    double value = 0; // dB, or bytes
};

struct RateTrial {
    double q = 0;    // rate shift in bits
    double psnr = 0; // dB (size searches evaluate only the final trial)
    uint64_t bytes = 0;
};

struct RateControlResult {
    EncodeResult result;     // the chosen encode, evaluated
    EncodeSettings settings; // its settings
    std::vector<RateTrial> trials;
    bool reached = false; // the target is met within tolerance
    std::string note;     // why not, when not reached
    // What the search changed of the settings given, for the caller to show: under the paper
    // profile, a rate outside kMinShiftedRate..kMaxShiftedRate, which every trial clamps.
    std::vector<std::string> warnings;
};

// The range every rate stays in while the paper profile's search shifts them (bits; the studio's
// sliders span the same).
constexpr double kMinShiftedRate = 0.25, kMaxShiftedRate = 12.0;

constexpr double kPsnrTolerance = 0.3;  // dB
constexpr double kSizeTolerance = 0.03; // fraction under the target

Result<RateControlResult> encodeToTarget(EncoderSession& session, const EncodeSettings& base,
                                         const RateTarget& target, const ProgressFn& progress = {});

} // namespace relume
