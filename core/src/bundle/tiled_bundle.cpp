// The tiled bundle (format version 2): writer (in memory or out of core, band by band), reader
// (header, index, then only the tiles asked for) and the viewer's LRU of decoded tiles.
#include "relume/tiled_bundle.h"

#include "bundle/stream_method.h"
#include "io/stack_rect.h"

#include "relume/bundle_format.h"
#include "relume/color.h"
#include "relume/file_util.h"
#include "relume/image_io.h"
#include "relume/light_file.h"
#include "relume/parallel.h"
#include "util/byte_io.h"
#include "util/memory_budget.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <mutex>

#if defined(__unix__) || defined(__APPLE__)
#include <sys/resource.h>
#include <unistd.h>
#endif

namespace relume {

using detail::bytesPerValue;
using detail::copyStackRect;

namespace {

constexpr uint32_t kIndexRevision = 1;
constexpr int kMaxTiles = 1 << 20;
// META offsets of the fields a tile's header differs in (BUNDLE_FORMAT.md, META).
constexpr size_t kMetaWidth = 4, kMetaHeight = 8, kMetaK = 20, kMetaMethod = 53;
// Working memory of encoding w x h pixels under m lights with k components: the encoder's float
// copies of the samples (per value) and of the eigenimage planes (per pixel, component and
// channel: the decomposition, the coded planes, the decoded model's YCrCb and RGB copies). Fitted
// to the peak RSS of encodes less their start (8 lights at 512^2: ~380 bytes a pixel; 120 lights at
// 256^2, k 32: ~1440), with a margin: 4 bytes a value and 16 bytes a plane value.
constexpr double kEncodeBytesPerValue = 4.0, kEncodeBytesPerPlaneValue = 16.0;

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

Status formatError(const std::string& path, const std::string& what) {
    return Status::error(ErrorCode::FormatError, path + ": " + what);
}

void putU32(std::vector<uint8_t>& b, size_t at, uint32_t v) {
    std::memcpy(b.data() + at, &v, 4);
}

// The META of a tile: the overview's with the tile's size, k and method.
Result<std::vector<uint8_t>> tileMeta(const std::vector<uint8_t>& meta, const TileEntry& t) {
    if (meta.size() <= kMetaMethod)
        return Status::error(ErrorCode::FormatError, "tile index: META too short");
    uint32_t revision = 0;
    std::memcpy(&revision, meta.data(), 4);
    if (revision != 2 && revision != 3) // the same fixed fields, then the sample table
        return Status::error(ErrorCode::FormatError, "tile index: META revision is not 2 or 3");
    std::vector<uint8_t> out = meta;
    putU32(out, kMetaWidth, uint32_t(t.width));
    putU32(out, kMetaHeight, uint32_t(t.height));
    putU32(out, kMetaK, uint32_t(t.k));
    out[kMetaMethod] = uint8_t(t.method);
    return out;
}

// What the stack is read from: fills `band` with columns [x0, x1) and rows [y0, y1) of every
// image (band is allocated by the caller to that size).
using BandReader = std::function<Status(int x0, int x1, int y0, int y1, ImageStack& band)>;

struct StackHeader {
    std::vector<std::string> names;
    std::vector<Eigen::Vector3d> directions;
    LightGrid grid;
    int width = 0, height = 0, count = 0;
    SampleFormat format = SampleFormat::UInt8;
    Transfer transfer = Transfer::SRGB;
};

// Values of one stored sample -> linear, and linear -> stored (the overview's pixels).
struct Converter {
    SampleFormat format;
    Transfer transfer;
    std::vector<float> lut;
    Converter(SampleFormat f, Transfer t) : format(f), transfer(t) {
        if (f == SampleFormat::Float)
            return;
        const int levels = f == SampleFormat::UInt8 ? 256 : 65536;
        lut.resize(size_t(levels));
        const float scale = f == SampleFormat::UInt8 ? 255.0f : 65535.0f;
        for (int v = 0; v < levels; ++v)
            lut[size_t(v)] =
                t == Transfer::SRGB ? srgbToLinear(float(v) / scale) : float(v) / scale;
    }
};

// Averages f x f boxes of the band (linear radiance) into the overview stack.
void accumulateOverview(const ImageStack& band, int x0, int y0, int f, const Converter& cv,
                        ImageStack& ov, int threads) {
    const int m = band.count, bw = band.width, bh = band.height;
    const int ox0 = x0 / f, oy0 = y0 / f;
    const int ox1 = (x0 + bw + f - 1) / f, oy1 = (y0 + bh + f - 1) / f;
    parallelFor(m, threads, [&](int i, int) {
        const size_t base = size_t(i) * bw * bh * 3;
        for (int oy = oy0; oy < oy1; ++oy)
            for (int ox = ox0; ox < ox1; ++ox) {
                const int bx0 = ox * f - x0, by0 = oy * f - y0;
                const int bx1 = std::min(bw, bx0 + f), by1 = std::min(bh, by0 + f);
                double sum[3] = {0, 0, 0};
                for (int y = by0; y < by1; ++y)
                    for (int x = bx0; x < bx1; ++x) {
                        const size_t at = base + (size_t(y) * bw + x) * 3;
                        for (int c = 0; c < 3; ++c) {
                            float v;
                            switch (band.format) {
                            case SampleFormat::UInt8:
                                v = cv.lut[band.u8[at + c]];
                                break;
                            case SampleFormat::UInt16:
                                v = cv.lut[band.u16[at + c]];
                                break;
                            default:
                                v = band.transfer == Transfer::SRGB ? srgbToLinear(band.f32[at + c])
                                                                    : band.f32[at + c];
                            }
                            sum[c] += v;
                        }
                    }
                const double n = double(bx1 - bx0) * (by1 - by0);
                const size_t to = ((size_t(i) * ov.height + oy) * ov.width + ox) * 3;
                for (int c = 0; c < 3; ++c) {
                    const float avg = float(sum[c] / n);
                    switch (ov.format) {
                    case SampleFormat::UInt8:
                        ov.u8[to + c] =
                            ov.transfer == Transfer::SRGB ? linearToSrgb8(avg) : linearTo8(avg);
                        break;
                    case SampleFormat::UInt16: {
                        const float e = ov.transfer == Transfer::SRGB ? linearToSrgb(avg)
                                                                      : std::clamp(avg, 0.0f, 1.0f);
                        ov.u16[to + c] = uint16_t(std::lround(e * 65535.0f));
                        break;
                    }
                    default:
                        ov.f32[to + c] = ov.transfer == Transfer::SRGB ? linearToSrgb(avg) : avg;
                    }
                }
            }
    });
}

// Columns [x0, x1) and rows [y0, y1) of band (whose origin is bx, by) as a stack.
void cropStack(const ImageStack& band, int bx, int by, int x0, int x1, int y0, int y1,
               ImageStack& out) {
    out.allocate(x1 - x0, y1 - y0, band.count, band.format, band.transfer);
    copyStackRect(band, x0 - bx, y0 - by, x1 - x0, y1 - y0, out, 0, 0);
}

// A file written beside its target and renamed over it when complete; removed otherwise.
class AtomicFile {
public:
    explicit AtomicFile(std::string path) : path_(std::move(path)), temp_(temporaryPathFor(path_)) {
        file_ = std::fopen(temp_.c_str(), "wb");
    }
    ~AtomicFile() {
        if (file_)
            std::fclose(file_);
        if (!committed_) {
            std::error_code ec;
            std::filesystem::remove(temp_, ec);
        }
    }
    bool ok() const { return file_ != nullptr; }
    uint64_t position() const { return position_; }
    Status write(std::span<const uint8_t> b) {
        if (!b.empty() && std::fwrite(b.data(), 1, b.size(), file_) != b.size())
            return Status::error(ErrorCode::IoError, path_ + ": cannot write (disk full?)");
        position_ += b.size();
        return Status::ok();
    }
    Status writeAt(uint64_t at, std::span<const uint8_t> b) {
        if (std::fseek(file_, long(at), SEEK_SET) != 0 ||
            std::fwrite(b.data(), 1, b.size(), file_) != b.size())
            return Status::error(ErrorCode::IoError, path_ + ": cannot write");
        return Status::ok();
    }
    Status commit() {
        const bool flushed = std::fflush(file_) == 0;
#if defined(__unix__) || defined(__APPLE__)
        if (flushed)
            (void)::fsync(fileno(file_));
#endif
        const bool closed = std::fclose(file_) == 0;
        file_ = nullptr;
        if (!flushed || !closed)
            return Status::error(ErrorCode::IoError, path_ + ": cannot write");
        std::error_code ec;
        std::filesystem::rename(temp_, path_, ec);
        if (ec)
            return Status::error(ErrorCode::IoError,
                                 path_ + ": cannot rename into place: " + ec.message());
        committed_ = true;
        return Status::ok();
    }
    const std::string& temp() const {
        return temp_;
    }

private:
    std::string path_, temp_;
    std::FILE* file_ = nullptr;
    uint64_t position_ = 0;
    bool committed_ = false;
};

// The first 20 bytes are laid out as version 1's header (magic, version, a u32, the checksum of
// the 16 bytes before it), so a version-1 reader gets as far as the version and names it.
std::vector<uint8_t> headerBytes(uint64_t indexOffset, uint64_t indexSize) {
    ByteWriter w;
    w.bytes(std::span<const uint8_t>(bundle::kMagic, 8));
    w.u32(kTiledVersion);
    w.u32(0); // flags
    std::vector<uint8_t> b = w.take();
    const uint32_t crc = crc32(b.data(), b.size());
    ByteWriter rest;
    rest.u32(crc);
    rest.u64(indexOffset);
    rest.u64(indexSize);
    std::vector<uint8_t> r = rest.take();
    const uint32_t crc2 = crc32(r.data() + 4, 16);
    b.insert(b.end(), r.begin(), r.end());
    b.resize(b.size() + 4);
    putU32(b, b.size() - 4, crc2);
    return b;
}

std::vector<uint8_t> indexBytes(const TiledIndex& x) {
    ByteWriter w;
    w.u32(kIndexRevision);
    w.u32(uint32_t(x.width));
    w.u32(uint32_t(x.height));
    w.u32(uint32_t(x.tileSize));
    w.u32(uint32_t(x.tilesX));
    w.u32(uint32_t(x.tilesY));
    w.u32(uint32_t(x.overviewFactor));
    w.u32(uint32_t(x.overviewWidth));
    w.u32(uint32_t(x.overviewHeight));
    w.u64(x.overviewOffset);
    w.u64(x.overviewSize);
    w.blob(x.meta);
    w.blob(x.interp);
    for (const TileEntry& t : x.tiles) {
        w.u64(t.offset);
        w.u64(t.size);
        w.u8(uint8_t(t.k));
        w.u8(uint8_t(t.method));
        w.u16(0);
    }
    std::vector<uint8_t> b = w.take();
    const uint32_t crc = crc32(b.data(), b.size());
    b.resize(b.size() + 4);
    putU32(b, b.size() - 4, crc);
    return b;
}

// The tile grid of an image.
void layoutTiles(TiledIndex& x) {
    const int T = x.tileSize;
    x.tilesX = (x.width + T - 1) / T;
    x.tilesY = (x.height + T - 1) / T;
    x.tiles.assign(size_t(x.tilesX) * x.tilesY, TileEntry{});
    for (int ty = 0; ty < x.tilesY; ++ty)
        for (int tx = 0; tx < x.tilesX; ++tx) {
            TileEntry& t = x.tiles[size_t(ty) * x.tilesX + tx];
            t.x = tx * T;
            t.y = ty * T;
            t.width = std::min(T, x.width - t.x);
            t.height = std::min(T, x.height - t.y);
        }
}

Status checkOptions(const EncodeSettings& s, const TiledOptions& o) {
    if (s.profile != Profile::Rd)
        return Status::error(ErrorCode::InvalidArgument,
                             "a tiled bundle is coded with profile rd (profile paper's balanced "
                             "rate split is a decision over the whole image)");
    // Auto codes 16: the bands are coded before the whole image is seen, and the choice must not
    // depend on the memory budget.
    const int block = fixedBlock(s);
    if (o.tileSize < 16 || o.tileSize > 4096 || o.tileSize % block != 0)
        return Status::error(ErrorCode::InvalidArgument,
                             "the tile size must be a multiple of the block (" +
                                 std::to_string(block) + ") from 16 to 4096, got " +
                                 std::to_string(o.tileSize));
    if (o.overviewMax < 16)
        return Status::error(ErrorCode::InvalidArgument, "the overview must be at least 16 px");
    return Status::ok();
}

// Components the decoded model holds: k (at most m - 1), or m where sample blocks may be chosen.
int componentsHeld(const EncodeSettings& s, int m) {
    const EncodeSettings r = resolveSettings(s, m);
    int k = std::max(1, r.k);
    if (r.sampleBlocks && r.rank == RankMode::Adaptive && m <= 255 && m <= 2 * r.k)
        k = std::max(k, m);
    return k;
}

// The pixels themselves (in their format) and the encode's working memory.
uint64_t encodeBytes(uint64_t pixels, int m, int k, SampleFormat f) {
    const double values = double(pixels) * m * 3;
    return uint64_t(values * (bytesPerValue(f) + kEncodeBytesPerValue) +
                    double(pixels) * 3 * k * kEncodeBytesPerPlaneValue);
}

// The encode proper, over any band reader.
Result<TiledEncodeStats> encodeBands(const StackHeader& hd, const EncodeSettings& requested,
                                     const TiledOptions& o, const std::string& path,
                                     const BandReader& readBand, uint64_t rowReadBytes,
                                     const ProgressFn& progress) {
    RELUME_TRY(checkOptions(requested, o));
    RELUME_TRY(validateSettings(requested));
    const auto t0 = Clock::now();
    EncodeSettings s = requested;
    s.block = fixedBlock(s);
    s.evaluate = false;
    const int m = hd.count, W = hd.width, H = hd.height, T = o.tileSize;
    TiledEncodeStats stats;
    TiledIndex index;
    index.width = W;
    index.height = H;
    index.tileSize = T;
    layoutTiles(index);
    index.overviewFactor = overviewFactor(W, H, T, o.overviewMax);
    const int f = index.overviewFactor;
    index.overviewWidth = (W + f - 1) / f;
    index.overviewHeight = (H + f - 1) / f;
    stats.tilesX = index.tilesX;
    stats.tilesY = index.tilesY;
    stats.tileSize = T;
    stats.overviewWidth = index.overviewWidth;
    stats.overviewHeight = index.overviewHeight;
    stats.overviewFactor = f;
    stats.inputBytes = uint64_t(m) * W * H * 3;

    // The plan: how many tile columns a band holds under the budget.
    const int bps = bytesPerValue(hd.format);
    const uint64_t ovPixels = uint64_t(index.overviewWidth) * index.overviewHeight;
    const uint64_t overviewStack = ovPixels * m * 3 * bps;
    const int kHeld = componentsHeld(s, m);
    const uint64_t overviewWork = encodeBytes(ovPixels, m, kHeld, hd.format);
    const uint64_t tileWork = encodeBytes(uint64_t(T) * T, m, kHeld, hd.format);
    auto bandBytes = [&](int cols) { return uint64_t(m) * cols * T * 3 * bps; };
    int group = index.tilesX;
    if (o.memoryBudget > 0) {
        const uint64_t fixed = overviewStack + tileWork + rowReadBytes;
        while (group > 1 && fixed + bandBytes(std::min(W, group * T)) > o.memoryBudget)
            --group;
        const uint64_t need = std::max(fixed + bandBytes(std::min(W, T)), overviewWork);
        if (need > o.memoryBudget)
            return Status::error(ErrorCode::InvalidArgument,
                                 "a memory budget of " + detail::byteText(o.memoryBudget) +
                                     " is too small for " + std::to_string(m) +
                                     " images in tiles of " + std::to_string(T) +
                                     " px: it needs at least " + detail::byteText(need) +
                                     " (a smaller --tile or a larger --memory)");
        stats.budget = o.memoryBudget;
        stats.plannedBytes = std::max(fixed + bandBytes(std::min(W, group * T)), overviewWork);
    } else {
        stats.plannedBytes =
            std::max(overviewStack + tileWork + bandBytes(W) + rowReadBytes, overviewWork);
    }
    const int groups = (index.tilesX + group - 1) / group;
    stats.columnGroups = groups;

    AtomicFile out(path);
    if (!out.ok())
        return Status::error(ErrorCode::IoError, path + ": cannot create " + out.temp());
    RELUME_TRY(out.write(std::vector<uint8_t>(kTiledHeaderSize, 0)));

    ImageStack ov;
    ov.allocate(index.overviewWidth, index.overviewHeight, m, hd.format, hd.transfer);
    const Converter cv(hd.format, hd.transfer);
    std::vector<uint32_t> metaCrc(index.tiles.size(), 0);
    double readSeconds = 0, codeSeconds = 0;
    const double tilesShare = 0.9;
    const int tileCount = int(index.tiles.size());
    int tilesDone = 0;
    for (int ty = 0; ty < index.tilesY; ++ty)
        for (int g = 0; g < groups; ++g) {
            const int tx0 = g * group, tx1 = std::min(index.tilesX, tx0 + group);
            const int x0 = tx0 * T, x1 = std::min(W, tx1 * T);
            const int y0 = ty * T, y1 = std::min(H, y0 + T);
            auto tr = Clock::now();
            ImageStack band;
            band.allocate(x1 - x0, y1 - y0, m, hd.format, hd.transfer);
            RELUME_TRY(readBand(x0, x1, y0, y1, band));
            accumulateOverview(band, x0, y0, f, cv, ov, s.threads);
            ++stats.bands;
            readSeconds += since(tr);
            for (int tx = tx0; tx < tx1; ++tx) {
                TileEntry& t = index.tiles[size_t(ty) * index.tilesX + tx];
                const auto tc = Clock::now();
                DataSet tileSet;
                tileSet.source = "tile";
                tileSet.names = hd.names;
                tileSet.directions = hd.directions;
                tileSet.grid = hd.grid;
                cropStack(band, x0, y0, t.x, t.x + t.width, t.y, t.y + t.height, tileSet.stack);
                auto r = encodeDataSet(tileSet, s, [&](std::string_view, double fr) {
                    return !progress ||
                           progress("tiles", tilesShare * (tilesDone + fr) / (tileCount + 1));
                });
                if (!r)
                    return Status::error(r.status().code(), "tile (" + std::to_string(tx) + ", " +
                                                                std::to_string(ty) +
                                                                "): " + r.status().message());
                auto chunks = readChunks(r->bundle.data(), r->bundle.size());
                if (!chunks)
                    return chunks.status();
                std::vector<Chunk> kept;
                bool haveMeta = false;
                for (Chunk& c : *chunks) {
                    if (c.tag == bundle::kTagMeta && c.payload.size() > kMetaMethod) {
                        haveMeta = true;
                        metaCrc[size_t(ty) * index.tilesX + tx] =
                            crc32(c.payload.data(), c.payload.size());
                        uint32_t k = 0;
                        std::memcpy(&k, c.payload.data() + kMetaK, 4);
                        t.k = int(k);
                        t.method = c.payload[kMetaMethod];
                    } else if (c.tag != bundle::kTagInterp) {
                        kept.push_back(std::move(c));
                    }
                }
                if (!haveMeta || t.k > 255 || (t.method < 1 || t.method > detail::kMaxStreamMethod))
                    return Status::error(ErrorCode::Internal, "a tile's stream has no rd META");
                const std::vector<uint8_t> stream = writeChunks(kept);
                t.offset = out.position();
                t.size = stream.size();
                RELUME_TRY(out.write(stream));
                stats.tileBytes += stream.size();
                codeSeconds += since(tc);
                ++tilesDone;
                if (progress && !progress("tiles", tilesShare * tilesDone / (tileCount + 1)))
                    return Status::error(ErrorCode::Cancelled, "encoding cancelled");
            }
        }
    stats.phases.push_back({"read", readSeconds});
    stats.phases.push_back({"tiles", codeSeconds});

    // The overview level, and from it the header and interpolation the tiles share.
    const auto to = Clock::now();
    DataSet ovSet;
    ovSet.source = "overview";
    ovSet.names = hd.names;
    ovSet.directions = hd.directions;
    ovSet.grid = hd.grid;
    ovSet.stack = std::move(ov);
    auto ovr = encodeDataSet(ovSet, s, [&](std::string_view, double fr) {
        return !progress || progress("overview", tilesShare + (1 - tilesShare) * fr);
    });
    if (!ovr)
        return Status::error(ovr.status().code(), "overview: " + ovr.status().message());
    auto ovChunks = readChunks(ovr->bundle.data(), ovr->bundle.size());
    if (!ovChunks)
        return ovChunks.status();
    for (const Chunk& c : *ovChunks) {
        if (c.tag == bundle::kTagMeta)
            index.meta = c.payload;
        else if (c.tag == bundle::kTagInterp)
            index.interp = c.payload;
    }
    // Every tile's header is the overview's but for its size, k and method: checked here, so
    // that a tile decodes exactly as the encoder's own bundle of it.
    for (size_t i = 0; i < index.tiles.size(); ++i) {
        auto meta = tileMeta(index.meta, index.tiles[i]);
        if (!meta)
            return meta.status();
        if (crc32(meta->data(), meta->size()) != metaCrc[i])
            return Status::error(ErrorCode::Internal,
                                 "tile " + std::to_string(i) +
                                     ": its header differs from the overview's beyond size and k");
    }
    index.overviewOffset = out.position();
    index.overviewSize = ovr->bundle.size();
    RELUME_TRY(out.write(ovr->bundle));
    stats.overviewBytes = ovr->bundle.size();
    stats.phases.push_back({"overview", since(to)});

    const auto tw = Clock::now();
    const std::vector<uint8_t> idx = indexBytes(index);
    const uint64_t indexOffset = out.position();
    RELUME_TRY(out.write(idx));
    RELUME_TRY(out.writeAt(0, headerBytes(indexOffset, idx.size())));
    stats.bundleBytes = out.position();
    stats.indexBytes = idx.size() + kTiledHeaderSize;
    RELUME_TRY(out.commit());
    stats.phases.push_back({"write", since(tw)});
    stats.totalSeconds = since(t0);
    if (progress)
        progress("done", 1.0);
    return stats;
}

StackHeader headerOf(const DataSet& d) {
    StackHeader h;
    h.names = d.names;
    h.directions = d.directions;
    h.grid = d.grid;
    h.width = d.stack.width;
    h.height = d.stack.height;
    h.count = d.stack.count;
    h.format = d.stack.format;
    h.transfer = d.stack.transfer;
    return h;
}

// Copies the pixels of rows (w wide, `channels` per pixel), columns [x0, x1), into 3-channel
// image slot `dst` (grey replicated, channels past RGB dropped), as loadDataSet does.
template <class T>
void copyColumns(const std::vector<T>& src, int w, int rows, int channels, int x0, int x1, T* dst) {
    const int bw = x1 - x0;
    for (int y = 0; y < rows; ++y)
        for (int x = x0; x < x1; ++x) {
            const T* s = src.data() + (size_t(y) * w + x) * channels;
            T* d = dst + (size_t(y) * bw + (x - x0)) * 3;
            if (channels < 3) {
                d[0] = d[1] = d[2] = s[0];
            } else {
                d[0] = s[0];
                d[1] = s[1];
                d[2] = s[2];
            }
        }
}

int openFileLimit() {
#if defined(__unix__) || defined(__APPLE__)
    rlimit lim{};
    if (::getrlimit(RLIMIT_NOFILE, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY)
        return int(std::min<rlim_t>(lim.rlim_cur, 1 << 20));
#endif
    return 1024;
}

} // namespace

uint64_t defaultMemoryBudget() {
    const uint64_t room = detail::allocatableBytes();
    const uint64_t half = room == UINT64_MAX ? uint64_t(2) << 30 : room / 2;
    return std::clamp<uint64_t>(half, uint64_t(256) << 20, uint64_t(8) << 30);
}

bool parseByteSize(const std::string& text, uint64_t& out) {
    if (text.empty())
        return false;
    size_t used = 0;
    double v = 0;
    try {
        v = std::stod(text, &used);
    } catch (...) {
        return false;
    }
    std::string suffix = text.substr(used);
    if (suffix.size() == 2 && (suffix[1] == 'B' || suffix[1] == 'b'))
        suffix.pop_back();
    double scale = 1;
    if (suffix == "K" || suffix == "k")
        scale = 1024.0;
    else if (suffix == "M" || suffix == "m")
        scale = 1024.0 * 1024;
    else if (suffix == "G" || suffix == "g")
        scale = 1024.0 * 1024 * 1024;
    else if (suffix == "T" || suffix == "t")
        scale = 1024.0 * 1024 * 1024 * 1024;
    else if (!suffix.empty())
        return false;
    v *= scale;
    if (!std::isfinite(v) || v < 0 || v > 1.8e19)
        return false;
    out = uint64_t(v);
    return true;
}

int overviewFactor(int width, int height, int tileSize, int overviewMax) {
    int f = 2;
    while (f < tileSize && (width + f - 1) / f > overviewMax)
        f *= 2;
    while (f < tileSize && (height + f - 1) / f > overviewMax)
        f *= 2;
    return std::min(f, std::max(1, tileSize));
}

bool isTiledBundle(std::span<const uint8_t> head) {
    if (head.size() < 12 || std::memcmp(head.data(), bundle::kMagic, 8) != 0)
        return false;
    uint32_t version = 0;
    std::memcpy(&version, head.data() + 8, 4);
    return version == kTiledVersion;
}

bool isTiledBundleFile(const std::string& path) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f)
        return false;
    uint8_t head[12];
    const size_t n = std::fread(head, 1, sizeof head, f);
    std::fclose(f);
    return isTiledBundle(std::span<const uint8_t>(head, n));
}

