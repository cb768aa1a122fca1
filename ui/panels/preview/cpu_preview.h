// The preview when OpenGL is not available: frames come from the core's CPU relighting engine,
// rendered on the worker (requests coalesce, so a dragged light shows its latest position).
#pragma once

#include "panels/preview/preview_surface.h"
#include "session/tile_streamer.h"

#include <QWidget>

class QPainter;

#include <functional>
#include <memory>
#include <unordered_map>

namespace relume::ui {

class StudioSession;

class CpuPreview : public QWidget, public PreviewSurface {
    Q_OBJECT
public:
    explicit CpuPreview(StudioSession* session, QWidget* parent = nullptr);
    ~CpuPreview() override;

    QWidget* widget() override { return this; }
    void setState(const PreviewState& state) override;
    bool upToDate() const override { return shownId_ == requestedId_; }
    QString rendererName() const override { return tr("CPU engine"); }
    double lastFrameSeconds() const override { return frameSeconds_; }
    void setView(const PreviewView& view) override;
    double differenceGain() const override { return differenceGain_; }
    QSize imageSize() const override;
    TileStatus tileStatus() const override;
    const QImage& frame() const { return frame_; }

    QSize sizeHint() const override { return {640, 480}; }
    QSize minimumSizeHint() const override { return {200, 150}; }

signals:
    void frameReady();

protected:
    void paintEvent(QPaintEvent*) override;
    void resizeEvent(QResizeEvent*) override;

private:
    // cpu_preview_tiles.cpp: a tiled bundle's visible tiles, decoded by the snapshot's streamer
    // and relit one by one on the relighting worker (only those the view shows), drawn over the
    // overview.
    struct LitTile {
        QImage image;
        quint64 id = 0;      // the state (requestedId_) it was relit for
        uint64_t serial = 0; // of the DecodedTile relit
        unsigned around = 0; // its margins' tiles (DecodedTile::around)
    };
    void updateTilePlan();
    void relightTile(const TilePtr& tile);
    void paintTiles(QPainter& p);
    std::shared_ptr<TileStreamer> streamer_;
    std::shared_ptr<Liveness> alive_ = std::make_shared<Liveness>();
    TilePlan tilePlan_;
    std::vector<int> requestedTiles_;
    std::unordered_map<int, TilePtr> readyTiles_;
    std::unordered_map<int, LitTile> litTiles_;

    StudioSession* session_;
    PreviewState state_;
    QImage frame_;
    quint64 requestedId_ = 0, shownId_ = 0;
    double frameSeconds_ = 0;
    double differenceGain_ = 0;
    PreviewMode frameMode_ = PreviewMode::Relit; // the mode the frame shown was composed in
};

} // namespace relume::ui
