// The CPU preview of a tiled bundle: the composed overview frame fills the whole image; the tiles
// the view wants are asked of the snapshot's streamer, and each delivered tile is relit on the
// relighting worker (a task per tile, so a newer light replaces the tile's older request) with
// the frame's exposure and white balance, then drawn in its place. Only the visible tiles are
// relit; a tile relit for older lights stays on screen until its new image arrives. Each tile
// is relit with margins of its neighbours' pixels and cut back (DecodedTile), so the deblocking
// filter runs across the seams as in the whole image.
#include "panels/preview/cpu_preview.h"

#include "session/studio_session.h"

#include <QElapsedTimer>
#include <QPainter>

#include <algorithm>
#include <iterator>

namespace relume::ui {

TileStatus CpuPreview::tileStatus() const {
    TileStatus s;
    s.tiled = streamer_ != nullptr;
    s.wanted = int(tilePlan_.tiles.size());
    for (int t : tilePlan_.tiles) {
        auto it = litTiles_.find(t);
        if (it != litTiles_.end() && it->second.id == requestedId_) {
            ++s.shown;
            const unsigned need = seamTiles(streamer_->index(), t, tilePlan_.tiles);
            s.seamed += (it->second.around & need) == need;
        }
    }
    return s;
}

void CpuPreview::resizeEvent(QResizeEvent* e) {
    QWidget::resizeEvent(e);
    updateTilePlan();
}

void CpuPreview::updateTilePlan() {
    const auto streamer = state_.snapshot ? state_.snapshot->tiled : nullptr;
    if (streamer != streamer_) {
        if (streamer_)
            streamer_->cancel();
        streamer_ = streamer;
        readyTiles_.clear();
        litTiles_.clear();
        requestedTiles_.clear();
    }
    tilePlan_ = {};
    if (!streamer_)
        return;
    const bool tiledMode = state_.mode == PreviewMode::Relit || state_.mode == PreviewMode::Raking;
    tilePlan_ = planTiles(streamer_->index(), size(), devicePixelRatioF(), state_.view,
                          streamer_->tileBudget());
    if (!tiledMode)
        tilePlan_.tiles.clear();
    keepShown(tilePlan_, readyTiles_);
    keepShown(tilePlan_, litTiles_);
    // The tiles held already: relit for this state when they are not yet.
    for (const auto& [index, tile] : readyTiles_) {
        auto lit = litTiles_.find(index);
        if (lit == litTiles_.end() || lit->second.id != requestedId_)
            relightTile(tile);
    }
    if (tilePlan_.tiles == requestedTiles_)
        return;
    requestedTiles_ = tilePlan_.tiles;
    std::weak_ptr<TileStreamer> source = streamer_;
    std::shared_ptr<Liveness> alive = alive_;
    // All the plan's tiles (those held come back at once, undecoded): a tile's margins are
    // its neighbours in the plan, a held tile comes again with a neighbour newly in view.
    streamer_->request(tilePlan_.tiles, [alive, source](const TilePtr& tile) {
        deliverTo(alive, [alive, source, tile] {
            auto* self = static_cast<CpuPreview*>(alive->object);
            if (!self || self->streamer_ != source.lock() || !self->tilePlan_.shows(tile->index))
                return;
            TilePtr& held = self->readyTiles_[tile->index];
            if (held == tile)
                return; // held already, relit for this state or on its way
            held = tile;
            self->relightTile(tile);
        });
    });
}

void CpuPreview::relightTile(const TilePtr& tile) {
    if (!state_.snapshot || !state_.snapshot->model)
        return;
    const quint64 id = requestedId_;
    const std::vector<relume::Light> lights = state_.lights;
    const double ev = state_.exposureEv;
    const Eigen::Vector3f white = state_.whiteBalance;
    std::shared_ptr<Liveness> alive = alive_;
    session_->relightRunner().post(
        QStringLiteral("relight tile %1").arg(tile->index),
        [alive, tile, id, lights, ev, white](TaskContext& ctx) {
            QElapsedTimer t;
            t.start();
            relume::ImageF lit = tile->engine->relight(lights, 0);
            if (ctx.cancelled())
                return;
            // The tile's own pixels (its seams filtered with the margins' pixels).
            const relume::TileMargins& mg = tile->margins;
            if (mg.left || mg.top || mg.right || mg.bottom)
                lit = relume::cropImage(lit, mg.left, mg.top, tile->width, tile->height);
            // As composePreview: the screen is sRGB whatever the source's transfer.
            QImage img = linearToImage(lit, relume::Transfer::SRGB, ev, white);
            const double seconds = double(t.nsecsElapsed()) * 1e-9;
            deliverTo(alive, [alive, tile, img, id, seconds] {
                auto* self = static_cast<CpuPreview*>(alive->object);
                if (!self || !self->readyTiles_.count(tile->index))
                    return;
                LitTile& slot = self->litTiles_[tile->index];
                if (id < slot.id || (id == slot.id && tile->serial < slot.serial))
                    return; // a newer image of this tile is shown already
                slot.image = img;
                slot.id = id;
                slot.serial = tile->serial;
                slot.around = tile->around;
                self->frameSeconds_ = seconds;
                self->update();
                emit self->frameReady();
            });
        },
        TaskPriority::Interactive);
}

void CpuPreview::paintTiles(QPainter& p) {
    if (!streamer_ || tilePlan_.tiles.empty())
        return;
    p.setRenderHint(QPainter::SmoothPixmapTransform, false);
    for (int t : tilePlan_.tiles) {
        auto it = litTiles_.find(t);
        if (it == litTiles_.end() || it->second.image.isNull())
            continue;
        p.drawImage(tileRect(streamer_->index(), tilePlan_, t), it->second.image);
    }
}

} // namespace relume::ui
