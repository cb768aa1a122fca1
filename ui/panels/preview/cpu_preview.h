// The preview when OpenGL is not available: frames come from the core's CPU relighting engine,
// rendered on the worker (requests coalesce, so a dragged light shows its latest position).
#pragma once

#include "panels/preview/preview_surface.h"

#include <QWidget>

#include <functional>

namespace relume::ui {

class StudioSession;

class CpuPreview : public QWidget, public PreviewSurface {
    Q_OBJECT
public:
    explicit CpuPreview(StudioSession* session, QWidget* parent = nullptr);

    QWidget* widget() override { return this; }
    void setState(const PreviewState& state) override;
    bool upToDate() const override { return shownId_ == requestedId_; }
    QString rendererName() const override { return tr("CPU engine"); }
    double lastFrameSeconds() const override { return frameSeconds_; }
    void setView(const PreviewView& view) override;
    double differenceGain() const override { return differenceGain_; }
    QSize imageSize() const override;
    const QImage& frame() const { return frame_; }

    QSize sizeHint() const override { return {640, 480}; }
    QSize minimumSizeHint() const override { return {200, 150}; }

signals:
    void frameReady();

protected:
    void paintEvent(QPaintEvent*) override;

private:
    StudioSession* session_;
    PreviewState state_;
    QImage frame_;
    quint64 requestedId_ = 0, shownId_ = 0;
    double frameSeconds_ = 0;
    double differenceGain_ = 0;
    PreviewMode frameMode_ = PreviewMode::Relit; // the mode the frame shown was composed in
};

} // namespace relume::ui