Result<TiledEncodeStats> encodeTiled(const DataSet& data, const EncodeSettings& settings,
                                     const TiledOptions& options, const std::string& path,
                                     const ProgressFn& progress) {
    const ImageStack& st = data.stack;
    if (st.count <= 0 || st.width <= 0 || st.height <= 0)
        return Status::error(ErrorCode::BadInput, "the data set holds no images");
    const StackHeader hd = headerOf(data);
    TiledOptions o = options;
    o.memoryBudget = 0; // the stack is in memory already
    auto reader = [&](int x0, int x1, int y0, int y1, ImageStack& band) -> Status {
        cropStack(st, 0, 0, x0, x1, y0, y1, band);
        return Status::ok();
    };
    return encodeBands(hd, settings, o, path, reader, 0, progress);
}

Result<TiledEncodeStats> encodeTiledFiles(const std::string& input, const LoadOptions& load,
                                          const EncodeSettings& settings,
                                          const TiledOptions& options, const std::string& path,
                                          const ProgressFn& progress) {
    if (options.memoryBudget == 0) {
        auto data = loadDataSet(input, load, progress);
        if (!data)
            return data.status();
        auto r = encodeTiled(*data, settings, options, path, progress);
        if (r)
            r->warnings = data->warnings;
        return r;
    }
    RELUME_TRY(checkOptions(settings, options));
    auto lp = findLightFile(input);
    if (!lp)
        return lp.status();
    std::vector<std::string> warnings;
    auto parsed = parseLightFile(*lp, &warnings);
    if (!parsed)
        return parsed.status();
    const std::vector<LightEntry>& entries = *parsed;
    const int m = int(entries.size());
    auto where = [&](int i) { return *lp + ":" + std::to_string(entries[size_t(i)].line) + ": "; };
    // Every image's header first: sizes, channels and formats must agree.
    std::vector<ImageInfo> infos(static_cast<size_t>(m));
    std::vector<Status> status(static_cast<size_t>(m));
    parallelFor(m, load.threads, [&](int i, int) {
        auto info = readImageInfo(entries[size_t(i)].path);
        if (!info)
            status[size_t(i)] =
                Status::error(info.status().code(), where(i) + info.status().message());
        else
            infos[size_t(i)] = *info;
    });
    for (const Status& st : status)
        RELUME_TRY(st);
    const ImageInfo& ref = infos[0];
    int profiled = 0, firstProfiled = -1;
    for (int i = 0; i < m; ++i) {
        const ImageInfo& in = infos[size_t(i)];
        if (in.width != ref.width || in.height != ref.height || in.channels != ref.channels ||
            in.format != ref.format)
            return Status::error(ErrorCode::BadInput,
                                 where(i) + entries[size_t(i)].path + " is " +
                                     std::to_string(in.width) + "x" + std::to_string(in.height) +
                                     " but " + entries[0].path + " is " +
                                     std::to_string(ref.width) + "x" + std::to_string(ref.height) +
                                     " (or their channels or formats differ); every image must "
                                     "match");
        if (!in.iccProfile.empty() && !in.iccIsSrgb && profiled++ == 0)
            firstProfiled = i;
    }
    if (profiled > 0)
        warnings.push_back(std::to_string(profiled) + " of " + std::to_string(m) +
                           " images carry the ICC profile '" +
                           infos[size_t(firstProfiled)].iccProfile + "' (first " +
                           entries[size_t(firstProfiled)].path +
                           "), which is not sRGB; it is not converted: the pixels are read as "
                           "sRGB values, so colours may be off");
    StackHeader hd;
    for (const LightEntry& e : entries) {
        hd.names.push_back(e.file);
        hd.directions.push_back(e.dir);
    }
    hd.grid = detectGrid(hd.directions);
    hd.width = ref.width;
    hd.height = ref.height;
    hd.count = m;
    hd.format = ref.format;
    hd.transfer = Transfer::SRGB;
    if (load.transfer == TransferOption::Linear)
        hd.transfer = Transfer::Linear;
    else if (load.transfer == TransferOption::Auto && ref.format == SampleFormat::Float)
        hd.transfer = Transfer::Linear;

    // Readers stay open from band to band (rows in order decode once) when the files allow.
    const bool keepOpen = m <= openFileLimit() / 2;
    std::vector<RowReader> readers(static_cast<size_t>(m));
    const int threads = resolveThreads(load.threads);
    // What the readers hold at once besides the band: each thread's rows of one image (the
    // whole image for a file stored turned).
    const uint64_t rowRead =
        uint64_t(threads) * ref.width * ref.channels *
        uint64_t(ref.orientation != 1 ? ref.height : std::min(ref.height, options.tileSize)) *
        uint64_t(bytesPerValue(ref.format));
    std::atomic<int> done{0};
    auto reader = [&](int x0, int x1, int y0, int y1, ImageStack& band) -> Status {
        std::vector<Status> st(static_cast<size_t>(m));
        std::vector<RawImage> raws(static_cast<size_t>(threads));
        parallelFor(m, threads, [&](int i, int slot) {
            RowReader& r = readers[size_t(i)];
            Status s;
            if (!r.isOpen())
                s = r.open(entries[size_t(i)].path);
            RawImage& raw = raws[size_t(slot)];
            if (s)
                s = r.readRows(y0, y1, raw);
            if (s && raw.info.format != ref.format)
                s = Status::error(ErrorCode::BadInput,
                                  entries[size_t(i)].path + " changed while it was read");
            if (!s) {
                st[size_t(i)] = Status::error(s.code(), where(i) + s.message());
                return;
            }
            const int rows = y1 - y0, ch = raw.info.channels;
            switch (ref.format) {
            case SampleFormat::UInt8:
                copyColumns(raw.u8, ref.width, rows, ch, x0, x1, band.u8Image(i));
                break;
            case SampleFormat::UInt16:
                copyColumns(raw.u16, ref.width, rows, ch, x0, x1, band.u16Image(i));
                break;
            case SampleFormat::Float: {
                for (int y = 0; y < rows; ++y)
                    for (int x = x0; x < x1; ++x)
                        for (int c = 0; c < ch; ++c) {
                            const float v = raw.f32[(size_t(y) * ref.width + x) * ch + c];
                            if (!std::isfinite(v)) {
                                st[size_t(i)] = Status::error(
                                    ErrorCode::BadInput,
                                    where(i) + entries[size_t(i)].path + ": pixel (" +
                                        std::to_string(x) + ", " + std::to_string(y0 + y) +
                                        ") channel " + std::to_string(c) + " is " +
                                        (std::isnan(v) ? "NaN" : "infinite"));
                                return;
                            }
                        }
                copyColumns(raw.f32, ref.width, rows, ch, x0, x1, band.f32Image(i));
                break;
            }
            }
            if (!keepOpen)
                r.close();
            ++done;
        });
        for (Status& s : st)
            RELUME_TRY(s);
        return Status::ok();
    };
    auto r = encodeBands(hd, settings, options, path, reader, rowRead, progress);
    if (r)
        r->warnings = std::move(warnings);
    return r;
}

