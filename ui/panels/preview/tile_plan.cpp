#include "panels/preview/tile_plan.h"

#include "panels/preview/preview_surface.h"

#include <algorithm>
#include <cmath>

namespace relume::ui {

TilePlan planTiles(const relume::TiledIndex& index, QSize widget, double dpr,
                   const PreviewView& view, int maxTiles) {
    TilePlan plan;
    const QSize image(index.width, index.height);
    const auto rects = previewRects(widget, image, PreviewMode::Relit, false, view);
    if (rects.empty() || index.tilesX < 1)
        return plan;
    plan.imageRect = rects[0];
    plan.scale = plan.imageRect.width() / image.width();
    const QRectF shown = plan.imageRect.intersected(QRectF(QPointF(0, 0), QSizeF(widget)));
    if (shown.isEmpty())
        return plan;
    const int x0 = std::clamp(int(std::floor((shown.left() - plan.imageRect.left()) / plan.scale)),
                              0, image.width());
    const int y0 = std::clamp(int(std::floor((shown.top() - plan.imageRect.top()) / plan.scale)), 0,
                              image.height());
    const int x1 = std::clamp(int(std::ceil((shown.right() - plan.imageRect.left()) / plan.scale)),
                              0, image.width());
    const int y1 = std::clamp(int(std::ceil((shown.bottom() - plan.imageRect.top()) / plan.scale)),
                              0, image.height());
    plan.visible = QRect(x0, y0, x1 - x0, y1 - y0);
    // The overview is enough while one of its pixels covers at most one device pixel.
    if (plan.scale * dpr * index.overviewFactor <= 1.0 + 1e-6 || plan.visible.isEmpty())
        return plan;
    // The tiles of the visible pixels and of those the deblocking filter reads for them across
    // a seam (relume::kSeamReach each side).
    const int T = index.tileSize, r = relume::kSeamReach;
    const int tx0 = std::max(0, x0 - r) / T, ty0 = std::max(0, y0 - r) / T;
    const int tx1 = (std::min(image.width(), x1 + r) - 1) / T;
    const int ty1 = (std::min(image.height(), y1 + r) - 1) / T;
    if (double(tx1 - tx0 + 1) * (ty1 - ty0 + 1) > maxTiles)
        return plan;
    for (int ty = ty0; ty <= ty1; ++ty)
        for (int tx = tx0; tx <= tx1; ++tx)
            plan.tiles.push_back(ty * index.tilesX + tx);
    // Nearest the view's centre first: what the eye is on arrives first.
    const double cx = (x0 + x1) / 2.0, cy = (y0 + y1) / 2.0;
    std::stable_sort(plan.tiles.begin(), plan.tiles.end(), [&](int a, int b) {
        auto d = [&](int t) {
            const relume::TileEntry& e = index.tiles[size_t(t)];
            const double dx = e.x + e.width / 2.0 - cx, dy = e.y + e.height / 2.0 - cy;
            return dx * dx + dy * dy;
        };
        return d(a) < d(b);
    });
    return plan;
}

QRectF tileRect(const relume::TiledIndex& index, const TilePlan& plan, int tile) {
    const relume::TileEntry& e = index.tiles[size_t(tile)];
    return QRectF(plan.imageRect.left() + e.x * plan.scale, plan.imageRect.top() + e.y * plan.scale,
                  e.width * plan.scale, e.height * plan.scale);
}

} // namespace relume::ui
