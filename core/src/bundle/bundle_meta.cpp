#include "bundle/bundle_meta.h"

#include "bundle/stream_method.h"
#include "relume/bundle_format.h"
#include "util/byte_io.h"

#include <zlib.h>

#include <cmath>
#include <cstring>

namespace relume::detail {

namespace {
// Revision 1: the Lloyd-Max streams in linear radiance. Revision 2 adds the method, the coded
// domain and the quality after the rates. Revision 3 (the rd methods) keeps revision 2's fields
// and deflates the sample table: the names front-coded, the directions' doubles byte plane by
// byte plane (a 1200-light grid's table: 52 KB as revision 2, about a third of it deflated).
// Revision 1 is still written when it says everything, revision 2 by profile paper.
constexpr uint32_t kMetaRevision = 3;
constexpr size_t kMaxName = 1024;

void putVarint(std::vector<uint8_t>& out, uint32_t v) {
    while (v >= 0x80) {
        out.push_back(uint8_t(v | 0x80));
        v >>= 7;
    }
    out.push_back(uint8_t(v));
}

// The sample table before deflation: per sample the length of the prefix it shares with the
// previous name and the rest of its name (varints, then the bytes), then the 3 * count
// direction components (x, y, z per sample) as 8 byte planes, the lowest byte of every value
// first.
std::vector<uint8_t> sampleTable(const Model& h) {
    std::vector<uint8_t> raw;
    const std::string* previous = nullptr;
    for (int i = 0; i < h.count; ++i) {
        const std::string& name = h.names[size_t(i)];
        size_t shared = 0;
        if (previous)
            while (shared < name.size() && shared < previous->size() &&
                   name[shared] == (*previous)[shared])
                ++shared;
        putVarint(raw, uint32_t(shared));
        putVarint(raw, uint32_t(name.size() - shared));
        raw.insert(raw.end(), name.begin() + std::ptrdiff_t(shared), name.end());
        previous = &name;
    }
    const size_t values = size_t(h.count) * 3, at = raw.size();
    raw.resize(at + values * 8);
    for (size_t v = 0; v < values; ++v) {
        uint64_t bits = 0;
        const double d = h.directions[v / 3][Eigen::Index(v % 3)];
        std::memcpy(&bits, &d, 8);
        for (size_t byte = 0; byte < 8; ++byte)
            raw[at + byte * values + v] = uint8_t(bits >> (8 * byte));
    }
    return raw;
}
} // namespace

std::vector<uint8_t> writeMeta(const Model& h, const BundleSettings& s) {
    ByteWriter w;
    const bool revision1 = s.method == 0 && h.domain == CodedDomain::Linear;
    const uint32_t revision = revision1 ? 1 : s.method == 0 ? 2 : kMetaRevision;
    w.u32(revision);
    w.u32(uint32_t(h.layout.width));
    w.u32(uint32_t(h.layout.height));
    w.u32(uint32_t(h.layout.block));
    w.u32(uint32_t(h.count));
    w.u32(uint32_t(h.k));
    w.u8(uint8_t(h.color));
    w.u8(uint8_t(h.transfer));
    w.u8(uint8_t(h.sourceFormat));
    w.u8(s.solver);
    w.u8(s.rankMode);
    w.f64(s.rates.eigen);
    w.f64(s.rates.coeff);
    w.f64(s.rates.mean);
    if (!revision1) {
        w.u8(s.method);
        w.u8(uint8_t(h.domain));
        w.f64(s.quality);
    }
    if (revision == 3) {
        const std::vector<uint8_t> raw = sampleTable(h);
        uLongf packedSize = compressBound(uLong(raw.size()));
        std::vector<uint8_t> packed(packedSize);
        if (compress2(packed.data(), &packedSize, raw.data(), uLong(raw.size()), 9) != Z_OK)
            packedSize = 0; // cannot happen with compressBound's room; caught by the reader
        packed.resize(packedSize);
        w.u32(uint32_t(raw.size()));
        w.blob(packed);
        return w.take();
    }
    for (int i = 0; i < h.count; ++i) {
        w.str(h.names[size_t(i)]);
        const auto& d = h.directions[size_t(i)];
        w.f64(d.x());
        w.f64(d.y());
        w.f64(d.z());
    }
    return w.take();
}

namespace {
constexpr uint8_t kInterpRevision = 1;
} // namespace

std::vector<uint8_t> writeInterp(const InterpolationParams& p) {
    ByteWriter w;
    w.u8(kInterpRevision);
    w.u8(uint8_t(p.kind));
    w.u8(uint8_t(p.trendTerms));
    w.u8(0); // reserved
    w.f64(p.width);
    w.f64(p.lambda);
    w.f64(p.looPiecewise);
    w.f64(p.looKernel);
    w.u32(uint32_t(p.blend.size()));
    for (uint8_t b : p.blend)
        w.u8(b);
    return w.take();
}

Status readInterp(std::span<const uint8_t> payload, InterpolationParams& out) {
    ByteReader r(payload);
    auto bad = [](const std::string& what) {
        return Status::error(ErrorCode::FormatError, "INTP chunk: " + what);
    };
    const uint8_t revision = r.u8();
    if (r.failed())
        return bad("empty");
    if (revision != kInterpRevision) {
        out = {}; // a later revision: this reader's default interpolation
        return Status::ok();
    }
    InterpolationParams p;
    const uint8_t kind = r.u8(), terms = r.u8();
    r.u8();
    p.width = r.f64();
    p.lambda = r.f64();
    p.looPiecewise = r.f64();
    p.looKernel = r.f64();
    const uint32_t shares = r.u32();
    if (r.failed() || r.remaining() != shares)
        return bad(std::to_string(payload.size()) + " bytes, expected 40 + the shares declared");
    p.blend.resize(shares);
    for (uint32_t i = 0; i < shares; ++i)
        p.blend[i] = r.u8();
    if (kind > 1)
        return bad("unknown kind " + std::to_string(kind));
    if (terms != 1 && terms != 4 && terms != 9 && terms != 16)
        return bad("trend terms " + std::to_string(terms) + " (1, 4, 9 or 16)");
    if (!std::isfinite(p.width) || p.width < 0 || p.width > 10)
        return bad("kernel width out of range");
    if (!std::isfinite(p.lambda) || p.lambda < 0 || p.lambda > 1e6)
        return bad("ridge out of range");
    p.kind = InterpolationParams::Kind(kind);
    p.trendTerms = terms;
    out = p;
    return Status::ok();
}

namespace {

bool getVarint(std::span<const uint8_t> in, size_t& at, uint32_t& v) {
    v = 0;
    for (int shift = 0; shift < 35; shift += 7) {
        if (at >= in.size())
            return false;
        const uint8_t b = in[at++];
        v |= uint32_t(b & 0x7f) << shift;
        if (!(b & 0x80))
            return shift < 28 || b < 16;
    }
    return false;
}

// Revision 3's inflated sample table (sampleTable above) into names and unit directions.
template <class Bad>
Status readSampleTable(std::span<const uint8_t> table, uint32_t count, Model& h, const Bad& bad) {
    size_t at = 0;
    for (uint32_t i = 0; i < count; ++i) {
        uint32_t shared = 0, rest = 0;
        if (!getVarint(table, at, shared) || !getVarint(table, at, rest))
            return bad("sample table: name " + std::to_string(i) + " truncated");
        const size_t before = i > 0 ? h.names[i - 1].size() : 0;
        if (shared > before || uint64_t(shared) + rest > kMaxName || rest > table.size() - at)
            return bad("sample table: name " + std::to_string(i) + " out of range");
        h.names[i] = (i > 0 ? h.names[i - 1].substr(0, shared) : std::string()) +
                     std::string(reinterpret_cast<const char*>(table.data() + at), rest);
        at += rest;
    }
    const size_t values = size_t(count) * 3;
    if (table.size() - at != values * 8)
        return bad("sample table: " + std::to_string(table.size() - at) +
                   " bytes of directions for " + std::to_string(count) + " samples");
    for (uint32_t i = 0; i < count; ++i) {
        double xyz[3];
        for (size_t c = 0; c < 3; ++c) {
            const size_t v = size_t(i) * 3 + c;
            uint64_t bits = 0;
            for (size_t byte = 0; byte < 8; ++byte)
                bits |= uint64_t(table[at + byte * values + v]) << (8 * byte);
            std::memcpy(&xyz[c], &bits, 8);
        }
        const double n = std::sqrt(xyz[0] * xyz[0] + xyz[1] * xyz[1] + xyz[2] * xyz[2]);
        if (!std::isfinite(n) || n < 1e-12)
            return bad("sample " + std::to_string(i) + " has an invalid direction");
        h.directions[i] = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]) / n;
    }
    return Status::ok();
}

} // namespace