// --- reading ------------------------------------------------------------------------------------

TiledBundleReader::~TiledBundleReader() {
    if (file_)
        std::fclose(file_);
}

Result<std::vector<uint8_t>> TiledBundleReader::readAt(uint64_t offset, uint64_t size) {
    if (offset > index_.fileBytes || size > index_.fileBytes - offset)
        return formatError(path_, "a part lies beyond the end of the file (truncated?)");
    std::vector<uint8_t> b(size);
    if (std::fseek(file_, long(offset), SEEK_SET) != 0 ||
        std::fread(b.data(), 1, b.size(), file_) != b.size())
        return Status::error(ErrorCode::IoError, path_ + ": cannot read " + std::to_string(size) +
                                                     " bytes at " + std::to_string(offset));
    bytesRead_ += size;
    return b;
}

Result<std::unique_ptr<TiledBundleReader>> TiledBundleReader::open(const std::string& path) {
    std::unique_ptr<TiledBundleReader> r(new TiledBundleReader());
    r->path_ = path;
    r->file_ = std::fopen(path.c_str(), "rb");
    if (!r->file_)
        return Status::error(ErrorCode::BadInput,
                             "cannot read " + path + ": " + std::strerror(errno));
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    if (ec)
        return Status::error(ErrorCode::BadInput, "cannot read " + path + ": " + ec.message());
    TiledIndex& x = r->index_;
    x.fileBytes = size;
    if (size < kTiledHeaderSize)
        return formatError(path, "too short for a tiled bundle header");
    auto head = r->readAt(0, kTiledHeaderSize);
    if (!head)
        return head.status();
    if (!isTiledBundle(*head))
        return formatError(path, "not a tiled bundle (magic or version)");
    uint32_t crc = 0, crc2 = 0;
    std::memcpy(&crc, head->data() + 16, 4);
    std::memcpy(&crc2, head->data() + 36, 4);
    if (crc32(head->data(), 16) != crc || crc32(head->data() + 20, 16) != crc2)
        return formatError(path, "tiled bundle header checksum mismatch");
    ByteReader h(head->data() + 20, 16);
    x.indexOffset = h.u64();
    x.indexSize = h.u64();
    if (x.indexSize < 4 || x.indexSize > (uint64_t(1) << 31))
        return formatError(path, "tile index size out of range");
    auto idx = r->readAt(x.indexOffset, x.indexSize);
    if (!idx)
        return idx.status();
    uint32_t icrc = 0;
    std::memcpy(&icrc, idx->data() + idx->size() - 4, 4);
    if (crc32(idx->data(), idx->size() - 4) != icrc)
        return formatError(path, "tile index checksum mismatch");
    ByteReader b(idx->data(), idx->size() - 4);
    if (b.u32() != kIndexRevision)
        return formatError(path, "unknown tile index revision");
    x.width = int(b.u32());
    x.height = int(b.u32());
    x.tileSize = int(b.u32());
    const uint32_t tilesX = b.u32(), tilesY = b.u32();
    x.overviewFactor = int(b.u32());
    x.overviewWidth = int(b.u32());
    x.overviewHeight = int(b.u32());
    x.overviewOffset = b.u64();
    x.overviewSize = b.u64();
    const auto meta = b.blob();
    const auto interp = b.blob();
    x.meta.assign(meta.begin(), meta.end());
    x.interp.assign(interp.begin(), interp.end());
    if (b.failed() || x.width < 1 || x.width > 65536 || x.height < 1 || x.height > 65536 ||
        x.tileSize < 16 || x.tileSize > 4096)
        return formatError(path, "tile index: size out of range");
    layoutTiles(x);
    if (uint32_t(x.tilesX) != tilesX || uint32_t(x.tilesY) != tilesY ||
        int(x.tiles.size()) > kMaxTiles)
        return formatError(path, "tile index: tile grid does not match the image size");
    if (x.overviewFactor < 1 ||
        x.overviewWidth != (x.width + x.overviewFactor - 1) / x.overviewFactor ||
        x.overviewHeight != (x.height + x.overviewFactor - 1) / x.overviewFactor)
        return formatError(path, "tile index: overview size does not match");
    for (TileEntry& t : x.tiles) {
        t.offset = b.u64();
        t.size = b.u64();
        t.k = b.u8();
        t.method = b.u8();
        (void)b.u16();
        if (t.offset > size || t.size > size - t.offset)
            return formatError(path, "tile index: a tile lies beyond the end of the file");
        if (t.method < 1 || t.method > detail::kMaxStreamMethod)
            return formatError(path, "tile index: unknown tile method");
    }
    if (b.failed() || b.remaining() != 0)
        return formatError(path, "tile index: wrong size");
    if (x.overviewOffset > size || x.overviewSize > size - x.overviewOffset)
        return formatError(path, "tile index: the overview lies beyond the end of the file");
    return r;
}

