#include "session/tile_streamer.h"

#include <algorithm>
#include <array>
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
    // + the engine, and the copy of the tile and its margins relit (its RGB planes only: about
    // 0.6 of the decoded tile's bytes at 256 px, outside the viewer's cap).
    const double tileBytes = perPixel * double(x.tileSize) * x.tileSize * 1.85;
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

unsigned seamTiles(const relume::TiledIndex& index, int tile, const std::vector<int>& wanted) {
    const int tx = tile % index.tilesX, ty = tile / index.tilesX;
    const unsigned grid = relume::marginTiles(index, tx, ty);
    unsigned need = 1u << 4;
    for (int i = 0; i < 9; ++i)
        if (i != 4 && (grid & (1u << i))) {
            const int n = (ty + i / 3 - 1) * index.tilesX + tx + i % 3 - 1;
            if (std::find(wanted.begin(), wanted.end(), n) != wanted.end())
                need |= 1u << i;
        }
    return need;
}

// The tile as decoded: from what a preview still holds, else from the viewer's cache (or
// decoded).
std::shared_ptr<const relume::Model> TileStreamer::w_base(int tile) {
    {
        std::lock_guard lock(mutex_);
        auto it = live_.find(tile);
        if (it != live_.end())
            if (TilePtr held = it->second.lock())
                return held->tile;
    }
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
    return *model;
}

// The tile relit with the margins of the tiles `around` names (all decoded, in w_got_): one a
// preview holds with those or more, else built with an engine.
TilePtr TileStreamer::w_build(int tile, unsigned around) {
    {
        std::lock_guard lock(mutex_);
        auto it = live_.find(tile);
        if (it != live_.end())
            if (TilePtr held = it->second.lock(); held && (held->around & around) == around)
                return held;
    }
    const relume::TileEntry& e = index_.tiles[size_t(tile)];
    auto t = std::make_shared<DecodedTile>();
    t->index = tile;
    t->x = e.x;
    t->y = e.y;
    t->width = e.width;
    t->height = e.height;
    t->tile = w_got_.at(tile);
    t->model = t->tile;
    t->around = 1u << 4;
    if (around != t->around) {
        const int tx = tile % index_.tilesX, ty = tile / index_.tilesX;
        std::array<const relume::Model*, 9> nb{};
        for (int i = 0; i < 9; ++i)
            if (around & (1u << i))
                nb[size_t(i)] = w_got_.at((ty + i / 3 - 1) * index_.tilesX + tx + i % 3 - 1).get();
        relume::TileMargins mg;
        auto joined = relume::tileWithMargins(nb, mg);
        if (joined) {
            t->model = std::make_shared<const relume::Model>(std::move(*joined));
            t->margins = mg;
            t->around = around;
        } else {
            std::lock_guard lock(mutex_);
            error_ = joined.status().message();
        }
    }
    t->engine = std::make_shared<const relume::RelightEngine>(t->model);
    std::lock_guard lock(mutex_);
    t->serial = ++serial_;
    for (auto it = live_.begin(); it != live_.end();)
        it = it->second.expired() ? live_.erase(it) : std::next(it);
    live_[tile] = t;
    return t;
}

// Each wanted tile in order: decoded, and delivered at once, with its margins where the
// neighbours it needs (seamTiles) are decoded already, else alone; a tile delivered alone
// comes again with its margins when the last of them is decoded.
void TileStreamer::w_loop() {
    uint64_t served = 0; // the generation whose tiles were all delivered
    size_t next = 0;
    std::vector<int> wanted;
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
                wanted = wanted_;
                w_sent_.clear();
                for (auto it = w_got_.begin(); it != w_got_.end();)
                    it = std::find(wanted.begin(), wanted.end(), it->first) != wanted.end()
                             ? std::next(it)
                             : w_got_.erase(it);
            }
            if (next >= wanted_.size())
                continue;
            tile = wanted_[next++];
            gen = generation_;
        }
        if (tile < 0 || tile >= tileCount())
            continue;
        std::vector<TilePtr> out;
        if (auto base = w_base(tile)) {
            w_got_[tile] = base;
            auto have = [&](int t) {
                const unsigned need = seamTiles(index_, t, wanted);
                const int tx = t % index_.tilesX, ty = t / index_.tilesX;
                unsigned got = 0;
                for (int i = 0; i < 9; ++i)
                    if ((need & (1u << i)) &&
                        w_got_.count((ty + i / 3 - 1) * index_.tilesX + tx + i % 3 - 1))
                        got |= 1u << i;
                return std::pair(need, got);
            };
            const auto [need, got] = have(tile);
            out.push_back(w_build(tile, got == need ? need : 1u << 4));
            // The neighbours delivered before this one: again, with their margins, once
            // complete.
            const int tx = tile % index_.tilesX, ty = tile / index_.tilesX;
            for (int i = 0; i < 9; ++i) {
                const int nx = tx + i % 3 - 1, ny = ty + i / 3 - 1;
                if (i == 4 || nx < 0 || ny < 0 || nx >= index_.tilesX || ny >= index_.tilesY)
                    continue;
                const int n = ny * index_.tilesX + nx;
                auto sent = w_sent_.find(n);
                if (sent == w_sent_.end())
                    continue;
                const auto [nNeed, nGot] = have(n);
                if (nGot == nNeed && (sent->second & nNeed) != nNeed)
                    out.push_back(w_build(n, nNeed));
            }
            for (const TilePtr& t : out)
                w_sent_[t->index] = t->around;
        }
        ReadyFn deliver;
        {
            std::lock_guard lock(mutex_);
            if (stopping_)
                return;
            if (gen == generation_)
                deliver = ready_;
        }
        if (deliver)
            for (const TilePtr& t : out)
                deliver(t);
    }
}

} // namespace relume::ui
