#include "cmd_tiled.h"

#include "commands.h"
#include "json.h"
#include "report.h"

#include "relume/bundle.h"
#include "relume/image_io.h"
#include "relume/light_file.h"
#include "relume/tiled_bundle.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sys/resource.h>
#include <unistd.h>

namespace relume::cli {

namespace {

int failure(const char* cmd, const Status& s) {
    std::fprintf(stderr, "relume-cli %s: %s\n", cmd, s.message().c_str());
    return 1;
}

int usage(const char* cmd, const std::string& message) {
    std::fprintf(stderr, "relume-cli %s: %s (see relume-cli --help)\n", cmd, message.c_str());
    return 2;
}

// Resident memory now and at its peak (bytes).
uint64_t residentBytes() {
    std::ifstream in("/proc/self/statm");
    unsigned long long size = 0, resident = 0;
    if (in >> size >> resident)
        return uint64_t(resident) * uint64_t(::sysconf(_SC_PAGESIZE));
    return 0;
}

uint64_t peakResidentBytes() {
    rusage ru{};
    ::getrusage(RUSAGE_SELF, &ru);
    return uint64_t(ru.ru_maxrss) * 1024;
}

std::string mib(uint64_t bytes) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f MiB", double(bytes) / 1048576.0);
    return buf;
}

// The first image's size and the stack's bytes as stored, from the headers alone.
Status peekInput(const std::string& input, int& width, int& height, uint64_t& stackBytes) {
    auto lp = findLightFile(input);
    if (!lp)
        return lp.status();
    auto entries = parseLightFile(*lp);
    if (!entries)
        return entries.status();
    auto info = readImageInfo(entries->front().path);
    if (!info)
        return info.status();
    width = info->width;
    height = info->height;
    const int bps = info->format == SampleFormat::UInt8    ? 1
                    : info->format == SampleFormat::UInt16 ? 2
                                                           : 4;
    stackBytes = uint64_t(entries->size()) * width * height * 3 * bps;
    return Status::ok();
}

} // namespace

