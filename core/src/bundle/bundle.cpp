#include "relume/bundle.h"

#include "bundle/bundle_meta.h"
#include "bundle/format_error.h"
#include "bundle/stream_method.h"
#include "codec/coefficient_codec.h"
#include "codec/masked_layout.h"
#include "codec/plane_codec.h"
#include "encode/encoder_rd.h"
#include "relume/bundle_format.h"
#include "relume/file_util.h"
#include "relume/parallel.h"
#include "util/byte_io.h"
#include "util/fresh_memory.h"
#include "util/memory_budget.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <mutex>
#include <new>

namespace relume {

namespace {

std::string tagName(uint32_t tag) {
    std::string s;
    for (int i = 0; i < 4; ++i) {
        const char c = char((tag >> (8 * i)) & 0xff);
        s += (c >= 32 && c < 127) ? c : '?';
    }
    return s;
}

const Chunk* findChunk(const std::vector<Chunk>& chunks, uint32_t tag) {
    for (const auto& c : chunks)
        if (c.tag == tag)
            return &c;
    return nullptr;
}

struct ZeroedArray {
    std::vector<float>* array;
    size_t size;
};

// Sizes every array to its count of zeros, in parallel, in prepared fresh memory
// (util/fresh_memory.h): a decoded model is a few hundred MB written once.
void allocateZeroed(std::vector<ZeroedArray> arrays, int threads) {
    std::sort(arrays.begin(), arrays.end(),
              [](const ZeroedArray& a, const ZeroedArray& b) { return a.size > b.size; });
    // Two jobs: the largest array, and all the others.
    const int n = int(arrays.size());
    parallelFor(std::min(n, 2), threads, [&](int job, int) {
        const int first = job == 0 ? 0 : 1, last = job == 0 ? 1 : n;
        for (int i = first; i < last; ++i)
            detail::assignZeroed(*arrays[size_t(i)].array, arrays[size_t(i)].size);
    });
}

} // namespace

std::vector<uint8_t> writeChunks(const std::vector<Chunk>& chunks) {
    ByteWriter w;
    w.bytes(bundle::kMagic);
    w.u32(bundle::kVersion);
    w.u32(uint32_t(chunks.size()));
    w.u32(crc32(w.buffer().data(), w.size()));
    for (const auto& c : chunks) {
        w.u32(c.tag);
        w.u64(c.payload.size());
        w.bytes(c.payload);
        w.u32(crc32(c.payload.data(), c.payload.size()));
    }
    return w.take();
}

Result<std::vector<Chunk>> readChunks(const uint8_t* data, size_t size) {
    if (size < bundle::kHeaderSize)
        return formatError("not a Relume bundle: file too short (" + std::to_string(size) +
                           " bytes)");
    if (std::memcmp(data, bundle::kMagic, sizeof(bundle::kMagic)) != 0)
        return formatError("not a Relume bundle: bad magic");
    ByteReader r(data, size);
    r.skip(sizeof(bundle::kMagic));
    const uint32_t version = r.u32();
    const uint32_t count = r.u32();
    const uint32_t headerCrc = r.u32();
    if (crc32(data, 16) != headerCrc)
        return formatError("bundle header checksum mismatch");
    if (version != bundle::kVersion)
        return formatError("unsupported bundle version " + std::to_string(version) +
                           " (this build reads version " + std::to_string(bundle::kVersion) + ")");
    if (count == 0 || count > bundle::kMaxChunks)
        return formatError("bundle declares " + std::to_string(count) + " chunks");
    std::vector<Chunk> chunks;
    for (uint32_t i = 0; i < count; ++i) {
        const uint32_t t = r.u32();
        const uint64_t n = r.u64();
        if (r.failed())
            return formatError("bundle truncated in the header of chunk " + std::to_string(i));
        if (n > r.remaining() || r.remaining() - n < 4)
            return formatError("bundle truncated: chunk " + tagName(t) + " declares " +
                               std::to_string(n) + " bytes, " + std::to_string(r.remaining()) +
                               " remain");
        const uint8_t* p = data + r.position();
        Chunk c;
        c.tag = t;
        c.payload.assign(p, p + n);
        r.skip(size_t(n));
        const uint32_t crc = r.u32();
        if (crc32(c.payload.data(), c.payload.size()) != crc)
            return formatError("checksum mismatch in chunk " + tagName(t));
        chunks.push_back(std::move(c));
    }
    if (r.remaining() != 0)
        return formatError("unexpected " + std::to_string(r.remaining()) +
                           " bytes after the last chunk");
    return chunks;
}

namespace {

Status readHeader(const std::vector<Chunk>& chunks, Model& header, BundleSettings& settings) {
    const Chunk* meta = findChunk(chunks, bundle::kTagMeta);
    if (!meta)
        return formatError("bundle has no META chunk");
    RELUME_TRY(detail::readMeta(meta->payload, header, settings));
    // Optional: without it, the piecewise interpolation (bundles written before it existed).
    if (const Chunk* interp = findChunk(chunks, bundle::kTagInterp))
        RELUME_TRY(detail::readInterp(interp->payload, header.interpolation));
    return Status::ok();
}

} // namespace

Result<BundleInfo> readBundleInfo(const std::vector<uint8_t>& bytes) {
    auto chunks = readChunks(bytes.data(), bytes.size());
    if (!chunks)
        return chunks.status();
    BundleInfo info;
    RELUME_TRY(readHeader(*chunks, info.header, info.settings));
    info.fileBytes = bytes.size();
    if (const Chunk* rank = findChunk(*chunks, bundle::kTagRank))
        if (rank->payload.size() == size_t(info.header.groups()) * info.header.layout.count())
            info.header.rank = rank->payload;
    for (const auto& c : *chunks)
        info.chunkBytes.emplace_back(tagName(c.tag), c.payload.size());
    return info;
}

namespace {

// The RANK chunk, when present: one rank per block and group, none above k.
Status readRanks(const std::vector<Chunk>& chunks, Model& m) {
    const Chunk* rank = findChunk(chunks, bundle::kTagRank);
    if (!rank)
        return Status::ok();
    const size_t units = size_t(m.groups()) * m.layout.count();
    if (rank->payload.size() != units)
        return formatError("RANK chunk: " + std::to_string(rank->payload.size()) + " entries for " +
                           std::to_string(units) + " blocks");
    for (uint8_t r : rank->payload)
        if (r > m.k)
            return formatError("RANK chunk: rank " + std::to_string(r) +
                               " exceeds k = " + std::to_string(m.k));
    m.rank = rank->payload;
    return Status::ok();
}

// META's sizes are believed only as far as the memory they ask for exists: a tiny file may
// legitimately declare a huge constant image, but no decode should die of std::bad_alloc.
Status checkDecodeMemory(const Model& m, int threads) {
    const size_t ps = m.planeSize();
    const int nc = m.components();
    const double planes = double(ps) * 3.0 * (1 + nc);
    const double coeffs = double(m.count) * nc * m.layout.count();
    // YCrCb and RGB copies of every plane, the coefficients, one packed plane per thread.
    const double need =
        4.0 * (2.0 * planes + coeffs + double(ps) * std::max(1, resolveThreads(threads)));
    return detail::checkAllocation(need >= 1.8e19 ? UINT64_MAX : uint64_t(need),
                                   "decoding this bundle (a " + std::to_string(m.layout.width) +
                                       "x" + std::to_string(m.layout.height) + " image, " +
                                       std::to_string(nc) + " components, " +
                                       std::to_string(m.count) + " light samples)");
}

// The model's arrays, zero-filled: the largest on one thread, the rest on the other.
// A packed model (packedAt laid out already) gets no full eigenimage planes.
void allocateModel(Model& m, int threads) {
    const size_t ps = m.planeSize();
    const int nc = m.components();
    const size_t planes = m.packed() ? 0 : ps * 3 * size_t(nc);
    allocateZeroed({{&m.coeff, size_t(m.count) * nc * m.layout.count()},
                    {&m.eigenYcc, planes},
                    {&m.eigenRgb, planes},
                    {&m.meanYcc, ps * 3},
                    {&m.meanRgb, ps * 3}},
                   threads);
}

// The chunks a stream method reads: MEAN, EIGN and COEF, and the optional MODE and LBAS.
struct StreamChunks {
    const Chunk& mean;
    const Chunk& eigen;
    const Chunk& coeff;
    const Chunk* mode;
    const Chunk* basis;
};

// Methods 1-3 (profile rd): the streams of encoder_rd.h.
Status decodeRdChunks(const StreamChunks& in, const BundleSettings& settings, Model& m,
                      int threads) {
    m.codedStep = float(detail::rdBaseStep(settings.quality)); // the deblocking filter's scale
    allocateModel(m, threads);
    // Method 2: rd with block modes, whose MODE chunk an older reader (method 1 only) would
    // not know it needs: it refuses the method instead of decoding the wrong images. Method
    // 3: rd with the light basis (LBAS), MODE where a block needs it. Methods 4-6: methods 1-3
    // with the eigenimages coded as plane sets (one stream per channel). Methods 10-11: methods
    // 7-8 with the coefficients' coder 2.
    const Chunk* mode = in.mode;
    const Chunk* basis = in.basis;
    const int method = int(settings.method), chunks = detail::rdChunkMethod(method);
    const std::string name = std::to_string(method);
    if (chunks < 3 && (chunks == 2) != (mode != nullptr))
        return formatError(mode ? "MODE chunk in a bundle of method " + name
                                : "bundle of method " + name + " lacks its MODE chunk");
    if ((chunks == 3) != (basis != nullptr))
        return formatError(basis ? "LBAS chunk in a bundle of method " + name
                                 : "bundle of method " + name + " lacks its LBAS chunk");
    auto payload = [](const Chunk* c) {
        return c ? std::span<const uint8_t>(c->payload) : std::span<const uint8_t>();
    };
    RELUME_TRY(detail::decodeRdStreams(
        m, settings.quality, in.mean.payload, in.eigen.payload, in.coeff.payload, payload(mode),
        payload(basis), detail::rdEigenCoder(method), threads, detail::rdCoefficientCoder(method)));
    m.buildRgb(threads);
    return Status::ok();
}

// Where each plane's coded blocks go: the mean's 3 planes whole, then 3 planes per component
// over the tiles that keep it.
std::vector<detail::PackedPlane> planeLayouts(const Model& m, const std::vector<uint8_t>& ranks) {
    std::vector<int> all(size_t(m.layout.count()));
    for (int b = 0; b < m.layout.count(); ++b)
        all[size_t(b)] = b;
    std::vector<detail::PackedPlane> layouts(3, detail::packLayout(m.layout, all));
    for (int c = 0; c < m.components(); ++c)
        layouts.insert(layouts.end(), 3,
                       detail::packLayout(m.layout, detail::activeTiles(m, ranks, c)));
    return layouts;
}

// Method 0 (profile paper): the plane and coefficient streams of CODED_STREAMS.md.
Status decodePaperChunks(const StreamChunks& in, const BundleSettings&, Model& m, int threads) {
    const Chunk& mean = in.mean;
    const Chunk& eigen = in.eigen;
    const Chunk& coeff = in.coeff;
    const size_t ps = m.planeSize();
    const int nc = m.components();
    std::vector<std::span<const uint8_t>> meanParts, eigenParts;
    RELUME_TRY(detail::readParts(mean.payload, 3, meanParts, "MEAN"));
    RELUME_TRY(detail::readParts(eigen.payload, size_t(nc) * 3, eigenParts, "EIGN"));

    // Without a RANK chunk every block keeps k components.
    const std::vector<uint8_t> ranks =
        m.rank.empty() ? std::vector<uint8_t>(size_t(m.groups()) * m.layout.count(), uint8_t(m.k))
                       : m.rank;
    const std::vector<detail::PackedPlane> layouts = planeLayouts(m, ranks);
    allocateModel(m, threads);

    // Planes and coefficient components are independent streams: decode them all in parallel,
    // the costliest first (cost ~ coded bytes; a coefficient byte holds more symbols). Each
    // plane's 8x8 blocks go straight to their place in the full plane (a packed plane's blocks
    // to the tiles that keep the component; its zero padding is dropped), each component's
    // coefficients straight into the model's table (blocks that drop it stay 0). Errors: a
    // plane's before the coefficients', the first of each kind.
    std::vector<std::span<const uint8_t>> coeffParts;
    const Status coeffPartsStatus =
        detail::readParts(coeff.payload, size_t(nc), coeffParts, "COEF");
    std::mutex errorMutex;
    Status planeError, coeffError;
    std::atomic<bool> failed{false};
    auto fail = [&](Status& slot, const Status& s) {
        std::lock_guard lock(errorMutex);
        if (slot)
            slot = s;
        failed = true;
    };
    const int pw = m.layout.paddedWidth;
    const int planes = 3 + nc * 3;
    auto decodePlaneJob = [&](int i) {
        std::span<const uint8_t> part = i < 3 ? meanParts[size_t(i)] : eigenParts[size_t(i - 3)];
        float* out =
            i < 3 ? m.meanYcc.data() + size_t(i) * ps : m.eigenYcc.data() + size_t(i - 3) * ps;
        const detail::PackedPlane& pk = layouts[size_t(i)];
        auto error = [&](const Status& s) {
            fail(planeError,
                 Status::error(s.code(), std::string(i < 3 ? "MEAN" : "EIGN") + " plane " +
                                             std::to_string(i < 3 ? i : i - 3) + ": " +
                                             s.message()));
        };
        if (pk.width == 0) {
            if (!part.empty())
                error(formatError("data for a component no block keeps"));
            return;
        }
        ByteReader r(part);
        Status s;
        if (pk.identity) {
            s = decodePlane(r, pk.width, pk.height, out);
        } else {
            const int dctW = pw / 8;
            std::vector<ptrdiff_t> offsets(pk.dctBlocks.size());
            for (size_t b = 0; b < offsets.size(); ++b) {
                const int d = pk.dctBlocks[b];
                offsets[b] = ptrdiff_t(size_t(d / dctW) * 8 * size_t(pw) + size_t(d % dctW) * 8);
            }
            s = decodePlaneBlocks(r, pk.width, pk.height, offsets, size_t(pw), out);
        }
        if (s && r.remaining() != 0)
            s = formatError("trailing bytes after a coded plane");
        if (!s)
            error(s);
    };
    const int blocks = m.layout.count();
    auto decodeCoeffJob = [&](int c) {
        const std::vector<int> tiles = detail::activeTiles(m, ranks, c);
        const std::string name = "COEF component " + std::to_string(c) + ": ";
        if (tiles.empty()) {
            if (!coeffParts[size_t(c)].empty())
                fail(coeffError, formatError(name + "data for a component no block keeps"));
            return;
        }
        std::vector<size_t> offsets(tiles.size());
        for (size_t j = 0; j < tiles.size(); ++j)
            offsets[j] = size_t(c) * blocks + size_t(tiles[j]);
        ByteReader r(coeffParts[size_t(c)]);
        Status s = decodeCoefficientsInto(r, m.count, offsets, size_t(nc) * blocks, m.coeff.data());
        if (s && r.remaining() != 0)
            s = formatError("trailing bytes or wrong size");
        if (!s)
            fail(coeffError, Status::error(s.code(), name + s.message()));
    };
    struct Job {
        double cost;
        int index; // < planes: a plane; else a coefficient component
    };
    std::vector<Job> jobs;
    for (int i = 0; i < planes; ++i)
        jobs.push_back(
            {double(i < 3 ? meanParts[size_t(i)].size() : eigenParts[size_t(i - 3)].size()), i});
    if (coeffPartsStatus)
        for (int c = 0; c < nc; ++c)
            jobs.push_back({1.6 * double(coeffParts[size_t(c)].size()), planes + c});
    std::stable_sort(jobs.begin(), jobs.end(),
                     [](const Job& a, const Job& b) { return a.cost > b.cost; });
    parallelFor(int(jobs.size()), threads, [&](int j, int) {
        if (failed)
            return;
        const int i = jobs[size_t(j)].index;
        if (i < planes)
            decodePlaneJob(i);
        else
            decodeCoeffJob(i - planes);
    });
    if (!planeError)
        return planeError;
    RELUME_TRY(coeffPartsStatus);
    if (!coeffError)
        return coeffError;
    m.buildRgb(threads);
    return Status::ok();
}

// The stream methods this build reads, by META's method byte (bundle_meta.h): the seam where
// a new quantiser or entropy coder plugs in.
struct StreamMethodEntry {
    uint8_t method;
    bool mixedOnly; // codes mixed channels only
    bool packs;     // can decode into a packed model (ModelPlanes::Packed)
    Status (*decode)(const StreamChunks&, const BundleSettings&, Model&, int threads);
};
constexpr StreamMethodEntry kStreamMethods[] = {
    {detail::kMethodLloydMax, false, false, decodePaperChunks},
    {detail::kMethodRd, true, true, decodeRdChunks},
    {detail::kMethodRdModes, true, true, decodeRdChunks},
    {detail::kMethodRdLightBasis, true, true, decodeRdChunks},
    {detail::kMethodRdSets, true, true, decodeRdChunks},
    {detail::kMethodRdSetsModes, true, true, decodeRdChunks},
    {detail::kMethodRdSetsLightBasis, true, true, decodeRdChunks},
    {detail::kMethodRdSets3, true, true, decodeRdChunks},
    {detail::kMethodRdSets3Modes, true, true, decodeRdChunks},
    {detail::kMethodRdSets3LightBasis, true, true, decodeRdChunks},
    {detail::kMethodRdSets3Coef2, true, true, decodeRdChunks},
    {detail::kMethodRdSets3Coef2Modes, true, true, decodeRdChunks},
};

const StreamMethodEntry* findStreamMethod(uint8_t method) {
    for (const StreamMethodEntry& e : kStreamMethods)
        if (e.method == method)
            return &e;
    return nullptr;
}

Result<Model> decodeChunks(const std::vector<uint8_t>& bytes, int threads, ModelPlanes planes) {
    auto chunks = readChunks(bytes.data(), bytes.size());
    if (!chunks)
        return chunks.status();
    Model m;
    BundleSettings settings;
    RELUME_TRY(readHeader(*chunks, m, settings));
    const Chunk* mean = findChunk(*chunks, bundle::kTagMean);
    const Chunk* eigen = findChunk(*chunks, bundle::kTagEigen);
    const Chunk* coeff = findChunk(*chunks, bundle::kTagCoeff);
    if (!mean || !eigen || !coeff)
        return formatError("bundle lacks a MEAN, EIGN or COEF chunk");
    RELUME_TRY(readRanks(*chunks, m));
    RELUME_TRY(checkDecodeMemory(m, threads));
    const StreamMethodEntry* method = findStreamMethod(settings.method);
    if (!method) // readMeta refuses it first
        return formatError("unknown coding method " + std::to_string(settings.method));
    if (method->mixedOnly && m.color != ColorMode::Mixed)
        return formatError("META chunk: the rd method codes mixed channels only");
    const StreamChunks in{*mean, *eigen, *coeff, findChunk(*chunks, bundle::kTagMode),
                          findChunk(*chunks, bundle::kTagLightBasis)};
    if (planes == ModelPlanes::Packed && method->packs)
        m.allocatePacked(); // profile paper's streams decode into full planes
    RELUME_TRY(method->decode(in, settings, m, threads));
    return m;
}

} // namespace

Result<Model> decodeBundle(const std::vector<uint8_t>& bytes, int threads, ModelPlanes planes) {
    try {
        return decodeChunks(bytes, threads, planes);
    } catch (const std::bad_alloc&) {
        // checkAllocation's estimate passed but the memory was not there after all.
        return Status::error(ErrorCode::Unsupported,
                             "decoding this bundle ran out of memory: the model it declares "
                             "is larger than this process can hold");
    }
}

Result<Model> loadBundle(const std::string& path, int threads, ModelPlanes planes) {
    auto bytes = readFile(path);
    if (!bytes)
        return bytes.status();
    auto model = decodeBundle(*bytes, threads, planes);
    if (!model)
        return Status::error(model.status().code(), path + ": " + model.status().message());
    return model;
}

} // namespace relume
