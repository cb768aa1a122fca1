// Drawn over the preview surface (OpenGL or CPU), in the surfaces' shared geometry
// (previewRects): the labels of the comparison views, the split divider, the difference view's
// scale bar, a warning when a light is outside the captured directions, the zoom, and while the
// first encode runs the captured image. It also takes the pointer: wheel zoom about the
// pointer, pan with the middle button or Space + left drag, left drag moves the selected light
// (the image's centre overhead, its edge the horizon) or, in Split, the divider.
#pragma once

#include "panels/preview/preview_surface.h"

#include <QWidget>

#include <Eigen/Core>

namespace relume::ui {

struct OverlayContent {
    PreviewMode mode = PreviewMode::Relit;
    bool originalShown = false; // the captured image is part of the frame
    QString relitLabel, capturedLabel;
    QString warning;    // a light outside the captured directions (empty: none)
    QString status;     // e.g. encoding
    QImage placeholder; // shown when there is no frame (the captured image during the first encode)
    QString placeholderLabel;
};

class PreviewOverlay : public QWidget {
    Q_OBJECT
public:
    PreviewOverlay(PreviewSurface* surface, QWidget* parent);

    void setContent(const OverlayContent& content);
    const OverlayContent& content() const { return content_; }
    const PreviewView& view() const { return view_; }
    void setView(const PreviewView& view); // emits viewChanged when it differs
    void setSplit(double split);
    double split() const { return split_; }
    // The rects of the frame as drawn now (previewRects of the surface's state).
    std::vector<QRectF> imageRects() const;
    // The zoom as shown: "Fit 83%" or "200%".
    QString zoomText() const;

    // Commands of the panel's buttons.
    void zoomToFit();
    void zoomTo(double zoom); // 1: one image pixel per screen pixel

signals:
    void viewChanged(const relume::ui::PreviewView& view);
    void lightDragged(const Eigen::Vector3d& direction);
    void splitChanged(double split);

protected:
    void paintEvent(QPaintEvent*) override;
    void wheelEvent(QWheelEvent*) override;
    void mousePressEvent(QMouseEvent*) override;
    void mouseMoveEvent(QMouseEvent*) override;
    void mouseReleaseEvent(QMouseEvent*) override;
    void keyPressEvent(QKeyEvent*) override;
    void keyReleaseEvent(QKeyEvent*) override;
    bool eventFilter(QObject* watched, QEvent* event) override;

private:
    enum class Drag { None, Pan, Light, Split };
    double splitX() const; // the divider in widget pixels (Split)
    void dragLight(QPointF at);

    PreviewSurface* surface_;
    OverlayContent content_;
    PreviewView view_;
    double split_ = 0.5;
    Drag drag_ = Drag::None;
    QPointF last_;
    QRectF dragRect_;
    bool space_ = false;
};

} // namespace relume::ui
