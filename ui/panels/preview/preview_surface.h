// What the preview panel needs from a renderer: the OpenGL one or the CPU fallback.
#pragma once

#include "render/preview_compose.h"
#include "session/session_types.h"

#include "relume/relight.h"

#include <QImage>
#include <QRectF>
#include <QSize>

#include <vector>

class QWidget;

namespace relume::ui {

struct PreviewState {
    SnapshotPtr snapshot;
    std::vector<relume::Light> lights; // Raking: the one raking light
    double exposureEv = 0.0;
    Eigen::Vector3f whiteBalance{1.0f, 1.0f, 1.0f}; // linear gains (whiteBalanceGains)
    PreviewMode mode = PreviewMode::Relit;
    QImage original; // display values of the nearest sample (may be null)
    Eigen::Vector3f originalScale{1.0f, 1.0f, 1.0f};
    // Normals and Specular: the snapshot model's normal map (null while it is estimated:
    // the relit image is shown).
    std::shared_ptr<const relume::NormalMap> normals;
    relume::SpecularParams specular;
};

class PreviewSurface {
public:
    virtual ~PreviewSurface() = default;
    virtual QWidget* widget() = 0;
    // Cheap to call on every light drag: a renderer redoes only what changed.
    virtual void setState(const PreviewState& state) = 0;
    // The last frame shown is of the state set last.
    virtual bool upToDate() const = 0;
    virtual QString rendererName() const = 0;
    // Seconds of the last frame's relighting (CPU: the engine; GL: CPU time of the draw).
    virtual double lastFrameSeconds() const = 0;
};

// Where the image(s) go in a widget of `size`: one rect (relit or difference) or two (side by
// side), scaled to fit with the aspect ratio kept, centred; whole device pixels.
std::vector<QRectF> previewRects(QSize widget, QSize image, PreviewMode mode, bool haveOriginal);

} // namespace relume::ui
