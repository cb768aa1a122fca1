#include "relume/bundle.h"

#include "bundle_meta.h"
#include "masked_layout.h"
#include "memory_budget.h"
#include "relume/bundle_format.h"
#include "relume/byte_io.h"
#include "relume/coefficient_codec.h"
#include "relume/file_util.h"
#include "relume/parallel.h"
#include "relume/plane_codec.h"

#include <atomic>
#include <cstring>
#include <mutex>
#include <new>

namespace relume {

namespace {

Status formatError(const std::string& what) {
    return Status::error(ErrorCode::FormatError, what);
}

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
    return detail::readMeta(meta->payload, header, settings);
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

Result<Model> decodeChunks(const std::vector<uint8_t>& bytes, int threads) {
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

    if (const Chunk* rank = findChunk(*chunks, bundle::kTagRank)) {
        const size_t units = size_t(m.groups()) * m.layout.count();
        if (rank->payload.size() != units)
            return formatError("RANK chunk: " + std::to_string(rank->payload.size()) +
                               " entries for " + std::to_string(units) + " blocks");
        for (uint8_t r : rank->payload)
            if (r > m.k)
                return formatError("RANK chunk: rank " + std::to_string(r) +
                                   " exceeds k = " + std::to_string(m.k));
        m.rank = rank->payload;
    }

    const size_t ps = m.planeSize();
    const int nc = m.components();
    // META's sizes are believed only as far as the memory they ask for exists: a tiny file may
    // legitimately declare a huge constant image, but no decode should die of std::bad_alloc.
    {
        const double planes = double(ps) * 3.0 * (1 + nc);
        const double coeffs = double(m.count) * nc * m.layout.count();
        // YCrCb and RGB copies of every plane, the coefficients, one packed plane per thread.
        const double need =
            4.0 * (2.0 * planes + coeffs + double(ps) * std::max(1, resolveThreads(threads)));
        RELUME_TRY(detail::checkAllocation(
            need >= 1.8e19 ? UINT64_MAX : uint64_t(need),
            "decoding this bundle (a " + std::to_string(m.layout.width) + "x" +
                std::to_string(m.layout.height) + " image, " + std::to_string(nc) +
                " components, " + std::to_string(m.count) + " light samples)"));
    }
    std::vector<std::span<const uint8_t>> meanParts, eigenParts;
    RELUME_TRY(detail::readParts(mean->payload, 3, meanParts, "MEAN"));
    RELUME_TRY(detail::readParts(eigen->payload, size_t(nc) * 3, eigenParts, "EIGN"));

    // Without a RANK chunk every block keeps k components.
    const std::vector<uint8_t> ranks =
        m.rank.empty() ? std::vector<uint8_t>(size_t(m.groups()) * m.layout.count(), uint8_t(m.k))
                       : m.rank;
    std::vector<detail::PackedPlane> layouts;
    {
        std::vector<int> all(size_t(m.layout.count()));
        for (int b = 0; b < m.layout.count(); ++b)
            all[size_t(b)] = b;
        layouts.assign(3, detail::packLayout(m.layout, all));
        for (int c = 0; c < nc; ++c)
            layouts.insert(layouts.end(), 3,
                           detail::packLayout(m.layout, detail::activeTiles(m, ranks, c)));
    }

    m.meanYcc.assign(ps * 3, 0.0f);
    m.eigenYcc.assign(ps * 3 * size_t(nc), 0.0f);
    // Planes are independent streams: decode them in parallel; keep the first error.
    std::mutex errorMutex;
    Status firstError;
    std::atomic<bool> failed{false};
    auto fail = [&](const Status& s) {
        std::lock_guard lock(errorMutex);
        if (!failed) {
            firstError = s;
            failed = true;
        }
    };
    const int planes = 3 + nc * 3;
    parallelFor(planes, threads, [&](int i, int) {
        if (failed)
            return;
        std::span<const uint8_t> part = i < 3 ? meanParts[size_t(i)] : eigenParts[size_t(i - 3)];
        float* out =
            i < 3 ? m.meanYcc.data() + size_t(i) * ps : m.eigenYcc.data() + size_t(i - 3) * ps;
        const std::string name = std::string(i < 3 ? "MEAN" : "EIGN") + " plane " +
                                 std::to_string(i < 3 ? i : i - 3) + ": ";
        const detail::PackedPlane& pk = layouts[size_t(i)];
        if (pk.width == 0) {
            if (!part.empty())
                fail(formatError(name + "data for a component no block keeps"));
            return;
        }
        ByteReader r(part);
        std::vector<float> packed(size_t(pk.width) * pk.height);
        Status s = decodePlane(r, pk.width, pk.height, packed.data());
        if (s && r.remaining() != 0)
            s = formatError("trailing bytes after a coded plane");
        if (!s) {
            fail(Status::error(s.code(), name + s.message()));
            return;
        }
        detail::scatter(pk, m.layout, packed.data(), out);
    });
    if (failed)
        return firstError;

    // Coefficients: one part per component, over the blocks that keep it.
    std::vector<std::span<const uint8_t>> coeffParts;
    RELUME_TRY(detail::readParts(coeff->payload, size_t(nc), coeffParts, "COEF"));
    const int blocks = m.layout.count();
    m.coeff.assign(size_t(m.count) * nc * blocks, 0.0f);
    parallelFor(nc, threads, [&](int c, int) {
        if (failed)
            return;
        const std::vector<int> tiles = detail::activeTiles(m, ranks, c);
        const std::string name = "COEF component " + std::to_string(c) + ": ";
        if (tiles.empty()) {
            if (!coeffParts[size_t(c)].empty())
                fail(formatError(name + "data for a component no block keeps"));
            return;
        }
        ByteReader r(coeffParts[size_t(c)]);
        std::vector<float> table;
        Status s = decodeCoefficients(r, m.count, 1, int(tiles.size()), 1, table);
        if (s && (r.remaining() != 0 || table.size() != size_t(m.count) * tiles.size()))
            s = formatError("trailing bytes or wrong size");
        if (!s) {
            fail(Status::error(s.code(), name + s.message()));
            return;
        }
        for (int i = 0; i < m.count; ++i)
            for (size_t j = 0; j < tiles.size(); ++j)
                m.coeff[(size_t(i) * nc + c) * blocks + tiles[j]] =
                    table[size_t(i) * tiles.size() + j];
    });
    if (failed)
        return firstError;
    m.buildRgb();
    return m;
}

} // namespace

Result<Model> decodeBundle(const std::vector<uint8_t>& bytes, int threads) {
    try {
        return decodeChunks(bytes, threads);
    } catch (const std::bad_alloc&) {
        // checkAllocation's estimate passed but the memory was not there after all.
        return Status::error(ErrorCode::Unsupported,
                             "decoding this bundle ran out of memory: the model it declares "
                             "is larger than this process can hold");
    }
}

Result<Model> loadBundle(const std::string& path, int threads) {
    auto bytes = readFile(path);
    if (!bytes)
        return bytes.status();
    auto model = decodeBundle(*bytes, threads);
    if (!model)
        return Status::error(model.status().code(), path + ": " + model.status().message());
    return model;
}

} // namespace relume