Result<BundleInfo> TiledBundleReader::info() const {
    // The shared META with the whole image's size, read through a bundle of that one chunk.
    TileEntry whole;
    whole.width = index_.width;
    whole.height = index_.height;
    whole.k = index_.meta.size() > kMetaK ? int(index_.meta[kMetaK]) : 0;
    whole.method = index_.meta.size() > kMetaMethod ? int(index_.meta[kMetaMethod]) : 1;
    auto meta = tileMeta(index_.meta, whole);
    if (!meta)
        return meta.status();
    auto bytes = writeChunks({Chunk{bundle::kTagMeta, *meta}});
    auto info = readBundleInfo(bytes);
    if (!info)
        return Status::error(info.status().code(), path_ + ": " + info.status().message());
    info->fileBytes = index_.fileBytes;
    info->chunkBytes.clear();
    return info;
}

Result<Model> TiledBundleReader::decodeTile(const TileEntry& t, int threads) {
    auto bytes = readAt(t.offset, t.size);
    if (!bytes)
        return bytes.status();
    const std::string where =
        path_ + ": tile at (" + std::to_string(t.x) + ", " + std::to_string(t.y) + "): ";
    auto chunks = readChunks(bytes->data(), bytes->size());
    if (!chunks)
        return Status::error(chunks.status().code(), where + chunks.status().message());
    auto meta = tileMeta(index_.meta, t);
    if (!meta)
        return Status::error(meta.status().code(), where + meta.status().message());
    std::vector<Chunk> all;
    all.reserve(chunks->size() + 2);
    all.push_back({bundle::kTagMeta, std::move(*meta)});
    for (Chunk& c : *chunks)
        all.push_back(std::move(c));
    if (!index_.interp.empty())
        all.push_back({bundle::kTagInterp, index_.interp});
    auto model = decodeBundle(writeChunks(all), threads);
    if (!model)
        return Status::error(model.status().code(), where + model.status().message());
    return model;
}

