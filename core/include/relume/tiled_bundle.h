// The tiled, multi-resolution bundle (format version 2, core/BUNDLE_FORMAT.md): the image cut
// into independently decodable spatial tiles, each coded by the encoder as its own stream, an
// index, and an overview level (the whole image downsampled, coded the same way) that a viewer
// shows first. Reading a region reads only the header, the index and the tiles it covers.
//
// Encoding it from files is out of core: the stack is read band by band (one row of tiles, the
// rows of every image that band needs), the band's tiles are encoded and written, and the band
// is dropped, so memory is bounded by a budget whatever the image size. The output is the same
// bytes whatever the budget and the thread count, and the same as encoding the stack in memory.
#pragma once

#include "relume/bundle.h"
#include "relume/dataset.h"
#include "relume/encoder.h"
#include "relume/model.h"
#include "relume/progress.h"
#include "relume/relight.h"
#include "relume/status.h"

#include <array>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace relume {

inline constexpr uint32_t kTiledVersion = 2; // header version of a tiled bundle
inline constexpr size_t kTiledHeaderSize = 40;

struct TiledOptions {
    int tileSize = 256;    // pixels, a multiple of the block (16 by default), 16..4096
    int overviewMax = 256; // the overview's longest side is at most this (halved at least once)
    // Out-of-core encode: the most the encode may add to the process's memory (bytes; 0: no
    // bound, the stack is read whole as `encode` does without tiles).
    uint64_t memoryBudget = 0;
};

// Images larger than this are tiled by default (relume-cli encode without --tile): 16 MP.
inline constexpr uint64_t kTileByDefaultPixels = uint64_t(4096) * 4096;
// What --memory defaults to: half the machine's memory, at most 8 GiB, at least 256 MiB.
uint64_t defaultMemoryBudget();
// Parses "2G", "512M", "300K", "1000000" (bytes); false on anything else.
bool parseByteSize(const std::string& text, uint64_t& out);

// The downsampling factor of the overview: the smallest power of two f >= 2 with both sides
// / f at most overviewMax (and f <= tileSize, so every overview pixel lies in one tile).
int overviewFactor(int width, int height, int tileSize, int overviewMax);

struct TileEntry {
    int x = 0, y = 0, width = 0, height = 0; // in image pixels
    uint64_t offset = 0, size = 0;           // of its stream in the file
    int k = 0;                               // META k of its stream
    int method = 1;                          // META method of its stream (1 or 2)
};

struct TiledIndex {
    int width = 0, height = 0;
    int tileSize = 0, tilesX = 0, tilesY = 0;
    int overviewFactor = 1, overviewWidth = 0, overviewHeight = 0;
    uint64_t overviewOffset = 0, overviewSize = 0;
    std::vector<uint8_t> meta;    // the overview's META payload: the tiles' header, less size/k
    std::vector<uint8_t> interp;  // the INTP payload every tile relights with (empty: piecewise)
    std::vector<TileEntry> tiles; // row-major, tilesX * tilesY
    uint64_t fileBytes = 0;
    uint64_t indexOffset = 0, indexSize = 0;

    const TileEntry& tile(int tx, int ty) const { return tiles[size_t(ty) * tilesX + tx]; }
};

struct TiledEncodeStats {
    int tilesX = 0, tilesY = 0, tileSize = 0;
    int overviewWidth = 0, overviewHeight = 0, overviewFactor = 1;
    uint64_t bundleBytes = 0, overviewBytes = 0, tileBytes = 0, indexBytes = 0;
    uint64_t inputBytes = 0;   // m * W * H * 3 at 8 bits
    int bands = 0;             // band passes over the files (groups of tile columns count apart)
    int columnGroups = 1;      // tile-column groups per band row (1: whole rows fit the budget)
    uint64_t budget = 0;       // the working budget used (0: unbounded)
    uint64_t plannedBytes = 0; // the working memory the plan expects at its peak
    std::vector<PhaseTime> phases;
    double totalSeconds = 0;
    std::vector<std::string> warnings; // from reading the light file and images
};

// Whether the bytes begin a tiled bundle (the magic and version 2).
bool isTiledBundle(std::span<const uint8_t> head);
bool isTiledBundleFile(const std::string& path);

// Encodes a stack held in memory into a tiled bundle at `path` (written to a temporary file and
// renamed when complete). Profile rd only: its quality sets every step and the ranks' slope
// independently of the data, so tiles coded apart share them; the interpolation between the
// lights is chosen once, on the overview, and used by every tile.
Result<TiledEncodeStats> encodeTiled(const DataSet& data, const EncodeSettings& settings,
                                     const TiledOptions& options, const std::string& path,
                                     const ProgressFn& progress = {});
// The same from a light file and its images, read band by band under options.memoryBudget
// (0: read whole, then as encodeTiled). Same bytes as encodeTiled of loadDataSet(input).
Result<TiledEncodeStats> encodeTiledFiles(const std::string& input, const LoadOptions& load,
                                          const EncodeSettings& settings,
                                          const TiledOptions& options, const std::string& path,
                                          const ProgressFn& progress = {});

// Reads a tiled bundle piecewise: the header and index on open, then only what is asked for.
// Every read is counted (bytesRead), so a caller can check what a region cost.
class TiledBundleReader {
public:
    static Result<std::unique_ptr<TiledBundleReader>> open(const std::string& path);
    ~TiledBundleReader();

