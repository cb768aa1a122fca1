#include "codec/plane_codebook.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace relume {

namespace {

constexpr int kStepsPerOctave = 16;
constexpr int kMaxStep = 256 * kStepsPerOctave; // gaps up to 2^256 units: beyond any float
constexpr int kMinUnitExp = -128, kMaxUnitExp = 127;

// 2^(j/16), written out so that every platform rebuilds the same levels.
constexpr double kOctaveFraction[kStepsPerOctave] = {
    1,
    1.0442737824274138,
    1.0905077326652577,
    1.1387886347566916,
    1.189207115002721,
    1.241857812073484,
    1.2968395546510096,
    1.3542555469368927,
    1.4142135623730951,
    1.4768261459394993,
    1.5422108254079407,
    1.6104903319492543,
    1.681792830507429,
    1.7562521603732995,
    1.8340080864093424,
    1.9152065613971474,
};

double gapValue(int unitExp, int step) {
    return std::ldexp(kOctaveFraction[step % kStepsPerOctave], unitExp + step / kStepsPerOctave);
}

} // namespace

PlaneCodebook makePlaneCodebook(const std::vector<float>& designed) {
    PlaneCodebook book;
    if (designed.empty())
        return book;
    book.lo = designed.front();
    book.count = int(designed.size());
    double minGap = 0;
    for (size_t i = 1; i < designed.size(); ++i) {
        const double gap = double(designed[i]) - designed[i - 1];
        if (gap > 0 && (minGap == 0 || gap < minGap))
            minGap = gap;
    }
    if (book.count == 1 || !(minGap > 0)) {
        book.count = 1; // every level the same value
        book.levels = {book.lo};
        return book;
    }
    int exponent = 0;
    std::frexp(minGap, &exponent); // minGap = m 2^exponent, m in [0.5, 1)
    book.unitExp = std::clamp(exponent - 1, kMinUnitExp, kMaxUnitExp);
    const double unit = std::ldexp(1.0, book.unitExp);

    book.levels.assign(size_t(book.count), book.lo);
    double at = book.lo;
    for (size_t i = 1; i < designed.size(); ++i) {
        const double target = double(designed[i]) - at;
        int step = 0;
        if (target > unit)
            step = std::clamp(int(std::lround(kStepsPerOctave * std::log2(target / unit))), 0,
                              kMaxStep);
        book.steps.push_back(step);
        at += gapValue(book.unitExp, step);
        book.levels[i] = float(at);
    }
    return book;
}

PlaneCodebook makeExactPlaneCodebook(const std::vector<float>& designed) {
    PlaneCodebook book;
    book.count = int(designed.size());
    book.exact = true;
    book.lo = designed.empty() ? 0.0f : designed.front();
    book.levels = designed;
    return book;
}

namespace {
constexpr uint16_t kExactFlag = 0x8000;
}

void writeCodebookHeader(ByteWriter& out, const PlaneCodebook& book) {
    if (book.exact) {
        out.u16(uint16_t(uint16_t(book.count) | kExactFlag));
        for (float v : book.levels)
            out.f32(v);
        return;
    }
    out.u16(uint16_t(book.count));
    if (book.count >= 1)
        out.f32(book.lo);
    if (book.count >= 2)
        out.u8(uint8_t(int8_t(book.unitExp)));
}

Status readCodebookHeader(ByteReader& in, int source, PlaneCodebook& book) {
    auto bad = [&](const std::string& what) {
        return Status::error(ErrorCode::FormatError,
                             "plane: source " + std::to_string(source) + ": " + what);
    };
    book = {};
    book.count = in.u16();
    if (in.failed())
        return bad("truncated codebook header");
    book.exact = (book.count & kExactFlag) != 0;
    book.count &= ~int(kExactFlag);
    if (book.exact) {
        if (book.count < 2 || book.count > kMaxCodebookLevels)
            return bad("exact codebook of " + std::to_string(book.count) + " levels");
        book.levels.resize(size_t(book.count));
        for (float& v : book.levels)
            v = in.f32();
        if (in.failed())
            return bad("truncated codebook header");
        for (float v : book.levels)
            if (!(std::abs(v) <= kMaxLevelMagnitude))
                return bad("a level is not a finite number of at most 1e32");
        if (!std::is_sorted(book.levels.begin(), book.levels.end()))
            return bad("exact levels are not ascending");
        book.lo = book.levels.front();
        return Status::ok();
    }
    if (book.count > kMaxCodebookLevels)
        return bad(std::to_string(book.count) + " levels (at most " +
                   std::to_string(kMaxCodebookLevels) + ")");
    if (book.count >= 1) {
        book.lo = in.f32();
        if (!(std::abs(book.lo) <= kMaxLevelMagnitude))
            return bad("lowest level is not a finite number of at most 1e32");
    }
    if (book.count >= 2)
        book.unitExp = int8_t(in.u8());
    if (in.failed())
        return bad("truncated codebook header");
    if (book.count == 1)
        book.levels = {book.lo};
    return Status::ok();
}

ExpGolombModel makeCodebookStepModel() {
    // Differences of steps lie in [-kMaxStep, kMaxStep]: zigzag below 2^14.
    return ExpGolombModel(15, 1);
}

void encodeCodebookSteps(RangeEncoder& enc, ExpGolombModel& model, const PlaneCodebook& book) {
    if (book.exact)
        return;
    int previous = 0;
    for (int step : book.steps) {
        model.encodeSigned(enc, step - previous);
        previous = step;
    }
}

bool decodeCodebookSteps(RangeDecoder& dec, ExpGolombModel& model, PlaneCodebook& book) {
    if (book.count < 2 || book.exact)
        return true;
    book.levels.assign(size_t(book.count), book.lo);
    book.steps.clear();
    double at = book.lo;
    int previous = 0;
    for (int i = 1; i < book.count; ++i) {
        const int step = previous + model.decodeSigned(dec);
        if (dec.failed() || step < 0 || step > kMaxStep)
            return false;
        previous = step;
        book.steps.push_back(step);
        at += gapValue(book.unitExp, step);
        book.levels[size_t(i)] = float(at);
        if (!(std::abs(book.levels[size_t(i)]) <= kMaxLevelMagnitude))
            return false;
    }
    return true;
}

} // namespace relume