Result<Model> TiledBundleReader::overview(int threads) {
    auto bytes = readAt(index_.overviewOffset, index_.overviewSize);
    if (!bytes)
        return bytes.status();
    auto model = decodeBundle(*bytes, threads);
    if (!model)
        return Status::error(model.status().code(),
                             path_ + ": overview: " + model.status().message());
    return model;
}

Result<Model> TiledBundleReader::tile(int tx, int ty, int threads) {
    if (tx < 0 || ty < 0 || tx >= index_.tilesX || ty >= index_.tilesY)
        return Status::error(ErrorCode::InvalidArgument,
                             "no tile (" + std::to_string(tx) + ", " + std::to_string(ty) + ")");
    return decodeTile(index_.tile(tx, ty), threads);
}

std::vector<std::pair<int, int>> TiledBundleReader::tilesIn(int x, int y, int w, int h) const {
    std::vector<std::pair<int, int>> out;
    const int x0 = std::clamp(x, 0, index_.width), y0 = std::clamp(y, 0, index_.height);
    const int x1 = std::clamp(x + w, 0, index_.width), y1 = std::clamp(y + h, 0, index_.height);
    if (x1 <= x0 || y1 <= y0)
        return out;
    const int T = index_.tileSize;
    for (int ty = y0 / T; ty <= (y1 - 1) / T; ++ty)
        for (int tx = x0 / T; tx <= (x1 - 1) / T; ++tx)
            out.emplace_back(tx, ty);
    return out;
}