    const TiledIndex& index() const { return index_; }
    const std::string& path() const { return path_; }
    uint64_t bytesRead() const { return bytesRead_; }
    // Header fields (layout of the whole image, names, directions, settings) for `info`.
    Result<BundleInfo> info() const;

    // The overview level: a Model of overviewWidth x overviewHeight (the same lights).
    Result<Model> overview(int threads = 0);
    // One tile: a Model of that tile's size.
    Result<Model> tile(int tx, int ty, int threads = 0);
    // Tiles (tx, ty) that the pixel rectangle touches, row-major.
    std::vector<std::pair<int, int>> tilesIn(int x, int y, int w, int h) const;
    // One Model of the tile-aligned rectangle that covers (x, y, w, h) and the kSeamReach
    // pixels around it (decoding only its tiles, in parallel), and that rectangle's origin:
    // relit and rebuilt as one image, the deblocking filter runs across the tile seams as in an
    // untiled bundle, so the region's pixels are the whole image's. Its eigenimages
    // and mean are held as RGB only (eigenYcc, meanYcc empty).
    Result<Model> region(int x, int y, int w, int h, int& originX, int& originY, int threads = 0);

private:
    TiledBundleReader() = default;
    Result<std::vector<uint8_t>> readAt(uint64_t offset, uint64_t size);
    Result<Model> decodeTile(const TileEntry& t, int threads);

    std::string path_;
    std::FILE* file_ = nullptr;
    TiledIndex index_;
    uint64_t bytesRead_ = 0;
};

// Joins decoded tiles (row-major, cols x rows, as `region` does) into one Model.
Result<Model> joinTiles(const std::vector<const Model*>& tiles, int cols, int rows);
// The part (x, y, w, h) of the joined tiles, the same as joinTiles then cut there (x and y
// multiples of the block, the rest clamped to the mosaic); only that part is copied.
Result<Model> joinTiles(const std::vector<const Model*>& tiles, int cols, int rows, int x, int y,
                        int w, int h);

// Tiles relit one by one as the whole image is. The deblocking filter (relume/deblock.h) runs
// across every block edge of the image, tile seams included, and reads two pixels each side of
// an edge: a tile relit alone leaves its seams unfiltered. Relit with a margin of its
// neighbours' pixels and cut back, its pixels are those of the whole image relit (float
// rounding aside). The margin is one block on the left and top (a Model's blocks start at its
// origin) and kSeamReach pixels on the right and bottom.
inline constexpr int kSeamReach = 2;
struct TileMargins {
    int left = 0, top = 0, right = 0, bottom = 0; // pixels of the neighbours around the tile
};
// The tile around[4] with its neighbours' pixels: around holds the 3 x 3 tiles about it,
// row-major (nullptr: none there, at the image's edge, or not at hand: that side stays the
// tile's own edge, unfiltered). A corner tile must be given where both its sides are. The
// margins taken are returned in `margins`; the tile's pixels start at (left, top).
Result<Model> tileWithMargins(const std::array<const Model*, 9>& around, TileMargins& margins);
// Which of the 3 x 3 tiles about (tx, ty) the grid has (bit i: around[i]; bit 4, the tile).
unsigned marginTiles(const TiledIndex& index, int tx, int ty);

// A crop of an image (clamped to it).
ImageF cropImage(const ImageF& img, int x, int y, int w, int h);

// For a viewer: the overview, and the tiles of any region decoded on demand, the decoded ones
// kept in an LRU cache under a memory cap (the studio's pan and zoom).
class TiledViewer {
public:
    static Result<std::unique_ptr<TiledViewer>>
    open(const std::string& path, uint64_t cacheBytes = uint64_t(512) << 20, int threads = 0);
    const TiledIndex& index() const { return reader_->index(); }
    const TiledBundleReader& reader() const { return *reader_; }
    std::shared_ptr<const Model> overview() const { return overview_; }
    // The decoded tile (from the cache, else read and decoded, evicting the least recently
    // used tiles beyond the cap; the one returned stays valid while the caller holds it).
    Result<std::shared_ptr<const Model>> tile(int tx, int ty);
    // The region relit: linear RGB, w x h (clamped to the image), at full resolution.
    Result<ImageF> relightRegion(std::span<const Light> lights, int x, int y, int w, int h);
    // Tile (tx, ty) with its neighbours' margins (tileWithMargins; the neighbours decoded
    // through the cache), and one tile relit alone with them and cut back: its pixels as
    // relightRegion of the whole image gives them, seams included.
    Result<Model> tileWithMargins(int tx, int ty, TileMargins& margins);
    Result<ImageF> relightTile(std::span<const Light> lights, int tx, int ty);
    uint64_t cachedBytes() const { return cachedBytes_; }
    int cachedTiles() const { return int(cache_.size()); }
    uint64_t decodes() const { return decodes_; }

private:
    TiledViewer() = default;
    struct Entry {
        int tile = 0;
        std::shared_ptr<const Model> model;
        uint64_t bytes = 0;
        uint64_t used = 0;
    };
    std::unique_ptr<TiledBundleReader> reader_;
    std::shared_ptr<const Model> overview_;
    std::vector<Entry> cache_;
    uint64_t cap_ = 0, cachedBytes_ = 0, clock_ = 0, decodes_ = 0;
    int threads_ = 0;
};

// Bytes a decoded Model holds (its planes and coefficients).
uint64_t modelBytes(const Model& m);

} // namespace relume