int encodeTiledIfAsked(const std::string& input, const std::string& out, const EncodeSettings& s,
                       const LoadOptions& load, const std::string& tileOption,
                       const std::string& memoryOption, const std::string& overviewOption,
                       bool json, bool hasTarget) {
    int tile = -1; // -1: decide by size
    if (!tileOption.empty()) {
        try {
            size_t used = 0;
            tile = std::stoi(tileOption, &used);
            if (used != tileOption.size() || tile < 0 || tile > 4096)
                throw 0;
        } catch (...) {
            return usage("encode", "--tile must be a tile size in pixels (0: no tiles), got '" +
                                       tileOption + "'");
        }
        if (tile == 0)
            return -1;
        const int block = fixedBlock(s); // auto codes 16 in tiles
        if (tile % block != 0 || tile < 16)
            return usage("encode", "--tile must be a multiple of the block (" +
                                       std::to_string(block) + ") and at least 16");
    }
    uint64_t budget = defaultMemoryBudget();
    if (!memoryOption.empty() && !parseByteSize(memoryOption, budget))
        return usage("encode", "--memory must be a byte count with an optional K, M or G suffix "
                               "(0: no bound), got '" +
                                   memoryOption + "'");
    if (tile < 0) {
        int w = 0, h = 0;
        uint64_t stackBytes = 0;
        if (!peekInput(input, w, h, stackBytes))
            return -1; // the usual encode reports the error
        const bool large = uint64_t(w) * h > kTileByDefaultPixels;
        // An untiled encode holds the stack and about half as much again.
        const bool overBudget = budget > 0 && stackBytes + stackBytes / 2 > budget;
        if (!large && !overBudget)
            return -1;
        if (s.profile != Profile::Rd || hasTarget)
            return -1; // tiles are rd at a fixed quality; the usual encode goes on
        tile = 256;
        std::fprintf(
            stderr,
            "relume-cli: note: %s, so the bundle is tiled (256 px tiles; --tile 0: "
            "untiled)\n",
            large ? "the images exceed 16 megapixels"
                  : ("the stack (" + mib(stackBytes) + ") does not fit --memory " + mib(budget))
                        .c_str());
    }
    if (hasTarget)
        return usage("encode", "--target-psnr and --target-size do not go with --tile (the "
                               "tiles are coded at one --quality)");
    if (s.profile != Profile::Rd)
        return usage("encode", "--tile needs profile rd");

    TiledOptions o;
    o.tileSize = tile;
    o.memoryBudget = budget;
    if (!overviewOption.empty()) {
        try {
            size_t used = 0;
            o.overviewMax = std::stoi(overviewOption, &used);
            if (used != overviewOption.size() || o.overviewMax < 16 || o.overviewMax > 65536)
                throw 0;
        } catch (...) {
            return usage("encode", "--overview must be a side in pixels from 16, got '" +
                                       overviewOption + "'");
        }
    }
    const uint64_t startRss = residentBytes();
    auto r = encodeTiledFiles(input, load, s, o, out, terminalProgress());
    if (!r)
        return r.status().code() == ErrorCode::InvalidArgument
                   ? usage("encode", r.status().message())
                   : failure("encode", r.status());
    for (const std::string& w : r->warnings)
        std::fprintf(stderr, "relume-cli: warning: %s\n", w.c_str());
    const uint64_t peak = peakResidentBytes();
    const TiledEncodeStats& t = *r;
    if (json) {
        Json j;
        j["bundle"] = out;
        j["bytes"] = t.bundleBytes;
        j["input_bytes"] = t.inputBytes;
        j["ratio"] = double(t.inputBytes) / double(t.bundleBytes);
        j["tiles"] = {
            {"size", t.tileSize}, {"x", t.tilesX}, {"y", t.tilesY}, {"bytes", t.tileBytes}};
        j["overview"] = {{"width", t.overviewWidth},
                         {"height", t.overviewHeight},
                         {"factor", t.overviewFactor},
                         {"bytes", t.overviewBytes}};
        j["index_bytes"] = t.indexBytes;
        j["memory"] = {{"budget", t.budget},     {"planned", t.plannedBytes},
                       {"peak_rss", peak},       {"start_rss", startRss},
                       {"band_passes", t.bands}, {"column_groups", t.columnGroups}};
        j["evaluated"] = false;
        j["evaluation"] = "skipped: a tiled encode is not evaluated";
        Json& seconds = j["seconds"];
        for (const auto& p : t.phases)
            seconds[p.name] = p.seconds;
        seconds["total"] = t.totalSeconds;
        std::fputs(jsonText(j).c_str(), stdout);
        return 0;
    }
    std::printf("tiled        %d x %d tiles of %d px, overview %dx%d (1/%d)\n", t.tilesX, t.tilesY,
                t.tileSize, t.overviewWidth, t.overviewHeight, t.overviewFactor);
    std::printf("bundle       %s: %llu bytes (tiles %llu, overview %llu, header+index %llu)\n",
                out.c_str(), (unsigned long long)t.bundleBytes, (unsigned long long)t.tileBytes,
                (unsigned long long)t.overviewBytes, (unsigned long long)t.indexBytes);
    std::printf("ratio        %.1f:1 against the raw 8-bit pixels\n",
                double(t.inputBytes) / double(t.bundleBytes));
    if (t.budget > 0)
        std::printf("memory       budget %s, planned %s, %d band passes (%d column group%s); "
                    "peak RSS %s (%s at start)\n",
                    mib(t.budget).c_str(), mib(t.plannedBytes).c_str(), t.bands, t.columnGroups,
                    t.columnGroups == 1 ? "" : "s", mib(peak).c_str(), mib(startRss).c_str());
    else
        std::printf("memory       unbounded (the stack read whole); peak RSS %s\n",
                    mib(peak).c_str());
    std::printf("PSNR         not evaluated (a tiled encode skips the evaluation)\n");
    std::printf("time        ");
    for (const auto& p : t.phases)
        std::printf(" %s %.2f s,", p.name.c_str(), p.seconds);
    std::printf(" total %.2f s\n", t.totalSeconds);
    return 0;
}

Result<RegionModel> loadRegion(const std::string& path, const std::string& region, int threads,
                               ModelPlanes planes) {
    RegionModel r;
    int x = 0, y = 0, w = 0, h = 0;
    const bool hasRegion = !region.empty();
    if (hasRegion) {
        int n = 0;
        if (std::sscanf(region.c_str(), "%d,%d,%d,%d%n", &x, &y, &w, &h, &n) != 4 ||
            n != int(region.size()) || x < 0 || y < 0 || w < 1 || h < 1)
            return Status::error(ErrorCode::InvalidArgument,
                                 "--region must be X,Y,W,H (pixels, W and H at least 1), got '" +
                                     region + "'");
    }
    if (isTiledBundleFile(path)) {
        auto reader = TiledBundleReader::open(path);
        if (!reader)
            return reader.status();
        TiledBundleReader& rd = **reader;
        const TiledIndex& ix = rd.index();
        if (!hasRegion) {
            w = ix.width;
            h = ix.height;
        }
        if (x >= ix.width || y >= ix.height)
            return Status::error(ErrorCode::InvalidArgument,
                                 "--region " + region + " lies outside the " +
                                     std::to_string(ix.width) + "x" + std::to_string(ix.height) +
                                     " image of " + path);
        w = std::min(w, ix.width - x);
        h = std::min(h, ix.height - y);
        int ox = 0, oy = 0;
        auto model = rd.region(x, y, w, h, ox, oy, threads);
        if (!model)
            return model.status();
        r.model = std::move(*model);
        r.tiled = true;
        r.cropped = true;
        r.cropX = x - ox;
        r.cropY = y - oy;
        r.cropW = w;
        r.cropH = h;
        r.bytesRead = rd.bytesRead();
        r.fileBytes = ix.fileBytes;
        r.tilesRead = int(rd.tilesIn(x - kSeamReach, y - kSeamReach, w + 2 * kSeamReach,
                                     h + 2 * kSeamReach)
                              .size()); // as region()
        r.tilesTotal = int(ix.tiles.size());
        return r;
    }
    auto model = loadBundle(path, threads, planes);
    if (!model)
        return model.status();
    r.model = std::move(*model);
    if (hasRegion) {
        const int W = r.model.layout.width, H = r.model.layout.height;
        if (x >= W || y >= H)
            return Status::error(ErrorCode::InvalidArgument,
                                 "--region " + region + " lies outside the " + std::to_string(W) +
                                     "x" + std::to_string(H) + " image of " + path);
        r.cropped = true;
        r.cropX = x;
        r.cropY = y;
        r.cropW = std::min(w, W - x);
        r.cropH = std::min(h, H - y);
    }
    return r;
}

