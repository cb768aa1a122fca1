// What the preview panel needs from a renderer: the OpenGL one or the CPU fallback.
#pragma once

#include "panels/preview/tile_plan.h"
#include "render/preview_compose.h"
#include "session/session_types.h"

#include "relume/relight.h"

#include <QImage>
#include <QRectF>
#include <QSize>

#include <vector>

class QWidget;

namespace relume::ui {

// Zoom and pan of the preview, the same for every mode and both renderers. zoom 0: the image
// fits the widget; otherwise logical screen pixels per image pixel, with the content point
// `centre` (fractions of the content: the image, or both images side by side) at the widget's
// centre.
struct PreviewView {
    double zoom = 0.0;
    QPointF centre{0.5, 0.5};
    bool fit() const { return !(zoom > 0.0); }
};
constexpr double kMinZoom = 0.05, kMaxZoom = 64.0;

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
    PreviewView view;
    double split = 0.5; // Split: where the divider is, as a fraction of the image's width
};

class PreviewSurface {
public:
    virtual ~PreviewSurface() = default;
    virtual QWidget* widget() = 0;
    // Cheap to call on every light drag: a renderer redoes only what changed.
    virtual void setState(const PreviewState& state) = 0;
    // Zoom and pan only: the frame is redrawn, not relit.
    virtual void setView(const PreviewView& view) = 0;
    // The last frame shown is of the state set last.
    virtual bool upToDate() const = 0;
    virtual QString rendererName() const = 0;
    // Seconds of the last frame's relighting (CPU: the engine; GL: CPU time of the draw).
    virtual double lastFrameSeconds() const = 0;
    // Difference: the gain the frame on screen was drawn with (auto gain), 0 in other modes.
    virtual double differenceGain() const = 0;
    // The image (model) size and whether the captured original is drawn, for the geometry.
    virtual QSize imageSize() const = 0;
    // A tiled bundle: the full-resolution tiles the view wants and those drawn.
    virtual TileStatus tileStatus() const { return {}; }
};

// Where the image(s) go in a widget of `size`: one rect (relit, split or difference) or two
// (side by side: relit, then the captured image). Fit (view.fit()): scaled to fit with the
// aspect ratio kept, centred, whole pixels; zoomed: at view.zoom with view.centre in the middle.
std::vector<QRectF> previewRects(QSize widget, QSize image, PreviewMode mode, bool haveOriginal,
                                 const PreviewView& view = {});
// Screen pixels per image pixel of this layout (the fit's scale when view.fit()).
double previewScale(QSize widget, QSize image, PreviewMode mode, bool haveOriginal,
                    const PreviewView& view);
// The view zoomed by `factor` about the widget point `at` (which keeps showing the same image
// point), zoom clamped to [kMinZoom, kMaxZoom].
PreviewView zoomView(const PreviewView& view, QSize widget, QSize image, PreviewMode mode,
                     bool haveOriginal, QPointF at, double factor);
// The view at an absolute zoom (1: one image pixel per screen pixel) about the widget's centre.
PreviewView zoomViewTo(const PreviewView& view, QSize widget, QSize image, PreviewMode mode,
                       bool haveOriginal, double zoom);
// The view moved by `delta` screen pixels (the image follows the pointer).
PreviewView panView(const PreviewView& view, QSize widget, QSize image, PreviewMode mode,
                    bool haveOriginal, QPointF delta);
// The light direction for a point on the relit image, as RTI viewers map it: the centre of the
// image's visible part (`rect` clipped to the widget) is overhead, its edge the horizon (x right,
// y up; a point past the edge is put on it).
Eigen::Vector3d directionAtPoint(const QRectF& imageRect, QSize widget, QPointF point);

} // namespace relume::ui