Status readMeta(std::span<const uint8_t> payload, Model& h, BundleSettings& s) {
    ByteReader r(payload);
    auto bad = [](const std::string& what) {
        return Status::error(ErrorCode::FormatError, "META chunk: " + what);
    };
    const uint32_t revision = r.u32();
    if (!r.failed() && (revision < 1 || revision > kMetaRevision))
        return bad("unknown revision " + std::to_string(revision));
    const uint32_t width = r.u32(), height = r.u32(), block = r.u32(), count = r.u32(), k = r.u32();
    const uint8_t color = r.u8(), transfer = r.u8(), format = r.u8();
    s.solver = r.u8();
    s.rankMode = r.u8();
    s.rates.eigen = r.f64();
    s.rates.coeff = r.f64();
    s.rates.mean = r.f64();
    uint8_t domain = 0;
    s.method = 0;
    s.quality = 0;
    if (revision >= 2) {
        s.method = r.u8();
        domain = r.u8();
        s.quality = r.f64();
    }
    if (r.failed())
        return bad("truncated");
    if (width == 0 || height == 0 || width > uint32_t(bundle::kMaxSide) ||
        height > uint32_t(bundle::kMaxSide) || uint64_t(width) * height > bundle::kMaxPixels)
        return bad("image size " + std::to_string(width) + "x" + std::to_string(height) +
                   " out of range");
    if (block != 8 && block != 16 && block != 32)
        return bad("block size " + std::to_string(block) + " is not 8, 16 or 32");
    if (count == 0 || count > uint32_t(bundle::kMaxSamples))
        return bad("sample count " + std::to_string(count) + " out of range");
    if (k > uint32_t(bundle::kMaxK))
        return bad("k = " + std::to_string(k) + " out of range");
    if (color > 1 || transfer > 1 || format > 2 || s.rankMode > 1)
        return bad("unknown colour mode, transfer or sample format");
    if (s.method > kMaxStreamMethod)
        return bad("unknown coding method " + std::to_string(s.method) +
                   " (this build reads 0 to " + std::to_string(kMaxStreamMethod) + ")");
    if (domain > 2)
        return bad("unknown coded domain");
    if (s.method >= 1 && (!std::isfinite(s.quality) || s.quality < -100 || s.quality > 400))
        return bad("quality out of range");
    // Each sample needs at least 4 + 24 bytes (revision 3: 2 + 24 before deflation, and the
    // deflated table at least count / 1032 bytes): reject absurd counts before allocating.
    if (revision < 3 && uint64_t(count) * 28 > r.remaining())
        return bad("sample table truncated");
    std::vector<uint8_t> table;
    if (revision == 3) {
        const uint32_t rawSize = r.u32();
        const std::span<const uint8_t> packed = r.blob();
        if (r.failed())
            return bad("sample table truncated");
        const uint64_t least = uint64_t(count) * 26, most = uint64_t(count) * (10 + kMaxName + 24);
        if (rawSize < least || rawSize > most || uint64_t(packed.size()) * 1032 < rawSize)
            return bad("sample table of " + std::to_string(rawSize) + " bytes for " +
                       std::to_string(count) + " samples");
        table.resize(rawSize);
        uLongf got = rawSize;
        uLong used = uLong(packed.size());
        if (uncompress2(table.data(), &got, packed.data(), &used) != Z_OK || got != rawSize ||
            used != packed.size())
            return bad("sample table does not inflate to its " + std::to_string(rawSize) +
                       " bytes");
    }
    if (!std::isfinite(s.rates.eigen) || !std::isfinite(s.rates.coeff) ||
        !std::isfinite(s.rates.mean))
        return bad("non-finite rate");
    h.layout = BlockLayout(int(width), int(height), int(block));
    h.count = int(count);
    h.k = int(k);
    h.color = ColorMode(color);
    h.transfer = Transfer(transfer);
    h.domain = CodedDomain(domain);
    h.sourceFormat = SampleFormat(format);
    const uint64_t coeffs = uint64_t(count) * uint64_t(h.components()) * h.layout.count();
    if (coeffs > bundle::kMaxCoefficients)
        return bad("coefficient table too large");
    h.names.resize(count);
    h.directions.resize(count);
    if (revision == 3) {
        if (r.remaining() != 0)
            return bad("unexpected trailing bytes");
        RELUME_TRY(readSampleTable(table, count, h, bad));
        h.grid = detectGrid(h.directions);
        return Status::ok();
    }
    for (uint32_t i = 0; i < count; ++i) {
        h.names[i] = r.str(kMaxName);
        const double x = r.f64(), y = r.f64(), z = r.f64();
        if (r.failed())
            return bad("sample table truncated");
        const double n = std::sqrt(x * x + y * y + z * z);
        if (!std::isfinite(n) || n < 1e-12)
            return bad("sample " + std::to_string(i) + " has an invalid direction");
        h.directions[i] = Eigen::Vector3d(x, y, z) / n;
    }
    if (r.remaining() != 0)
        return bad("unexpected trailing bytes");
    h.grid = detectGrid(h.directions);
    return Status::ok();
}

std::vector<uint8_t> writeParts(const std::vector<std::vector<uint8_t>>& parts) {
    ByteWriter w;
    w.u32(uint32_t(parts.size()));
    for (const auto& p : parts)
        w.blob(p);
    return w.take();
}

Status readParts(std::span<const uint8_t> payload, size_t expected,
                 std::vector<std::span<const uint8_t>>& parts, const char* what) {
    ByteReader r(payload);
    const uint32_t n = r.u32();
    if (r.failed() || n != expected)
        return Status::error(ErrorCode::FormatError, std::string(what) + " chunk: expected " +
                                                         std::to_string(expected) +
                                                         " parts, found " + std::to_string(n));
    parts.clear();
    parts.reserve(n);
    for (uint32_t i = 0; i < n; ++i) {
        parts.push_back(r.blob());
        if (r.failed())
            return Status::error(ErrorCode::FormatError, std::string(what) + " chunk: part " +
                                                             std::to_string(i) + " truncated");
    }
    if (r.remaining() != 0)
        return Status::error(ErrorCode::FormatError,
                             std::string(what) + " chunk: unexpected trailing bytes");
    return Status::ok();
}

} // namespace relume::detail