Result<Model> TiledBundleReader::region(int x, int y, int w, int h, int& originX, int& originY,
                                        int threads) {
    if (tilesIn(x, y, w, h).empty())
        return Status::error(ErrorCode::InvalidArgument,
                             "the region " + std::to_string(x) + "," + std::to_string(y) + "," +
                                 std::to_string(w) + "," + std::to_string(h) +
                                 " lies outside the " + std::to_string(index_.width) + "x" +
                                 std::to_string(index_.height) + " image");
    // With the tiles within the filter's reach of it: its pixels next to a seam are filtered
    // with the next tile's pixels, as in the whole image.
    const auto tiles =
        tilesIn(x - kSeamReach, y - kSeamReach, w + 2 * kSeamReach, h + 2 * kSeamReach);
    const int cols = tiles.back().first - tiles.front().first + 1;
    const int rows = tiles.back().second - tiles.front().second + 1;
    originX = tiles.front().first * index_.tileSize;
    originY = tiles.front().second * index_.tileSize;
    // Read in file order (one thread), decode in parallel.
    std::vector<std::vector<uint8_t>> bytes(tiles.size());
    for (size_t i = 0; i < tiles.size(); ++i) {
        auto b = readAt(index_.tile(tiles[i].first, tiles[i].second).offset,
                        index_.tile(tiles[i].first, tiles[i].second).size);
        if (!b)
            return b.status();
        bytes[i] = std::move(*b);
    }
    std::vector<Model> models(tiles.size());
    std::vector<Status> st(tiles.size());
    parallelFor(int(tiles.size()), threads, [&](int i, int) {
        const TileEntry& t = index_.tile(tiles[size_t(i)].first, tiles[size_t(i)].second);
        auto chunks = readChunks(bytes[size_t(i)].data(), bytes[size_t(i)].size());
        const std::string where =
            path_ + ": tile at (" + std::to_string(t.x) + ", " + std::to_string(t.y) + "): ";
        if (!chunks) {
            st[size_t(i)] =
                Status::error(chunks.status().code(), where + chunks.status().message());
            return;
        }
        auto meta = tileMeta(index_.meta, t);
        if (!meta) {
            st[size_t(i)] = meta.status();
            return;
        }
        std::vector<Chunk> all;
        all.push_back({bundle::kTagMeta, std::move(*meta)});
        for (Chunk& c : *chunks)
            all.push_back(std::move(c));
        if (!index_.interp.empty())
            all.push_back({bundle::kTagInterp, index_.interp});
        auto model = decodeBundle(writeChunks(all), 1);
        if (!model) {
            st[size_t(i)] = Status::error(model.status().code(), where + model.status().message());
            return;
        }
        models[size_t(i)] = std::move(*model);
        bytes[size_t(i)].clear();
    });
    for (Status& s : st)
        RELUME_TRY(s);
    std::vector<const Model*> ptrs;
    for (const Model& m : models)
        ptrs.push_back(&m);
    return joinTiles(ptrs, cols, rows);
}

