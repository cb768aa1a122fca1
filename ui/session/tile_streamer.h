// A tiled bundle (format version 2) open in the studio: its overview, shown first, and the
// full-resolution tiles the preview asks for as the view pans and zooms, decoded on a worker
// thread of its own through relume::TiledViewer (an LRU cache of decoded tiles under a byte cap).
// Each request names the tiles the view needs now, in the order to decode them, and replaces the
// previous one: a tile of an older view that is not decoded yet is skipped. Qt-free; the
// previews hand the results to their own thread.
#pragma once

#include "relume/relight.h"
#include "relume/status.h"
#include "relume/tiled_bundle.h"

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

namespace relume::ui {

// One decoded tile and its relighting engine (immutable; shared with the previews). The model
// relit is the tile with margins of its neighbours' pixels (relume::tileWithMargins), so that
// the deblocking filter runs across its seams as in the whole image: the tile's own pixels
// start at (margins.left, margins.top) of it. A tile is delivered first alone (no margins: its
// seams unfiltered) when its neighbours are not decoded yet, and again with them once they are.
struct DecodedTile {
    int index = 0;                              // row-major in the tile grid
    int x = 0, y = 0, width = 0, height = 0;    // in image pixels
    std::shared_ptr<const relume::Model> model; // relit: the tile and its margins
    std::shared_ptr<const relume::RelightEngine> engine;
    std::shared_ptr<const relume::Model> tile; // the tile alone, as decoded
    relume::TileMargins margins;
    unsigned around = 1u << 4; // the tiles of the 3 x 3 about it the margins took (marginTiles)
    uint64_t serial = 0;       // unique per build (a preview's textures know what they hold)
};
using TilePtr = std::shared_ptr<const DecodedTile>;

// The tiles of the 3 x 3 about `tile` whose pixels the view's pixels of it need (marginTiles'
// bits): those of the grid in `wanted` (a request, a preview's plan), the tile itself included.
unsigned seamTiles(const relume::TiledIndex& index, int tile, const std::vector<int>& wanted);
// Whether the tile was relit with every neighbour `wanted` needs for its seams.
inline bool seamed(const DecodedTile& t, const relume::TiledIndex& index,
                   const std::vector<int>& wanted) {
    const unsigned need = seamTiles(index, t.index, wanted);
    return (t.around & need) == need;
}

class TileStreamer {
public:
    // The default cap of the decoded tiles kept (bytes of their planes and coefficients).
    static constexpr uint64_t kDefaultCacheBytes = uint64_t(512) << 20;

    // Opens the bundle and decodes its overview (on the caller's thread).
    static relume::Result<std::shared_ptr<TileStreamer>>
    open(const std::string& path, uint64_t cacheBytes = kDefaultCacheBytes, int threads = 0);
    ~TileStreamer(); // stops the worker (a tile being decoded is finished first)

    const relume::TiledIndex& index() const { return index_; }
    const std::string& path() const { return path_; }
    std::shared_ptr<const relume::Model> overview() const { return overview_; }
    int tileCount() const { return int(index_.tiles.size()); }
    // How many decoded tiles the cache holds at most (estimated from the overview: the same
    // components per pixel), at least 4: a view that needs more shows the overview.
    int tileBudget() const { return tileBudget_; }

    // Called on the worker thread, once per tile of the request that is ready (from the cache
    // or decoded), in the request's order.
    using ReadyFn = std::function<void(const TilePtr&)>;
    // Replaces what is wanted: the tiles (row-major indices), and where to deliver them.
    void request(std::vector<int> tiles, ReadyFn ready);
    // Stops delivering (a preview that goes away or shows another bundle).
    void cancel() { request({}, {}); }

    // Every tile decoded so far, in order (a tile decoded again after its eviction counts
    // again): what the views cost. Thread-safe.
    std::vector<int> decodedTiles() const;
    uint64_t cachedBytes() const;
    uint64_t bytesRead() const;
    // The last decode error (empty: none).
    std::string lastError() const;

private:
    TileStreamer() = default;
    void w_loop();
    std::shared_ptr<const relume::Model> w_base(int tile);
    TilePtr w_build(int tile, unsigned around);

    std::string path_;
    relume::TiledIndex index_; // a copy: read by any thread
    std::shared_ptr<const relume::Model> overview_;
    int tileBudget_ = 4;

    mutable std::mutex mutex_; // guards everything below but the viewer (worker only)
    std::condition_variable wake_;
    std::vector<int> wanted_;
    ReadyFn ready_;
    uint64_t generation_ = 0;
    bool stopping_ = false;
    std::vector<int> decoded_;
    std::string error_;
    uint64_t cachedBytes_ = 0, bytesRead_ = 0;
    // Engines of the tiles a preview still holds (the models live in the viewer's cache).
    std::unordered_map<int, std::weak_ptr<const DecodedTile>> live_;
    uint64_t serial_ = 0;
    // The worker's: the request's tiles decoded so far (the margins' source), and what was
    // delivered of each for it.
    std::unordered_map<int, std::shared_ptr<const relume::Model>> w_got_;
    std::unordered_map<int, unsigned> w_sent_;

    std::unique_ptr<relume::TiledViewer> viewer_; // the worker's only
    std::thread thread_;
};

} // namespace relume::ui
