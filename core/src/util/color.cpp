// The sRGB transfer curve. linearToSrgb8 runs on every pixel of every decoded image, so it uses
// precomputed tables instead of pow(): a bucket table gives the code at the start of a 1/65536
// wide bucket of linear values, and one comparison against the exact decision threshold of the
// next code finishes the job (a bucket never spans two thresholds: the narrowest code step in
// linear values is ~3e-4, the buckets ~1.5e-5). Same answer every call, on every thread.
#include "relume/color.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace relume {

namespace {

double srgbToLinearD(double v) {
    return v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
}

constexpr int kBuckets = 65536;

struct Srgb8Tables {
    // threshold[k] (k = 1..255): the smallest linear value encoded as code k, i.e. the linear
    // value of the sRGB level (k - 0.5) / 255. threshold[256] is a sentinel above 1.
    std::array<float, 257> threshold{};
    std::array<uint8_t, kBuckets + 1> bucketCode{};

    Srgb8Tables() {
        threshold[0] = 0.0f;
        for (int k = 1; k < 256; ++k)
            threshold[k] = float(srgbToLinearD((k - 0.5) / 255.0));
        threshold[256] = 2.0f;
        int code = 0;
        for (int b = 0; b <= kBuckets; ++b) {
            const float start = float(b) / float(kBuckets);
            while (code < 255 && start >= threshold[code + 1])
                ++code;
            bucketCode[b] = uint8_t(code);
        }
    }
};

const Srgb8Tables& srgb8Tables() {
    static const Srgb8Tables tables; // thread-safe initialisation (C++11 static local)
    return tables;
}

} // namespace

float srgbToLinear(float v) {
    if (!(v > 0.0f)) // also catches NaN
        return 0.0f;
    if (v >= 1.0f)
        return 1.0f;
    return float(srgbToLinearD(v));
}

float linearToSrgb(float v) {
    if (!(v > 0.0f))
        return 0.0f;
    if (v >= 1.0f)
        return 1.0f;
    return v <= 0.0031308f ? 12.92f * v : float(1.055 * std::pow(double(v), 1.0 / 2.4) - 0.055);
}

uint8_t linearToSrgb8(float v) {
    if (!(v > 0.0f))
        return 0;
    if (v >= 1.0f)
        return 255;
    const Srgb8Tables& t = srgb8Tables();
    const int bucket = int(v * float(kBuckets)); // floor: v in (0, 1)
    int code = t.bucketCode[bucket];
    if (v >= t.threshold[code + 1])
        ++code;
    return uint8_t(code);
}

uint8_t linearTo8(float v) {
    if (!(v > 0.0f))
        return 0;
    if (v >= 1.0f)
        return 255;
    return uint8_t(int(v * 255.0f + 0.5f));
}

} // namespace relume

namespace relume {

namespace {
// Log domain: (log2(x + eps) - log2(eps)) / 16, eps = 2^-12: 0 -> 0, 1 -> ~0.75, 16 -> ~1.
constexpr double kLogEps = 1.0 / 4096.0;
constexpr double kLogStops = 16.0;
} // namespace

// srgbToLinear on [0, 1] through 4096 segments, linearly interpolated: within ~2e-8 of the
// curve (below float precision near 1), at a fraction of pow()'s cost. Every rebuilt image of a
// stored-domain model goes through it.
struct SrgbToLinearTable {
    static constexpr int kSegments = 4096;
    std::array<float, kSegments + 2> v{};
    SrgbToLinearTable() {
        for (int i = 0; i <= kSegments; ++i)
            v[size_t(i)] = float(srgbToLinearD(double(i) / kSegments));
        v[kSegments + 1] = v[kSegments];
    }
    float operator()(float x) const {
        if (x >= 1.0f)
            return 1.0f;
        const float f = x * float(kSegments);
        const int i = int(f);
        const float t = f - float(i);
        return v[size_t(i)] + t * (v[size_t(i) + 1] - v[size_t(i)]);
    }
};

float domainToLinear(CodedDomain domain, Transfer transfer, float v) {
    if (!(v > 0.0f)) // a negative lobe (or NaN) is no light
        return 0.0f;
    switch (domain) {
    case CodedDomain::Linear:
        return v;
    case CodedDomain::Stored: {
        static const SrgbToLinearTable table;
        return transfer == Transfer::SRGB ? table(v) : v;
    }
    case CodedDomain::Log:
        return float(std::exp2(double(v) * kLogStops + std::log2(kLogEps)) - kLogEps);
    }
    return v;
}

float linearToDomain(CodedDomain domain, Transfer transfer, float v) {
    switch (domain) {
    case CodedDomain::Linear:
        return v;
    case CodedDomain::Stored:
        return transfer == Transfer::SRGB ? linearToSrgb(v) : v;
    case CodedDomain::Log:
        return float((std::log2(std::max(double(v), 0.0) + kLogEps) - std::log2(kLogEps)) /
                     kLogStops);
    }
    return v;
}

CodedDomain defaultDomain(SampleFormat format) {
    return format == SampleFormat::Float ? CodedDomain::Log : CodedDomain::Stored;
}

const char* codedDomainName(CodedDomain d) {
    switch (d) {
    case CodedDomain::Linear:
        return "linear";
    case CodedDomain::Stored:
        return "stored";
    case CodedDomain::Log:
        return "log";
    }
    return "?";
}

bool parseCodedDomain(const char* name, CodedDomain& out) {
    const std::string n = name ? name : "";
    if (n == "linear")
        out = CodedDomain::Linear;
    else if (n == "stored")
        out = CodedDomain::Stored;
    else if (n == "log")
        out = CodedDomain::Log;
    else
        return false;
    return true;
}

} // namespace relume