Result<Model> joinTiles(const std::vector<const Model*>& tiles, int cols, int rows) {
    if (cols >= 1 && rows >= 1 && tiles.size() == size_t(cols) * rows && tiles.size() == 1) {
        Model one = *tiles[0];
        one.eigenYcc.clear();
        one.meanYcc.clear();
        return one;
    }
    return joinTiles(tiles, cols, rows, 0, 0, INT_MAX, INT_MAX);
}

Result<Model> joinTiles(const std::vector<const Model*>& tiles, int cols, int rows, int x, int y,
                        int w, int h) {
    if (cols < 1 || rows < 1 || tiles.size() != size_t(cols) * rows)
        return Status::error(ErrorCode::InvalidArgument, "joinTiles: wrong tile count");
    for (const Model* t : tiles)
        if (!t)
            return Status::error(ErrorCode::InvalidArgument, "joinTiles: a tile is missing");
    const Model& first = *tiles[0];
    const int B = first.layout.block;
    int k = 0, width = 0, height = 0;
    for (int c = 0; c < cols; ++c)
        width += tiles[size_t(c)]->layout.width;
    for (int r = 0; r < rows; ++r)
        height += tiles[size_t(r) * cols]->layout.height;
    for (const Model* t : tiles) {
        if (t->color != ColorMode::Mixed || t->layout.block != B || t->count != first.count ||
            t->domain != first.domain)
            return Status::error(ErrorCode::FormatError, "tiles of different kinds cannot join");
        k = std::max(k, t->k);
    }
    if (x < 0 || y < 0 || x % B || y % B || x >= width || y >= height || w < 1 || h < 1)
        return Status::error(ErrorCode::InvalidArgument, "joinTiles: a cut off the block grid");
    w = int(std::min<int64_t>(w, width - x));
    h = int(std::min<int64_t>(h, height - y));
    Model out;
    out.layout = BlockLayout(w, h, B);
    out.count = first.count;
    out.k = k;
    out.color = first.color;
    out.transfer = first.transfer;
    out.domain = first.domain;
    out.sourceFormat = first.sourceFormat;
    out.names = first.names;
    out.directions = first.directions;
    out.grid = first.grid;
    out.interpolation = first.interpolation;
    out.codedStep = first.codedStep;
    out.deblock = first.deblock;
    const BlockLayout& L = out.layout;
    const int nc = k, blocks = L.count(), m = out.count;
    const size_t ps = out.planeSize();
    out.eigenRgb.assign(size_t(nc) * ps * 3, 0.0f);
    out.meanRgb.assign(ps * 3, 0.0f);
    out.coeff.assign(size_t(m) * nc * blocks, 0.0f);
    out.rank.assign(size_t(blocks), 0);
    int oy = 0;
    for (int r = 0; r < rows; ++r) {
        int ox = 0;
        for (int c = 0; c < cols; ++c) {
            const Model& t = *tiles[size_t(r) * cols + c];
            const BlockLayout& TL = t.layout;
            if (TL.height != tiles[size_t(r) * cols]->layout.height ||
                TL.width != tiles[size_t(c)]->layout.width || (c + 1 < cols && TL.width % B) ||
                (r + 1 < rows && TL.height % B))
                return Status::error(ErrorCode::FormatError, "tiles do not line up");
            // The tile's padded pixels within the cut's padded ones (in the mosaic's pixels).
            const int px0 = std::max(ox, x), px1 = std::min(ox + TL.paddedWidth, x + L.paddedWidth);
            const int py0 = std::max(oy, y),
                      py1 = std::min(oy + TL.paddedHeight, y + L.paddedHeight);
            if (px1 > px0 && py1 > py0) {
                const size_t tps = t.planeSize();
                const int tnc = t.components();
                for (int comp = 0; comp <= tnc; ++comp) { // tnc: the mean
                    const float* src =
                        comp < tnc ? t.eigenRgb.data() + size_t(comp) * tps * 3 : t.meanRgb.data();
                    float* dst = comp < tnc ? out.eigenRgb.data() + size_t(comp) * ps * 3
                                            : out.meanRgb.data();
                    for (int yy = py0; yy < py1; ++yy)
                        std::memcpy(dst + (size_t(yy - y) * L.paddedWidth + (px0 - x)) * 3,
                                    src + (size_t(yy - oy) * TL.paddedWidth + (px0 - ox)) * 3,
                                    size_t(px1 - px0) * 3 * sizeof(float));
                }
                for (int by = (py0 - oy) / B; by < (py1 - oy) / B; ++by)
                    for (int bx = (px0 - ox) / B; bx < (px1 - ox) / B; ++bx) {
                        const int b = by * TL.blocksX + bx;
                        const int ob = ((oy - y) / B + by) * L.blocksX + (ox - x) / B + bx;
                        out.rank[size_t(ob)] = uint8_t(t.rankOf(0, b));
                        const int tb = TL.count();
                        for (int i = 0; i < m; ++i)
                            for (int comp = 0; comp < tnc; ++comp)
                                out.coeff[(size_t(i) * nc + comp) * blocks + ob] =
                                    t.coeff[(size_t(i) * tnc + comp) * tb + b];
                    }
            }
            ox += TL.width;
        }
        oy += tiles[size_t(r) * cols]->layout.height;
    }
    return out;
}

unsigned marginTiles(const TiledIndex& index, int tx, int ty) {
    unsigned mask = 0;
    for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
            const int x = tx + dx, y = ty + dy;
            if (x >= 0 && y >= 0 && x < index.tilesX && y < index.tilesY)
                mask |= 1u << ((dy + 1) * 3 + dx + 1);
        }
    return mask;
}

