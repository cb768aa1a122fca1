// Which full-resolution tiles of a tiled bundle the preview shows: those the visible part of the
// image touches (or lies within relume::kSeamReach pixels of: the deblocking filter at a seam
// reads that far into the next tile), once the view magnifies the overview (one overview pixel
// spans more than one device pixel); none while the overview is sharp enough, nor while the view
// shows more tiles than `maxTiles` (the bundle has no level between the overview and the tiles: a
// view of much of a large image shows the overview rather than decode it all). Shared by both
// previews.
#pragma once

#include "relume/tiled_bundle.h"

#include <QRectF>
#include <QSize>

#include <algorithm>
#include <iterator>
#include <vector>

namespace relume::ui {

struct PreviewView;

struct TilePlan {
    std::vector<int> tiles; // row-major tile indices, the centre of the view first
    QRectF imageRect;       // the whole image on the widget (logical pixels)
    double scale = 0;       // logical pixels per image pixel
    QRect visible;          // the visible part of the image (image pixels)
    bool shows(int tile) const {
        return std::find(tiles.begin(), tiles.end(), tile) != tiles.end();
    }
};

// Drops from `held` (a map by tile index) the tiles the plan does not show.
template <class Map> void keepShown(const TilePlan& plan, Map& held) {
    for (auto it = held.begin(); it != held.end();)
        it = plan.shows(it->first) ? std::next(it) : held.erase(it);
}

// The plan's tiles not in `held`, in the plan's order (the centre of the view first).
template <class Map> std::vector<int> missingTiles(const TilePlan& plan, const Map& held) {
    std::vector<int> missing;
    for (int t : plan.tiles)
        if (!held.count(t))
            missing.push_back(t);
    return missing;
}

TilePlan planTiles(const relume::TiledIndex& index, QSize widget, double devicePixelRatio,
                   const PreviewView& view, int maxTiles = 1 << 30);
// Where tile `tile` goes on the widget (logical pixels) under the plan.
QRectF tileRect(const relume::TiledIndex& index, const TilePlan& plan, int tile);

// What a preview shows of a tiled bundle (tests and the info line): tiles the view wants, how
// many of those are drawn at full resolution for the current lights, and how many of those with
// their seams filtered across (relit with the neighbours the view needs: seamed()).
struct TileStatus {
    bool tiled = false;
    int wanted = 0;
    int shown = 0;
    int seamed = 0;
    bool complete() const { return shown >= wanted && seamed >= wanted; }
};

} // namespace relume::ui

#include <QMetaObject>
#include <QObject>

#include <memory>
#include <mutex>

namespace relume::ui {

// Lets worker threads deliver to a widget only while it lives: the widget sets `object` when
// made and clears it (under the mutex) first thing in its destructor.
struct Liveness {
    std::mutex mutex;
    QObject* object = nullptr;
};

// Runs `fn` on the object's thread, unless the object is gone (or goes before it runs).
template <class F> void deliverTo(const std::shared_ptr<Liveness>& alive, F&& fn) {
    std::lock_guard lock(alive->mutex);
    if (alive->object)
        QMetaObject::invokeMethod(alive->object, std::forward<F>(fn), Qt::QueuedConnection);
}

} // namespace relume::ui