std::string regionNote(const RegionModel& r) {
    if (!r.tiled)
        return {};
    char buf[160];
    std::snprintf(buf, sizeof buf, "read %llu of %llu bytes (%d of %d tiles)",
                  (unsigned long long)r.bytesRead, (unsigned long long)r.fileBytes, r.tilesRead,
                  r.tilesTotal);
    return buf;
}

ImageF cropToRegion(const RegionModel& r, const ImageF& img) {
    if (!r.cropped)
        return img;
    return cropImage(img, r.cropX, r.cropY, r.cropW, r.cropH);
}

bool tiledBundleInfo(const std::string& path, BundleInfo& out) {
    if (!isTiledBundleFile(path))
        return false;
    auto reader = TiledBundleReader::open(path);
    if (!reader)
        return true; // loadRegion reports the error
    auto info = (*reader)->info();
    if (info)
        out = std::move(*info);
    return true;
}

int infoTiled(const std::string& path, bool json) {
    if (!isTiledBundleFile(path))
        return -1;
    auto reader = TiledBundleReader::open(path);
    if (!reader)
        return failure("info", reader.status());
    auto info = (*reader)->info();
    if (!info)
        return failure("info", info.status());
    const TiledIndex& ix = (*reader)->index();
    uint64_t minB = UINT64_MAX, maxB = 0, sum = 0;
    for (const TileEntry& t : ix.tiles) {
        minB = std::min(minB, t.size);
        maxB = std::max(maxB, t.size);
        sum += t.size;
    }
    const double mean = ix.tiles.empty() ? 0 : double(sum) / double(ix.tiles.size());
    if (json) {
        // The tiling, then the shared header as `info` prints a plain bundle's.
        Json tiling;
        tiling["tile_size"] = ix.tileSize;
        tiling["tiles_x"] = ix.tilesX;
        tiling["tiles_y"] = ix.tilesY;
        tiling["tile_bytes_min"] = minB;
        tiling["tile_bytes_max"] = maxB;
        tiling["tile_bytes_mean"] = mean;
        tiling["overview"] = {{"width", ix.overviewWidth},
                              {"height", ix.overviewHeight},
                              {"factor", ix.overviewFactor},
                              {"bytes", ix.overviewSize}};
        tiling["index_bytes"] = ix.indexSize;
        tiling["shared_interpolation"] = ix.interp.empty() ? "piecewise" : "kernel";
        Json j;
        j["path"] = path;
        j["bytes"] = ix.fileBytes;
        j["version"] = kTiledVersion;
        j["tiled"] = true;
        j["tiling"] = std::move(tiling);
        j["header"] = Json::parse(infoJson(*info, path));
        const std::string base = jsonText(j);
        std::fputs(base.c_str(), stdout);
        return 0;
    }
    std::string text = infoText(*info, path);
    const std::string v1 = "format version 1";
    size_t at = text.find(v1);
    if (at != std::string::npos)
        text.replace(at, v1.size(), "format version 2 (tiled)");
    at = text.find("chunks");
    if (at != std::string::npos)
        text.erase(at);
    std::fputs(text.c_str(), stdout);
    std::printf("tiles        %d x %d of %d px (%zu tiles), %llu..%llu bytes each (mean %.0f)\n",
                ix.tilesX, ix.tilesY, ix.tileSize, ix.tiles.size(), (unsigned long long)minB,
                (unsigned long long)maxB, mean);
    std::printf("overview     %dx%d (1/%d of each side), %llu bytes\n", ix.overviewWidth,
                ix.overviewHeight, ix.overviewFactor, (unsigned long long)ix.overviewSize);
    std::printf("index        %llu bytes; interpolation %s, chosen on the overview\n",
                (unsigned long long)ix.indexSize, ix.interp.empty() ? "piecewise" : "kernel");
    return 0;
}

} // namespace relume::cli