Result<Model> tileWithMargins(const std::array<const Model*, 9>& around, TileMargins& margins) {
    margins = {};
    const Model* centre = around[4];
    if (!centre)
        return Status::error(ErrorCode::InvalidArgument, "tileWithMargins: no tile");
    const int B = centre->layout.block;
    // The columns (left, centre, right) and rows (top, centre, bottom) taken.
    const bool left = around[3], right = around[5], top = around[1], bottom = around[7];
    const int c0 = left ? 0 : 1, c1 = right ? 2 : 1, r0 = top ? 0 : 1, r1 = bottom ? 2 : 1;
    std::vector<const Model*> tiles;
    for (int r = r0; r <= r1; ++r)
        for (int c = c0; c <= c1; ++c) {
            const Model* t = around[size_t(r * 3 + c)];
            if (!t)
                return Status::error(ErrorCode::InvalidArgument,
                                     "tileWithMargins: a corner tile is missing");
            tiles.push_back(t);
        }
    if (left)
        margins.left = std::min(B, around[3]->layout.width);
    if (top)
        margins.top = std::min(B, around[1]->layout.height);
    if (right)
        margins.right = std::min(kSeamReach, around[5]->layout.width);
    if (bottom)
        margins.bottom = std::min(kSeamReach, around[7]->layout.height);
    if (margins.left % B || margins.top % B)
        return Status::error(ErrorCode::FormatError, "tiles do not line up");
    const int x = left ? around[3]->layout.width - margins.left : 0;
    const int y = top ? around[1]->layout.height - margins.top : 0;
    return joinTiles(tiles, c1 - c0 + 1, r1 - r0 + 1, x, y,
                     margins.left + centre->layout.width + margins.right,
                     margins.top + centre->layout.height + margins.bottom);
}

ImageF cropImage(const ImageF& img, int x, int y, int w, int h) {
    const int x0 = std::clamp(x, 0, img.width), y0 = std::clamp(y, 0, img.height);
    const int x1 = std::clamp(x + w, 0, img.width), y1 = std::clamp(y + h, 0, img.height);
    ImageF out(std::max(0, x1 - x0), std::max(0, y1 - y0), img.channels);
    for (int yy = y0; yy < y1; ++yy)
        std::memcpy(out.data.data() + size_t(yy - y0) * out.width * img.channels,
                    img.data.data() + (size_t(yy) * img.width + x0) * img.channels,
                    size_t(out.width) * img.channels * sizeof(float));
    return out;
}

uint64_t modelBytes(const Model& m) {
    return (m.eigenRgb.size() + m.meanRgb.size() + m.eigenYcc.size() + m.meanYcc.size() +
            m.coeff.size()) *
               sizeof(float) +
           m.rank.size();
}

// --- the viewer's cache -------------------------------------------------------------------------

Result<std::unique_ptr<TiledViewer>> TiledViewer::open(const std::string& path, uint64_t cacheBytes,
                                                       int threads) {
    auto reader = TiledBundleReader::open(path);
    if (!reader)
        return reader.status();
    std::unique_ptr<TiledViewer> v(new TiledViewer());
    v->reader_ = std::move(*reader);
    v->cap_ = cacheBytes;
    v->threads_ = threads;
    auto ov = v->reader_->overview(threads);
    if (!ov)
        return ov.status();
    v->overview_ = std::make_shared<const Model>(std::move(*ov));
    return v;
}

Result<std::shared_ptr<const Model>> TiledViewer::tile(int tx, int ty) {
    const int id = ty * reader_->index().tilesX + tx;
    ++clock_;
    for (Entry& e : cache_)
        if (e.tile == id) {
            e.used = clock_;
            return e.model;
        }
    auto model = reader_->tile(tx, ty, threads_);
    if (!model)
        return model.status();
    ++decodes_;
    Entry e;
    e.tile = id;
    e.bytes = modelBytes(*model);
    e.model = std::make_shared<const Model>(std::move(*model));
    e.used = clock_;
    // Evict the least recently used until the new one fits (the new one is always kept).
    while (!cache_.empty() && cachedBytes_ + e.bytes > cap_) {
        auto lru = std::min_element(cache_.begin(), cache_.end(),
                                    [](const Entry& a, const Entry& b) { return a.used < b.used; });
        cachedBytes_ -= lru->bytes;
        cache_.erase(lru);
    }
    cachedBytes_ += e.bytes;
    cache_.push_back(e);
    return e.model;
}

Result<ImageF> TiledViewer::relightRegion(std::span<const Light> lights, int x, int y, int w,
                                          int h) {
    if (reader_->tilesIn(x, y, w, h).empty())
        return Status::error(ErrorCode::InvalidArgument, "the region lies outside the image");
    const auto tiles = reader_->tilesIn(x - kSeamReach, y - kSeamReach, w + 2 * kSeamReach,
                                        h + 2 * kSeamReach); // as region()
    const int cols = tiles.back().first - tiles.front().first + 1;
    const int rows = tiles.back().second - tiles.front().second + 1;
    std::vector<std::shared_ptr<const Model>> held;
    std::vector<const Model*> ptrs;
    for (const auto& [tx, ty] : tiles) {
        auto t = tile(tx, ty);
        if (!t)
            return t.status();
        held.push_back(*t);
        ptrs.push_back(held.back().get());
    }
    auto joined = joinTiles(ptrs, cols, rows);
    if (!joined)
        return joined.status();
    const int ox = tiles.front().first * reader_->index().tileSize;
    const int oy = tiles.front().second * reader_->index().tileSize;
    RelightEngine engine(std::make_shared<const Model>(std::move(*joined)));
    const ImageF full = engine.relight(lights, threads_);
    return cropImage(full, x - ox, y - oy, w, h);
}

Result<Model> TiledViewer::tileWithMargins(int tx, int ty, TileMargins& margins) {
    const TiledIndex& ix = reader_->index();
    if (tx < 0 || ty < 0 || tx >= ix.tilesX || ty >= ix.tilesY)
        return Status::error(ErrorCode::InvalidArgument,
                             "no tile (" + std::to_string(tx) + ", " + std::to_string(ty) + ")");
    const unsigned mask = marginTiles(ix, tx, ty);
    std::array<std::shared_ptr<const Model>, 9> held;
    std::array<const Model*, 9> around{};
    for (int i = 0; i < 9; ++i) {
        if (!(mask & (1u << i)))
            continue;
        auto t = tile(tx + i % 3 - 1, ty + i / 3 - 1);
        if (!t)
            return t.status();
        held[size_t(i)] = *t;
        around[size_t(i)] = held[size_t(i)].get();
    }
    return relume::tileWithMargins(around, margins);
}

Result<ImageF> TiledViewer::relightTile(std::span<const Light> lights, int tx, int ty) {
    TileMargins mg;
    auto model = tileWithMargins(tx, ty, mg);
    if (!model)
        return model.status();
    const int w = model->layout.width - mg.left - mg.right;
    const int h = model->layout.height - mg.top - mg.bottom;
    RelightEngine engine(std::make_shared<const Model>(std::move(*model)));
    return cropImage(engine.relight(lights, threads_), mg.left, mg.top, w, h);
}

} // namespace relume
