#include "session/tile_streamer.h"

#include <algorithm>
#include <utility>

namespace relume::ui {

relume::Result<std::shared_ptr<TileStreamer>> TileStreamer::open(const std::string& path,
                                                                 uint64_t cacheBytes, int threads) {
    auto viewer = relume::TiledViewer::open(path, cacheBytes, threads);
    if (!viewer)
        return viewer.status();
    std::shared_ptr<TileStreamer> s(new TileStreamer());
    s->path_ = path;
    s->viewer_ = std::move(*viewer);
    s->index_ = s->viewer_->index();
    s->overview_ = s->viewer_->overview();
    s->bytesRead_ = s->viewer_->reader().bytesRead();
    const relume::TiledIndex& x = s->index_;
    const double perPixel = double(relume::modelBytes(*s->overview_)) /
                            std::max(1.0, double(x.overviewWidth) * x.overviewHeight);
    const double tileBytes = perPixel * double(x.tileSize) * x.tileSize * 1.25; // + the engine
    s->tileBudget_ = int(std::clamp(double(cacheBytes) / std::max(1.0, tileBytes), 4.0, 4096.0));
    s->thread_ = std::thread([p = s.get()] { p->w_loop(); });
    return s;
}

TileStreamer::~TileStreamer() {
    {
        std::lock_guard lock(mutex_);
        stopping_ = true;
        ready_ = nullptr;
    }
    wake_.notify_all();
    if (thread_.joinable()) {
        if (thread_.get_id() == std::this_thread::get_id())
            thread_.detach(); // the last holder let go inside a delivery: it ends on its own
        else
            thread_.join();
    }
}

void TileStreamer::request(std::vector<int> tiles, ReadyFn ready) {
    {
        std::lock_guard lock(mutex_);
        wanted_ = std::move(tiles);
        ready_ = std::move(ready);
        ++generation_;
    }
    wake_.notify_all();
}

std::vector<int> TileStreamer::decodedTiles() const {
    std::lock_guard lock(mutex_);
    return decoded_;
}

uint64_t TileStreamer::cachedBytes() const {
    std::lock_guard lock(mutex_);
    return cachedBytes_;
}

uint64_t TileStreamer::bytesRead() const {
    std::lock_guard lock(mutex_);
    return bytesRead_;
}

std::string TileStreamer::lastError() const {
    std::lock_guard lock(mutex_);
    return error_;
}

// The tile from what a preview still holds, else from the viewer's cache (or decoded), with an
// engine built for it.
TilePtr TileStreamer::w_get(int tile) {
    {
        std::lock_guard lock(mutex_);
        auto it = live_.find(tile);
        if (it != live_.end())
            if (TilePtr held = it->second.lock())
                return held;
    }
    const relume::TileEntry& e = index_.tiles[size_t(tile)];
    const uint64_t before = viewer_->decodes();
    auto model = viewer_->tile(tile % index_.tilesX, tile / index_.tilesX);
    std::lock_guard lock(mutex_);
    bytesRead_ = viewer_->reader().bytesRead();
    cachedBytes_ = viewer_->cachedBytes();
    if (!model) {
        error_ = model.status().message();
        return nullptr;
    }
    if (viewer_->decodes() != before)
        decoded_.push_back(tile);
    auto t = std::make_shared<DecodedTile>();
    t->index = tile;
    t->x = e.x;
    t->y = e.y;
    t->width = e.width;
    t->height = e.height;
    t->model = *model;
    t->engine = std::make_shared<const relume::RelightEngine>(t->model);
    for (auto it = live_.begin(); it != live_.end();)
        it = it->second.expired() ? live_.erase(it) : std::next(it);
    live_[tile] = t;
    return t;
}

void TileStreamer::w_loop() {
    uint64_t served = 0; // the generation whose tiles were all delivered
    size_t next = 0;
    for (;;) {
        int tile = -1;
        uint64_t gen = 0;
        {
            std::unique_lock lock(mutex_);
            wake_.wait(lock,
                       [&] { return stopping_ || generation_ != served || next < wanted_.size(); });
            if (stopping_)
                return;
            if (generation_ != served) {
                served = generation_;
                next = 0;
            }
            if (next >= wanted_.size())
                continue;
            tile = wanted_[next++];
            gen = generation_;
        }
        if (tile < 0 || tile >= tileCount())
            continue;
        TilePtr t = w_get(tile);
        ReadyFn deliver;
        {
            std::lock_guard lock(mutex_);
            if (stopping_)
                return;
            if (gen == generation_)
                deliver = ready_;
        }
        if (t && deliver)
            deliver(t);
    }
}

} // namespace relume::ui
