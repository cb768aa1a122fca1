// The stored form of a plane source's Lloyd-Max codebook: the lowest level as f32, then each
// gap to the next level as a power of two 2^(unitExp + k/16) with integer k >= 0, chosen in
// closed loop so errors do not accumulate (each level within ~2.2% of its gap). The k are
// coded in the plane's range-coded stream as differences from the previous k.
#pragma once

#include "codec/exp_golomb_model.h"

#include "codec/range_coder.h"
#include "relume/status.h"
#include "util/byte_io.h"

#include <cstdint>
#include <vector>

namespace relume {

struct PlaneCodebook {
    int count = 0;      // 0: not sent (zero); 1: constant; >= 2: coded indices
    bool exact = false; // levels stored as f32 (no lo, unitExp or steps)
    float lo = 0;       // the lowest level
    int unitExp = 0;
    std::vector<int> steps;    // k of gap i (between levels i and i + 1)
    std::vector<float> levels; // ascending, exactly as the decoder rebuilds them
};

inline constexpr int kMaxCodebookLevels = 4096;
// Largest level magnitude a decoder accepts: the inverse DCT of 64 such values stays finite.
inline constexpr double kMaxLevelMagnitude = 1e32;

// Rounds designed levels (ascending) to their stored form.
PlaneCodebook makePlaneCodebook(const std::vector<float>& designed);
// The designed levels (ascending, >= 2 distinct) stored exactly, as f32 in the header. For a
// source the rounding would distort: few exact values (a plane zero but for a highlight) or
// levels spanning many octaves (HDR).
PlaneCodebook makeExactPlaneCodebook(const std::vector<float>& designed);

// Header bytes: u16 count, bit 15 set for an exact codebook, then count x f32 levels;
// otherwise count >= 1: f32 lo; count >= 2: i8 unitExp.
void writeCodebookHeader(ByteWriter& out, const PlaneCodebook& book);
Status readCodebookHeader(ByteReader& in, int source, PlaneCodebook& book);

// The gap steps in the range-coded stream; decoding rebuilds levels. False on corrupt input.
void encodeCodebookSteps(RangeEncoder& enc, ExpGolombModel& model, const PlaneCodebook& book);
bool decodeCodebookSteps(RangeDecoder& dec, ExpGolombModel& model, PlaneCodebook& book);

// The model the steps are coded with (one per plane, shared by its sources).
ExpGolombModel makeCodebookStepModel();

} // namespace relume
