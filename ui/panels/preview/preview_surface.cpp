#include "panels/preview/preview_surface.h"

#include <algorithm>
#include <cmath>

namespace relume::ui {

namespace {
bool twoImages(PreviewMode mode, bool haveOriginal) {
    return mode == PreviewMode::SideBySide && haveOriginal;
}
// The content's size in image pixels: one image, or two with the gap between.
QSizeF contentSize(QSize image, PreviewMode mode, bool haveOriginal) {
    const bool two = twoImages(mode, haveOriginal);
    return {two ? 2.0 * image.width() + kSideBySideGap : double(image.width()),
            double(image.height())};
}
double fitScale(QSize widget, QSizeF content) {
    const double s = std::min(widget.width() / content.width(), widget.height() / content.height());
    // Whole multiples from 2 up keep screen pixels even; below that the image fills the space
    // (and at exactly 1 maps one to one onto the screen).
    return s >= 2.0 ? std::floor(s) : s;
}
} // namespace

double previewScale(QSize widget, QSize image, PreviewMode mode, bool haveOriginal,
                    const PreviewView& view) {
    if (image.isEmpty() || widget.isEmpty())
        return 1.0;
    if (!view.fit())
        return std::clamp(view.zoom, kMinZoom, kMaxZoom);
    return fitScale(widget, contentSize(image, mode, haveOriginal));
}

std::vector<QRectF> previewRects(QSize widget, QSize image, PreviewMode mode, bool haveOriginal,
                                 const PreviewView& view) {
    if (image.isEmpty() || widget.isEmpty())
        return {};
    const bool two = twoImages(mode, haveOriginal);
    const QSizeF content = contentSize(image, mode, haveOriginal);
    const double scale = previewScale(widget, image, mode, haveOriginal, view);
    const double w = std::round(image.width() * scale), h = std::round(image.height() * scale);
    const double gap = two ? std::round(kSideBySideGap * scale) : 0.0;
    const double totalW = two ? 2 * w + gap : w;
    double x0, y0;
    if (view.fit()) {
        x0 = std::floor((widget.width() - totalW) / 2.0);
        y0 = std::floor((widget.height() - h) / 2.0);
    } else {
        // The content point `centre` at the widget's centre, on whole pixels.
        x0 = std::round(widget.width() / 2.0 - view.centre.x() * content.width() * scale);
        y0 = std::round(widget.height() / 2.0 - view.centre.y() * content.height() * scale);
    }
    std::vector<QRectF> r{QRectF(x0, y0, w, h)};
    if (two)
        r.push_back(QRectF(x0 + w + gap, y0, w, h));
    return r;
}

namespace {
// The content point (fractions) shown at widget point `at`.
QPointF contentAt(QSize widget, QSize image, PreviewMode mode, bool haveOriginal,
                  const PreviewView& view, QPointF at) {
    const auto rects = previewRects(widget, image, mode, haveOriginal, view);
    if (rects.empty())
        return {0.5, 0.5};
    const QSizeF content = contentSize(image, mode, haveOriginal);
    const double scale = previewScale(widget, image, mode, haveOriginal, view);
    return {(at.x() - rects[0].left()) / (content.width() * scale),
            (at.y() - rects[0].top()) / (content.height() * scale)};
}
} // namespace

PreviewView zoomView(const PreviewView& view, QSize widget, QSize image, PreviewMode mode,
                     bool haveOriginal, QPointF at, double factor) {
    if (image.isEmpty() || widget.isEmpty() || !(factor > 0) || !std::isfinite(factor))
        return view;
    const QSizeF content = contentSize(image, mode, haveOriginal);
    const QPointF c = contentAt(widget, image, mode, haveOriginal, view, at);
    const double s0 = previewScale(widget, image, mode, haveOriginal, view);
    PreviewView v;
    v.zoom = std::clamp(s0 * factor, kMinZoom, kMaxZoom);
    // Keep content point c under `at`: at = W/2 - (centre - c) * content * zoom.
    v.centre = QPointF(c.x() - (at.x() - widget.width() / 2.0) / (content.width() * v.zoom),
                       c.y() - (at.y() - widget.height() / 2.0) / (content.height() * v.zoom));
    return v;
}

PreviewView zoomViewTo(const PreviewView& view, QSize widget, QSize image, PreviewMode mode,
                       bool haveOriginal, double zoom) {
    const double s0 = previewScale(widget, image, mode, haveOriginal, view);
    return zoomView(view, widget, image, mode, haveOriginal,
                    QPointF(widget.width() / 2.0, widget.height() / 2.0), zoom / s0);
}

PreviewView panView(const PreviewView& view, QSize widget, QSize image, PreviewMode mode,
                    bool haveOriginal, QPointF delta) {
    if (image.isEmpty() || widget.isEmpty())
        return view;
    const QSizeF content = contentSize(image, mode, haveOriginal);
    PreviewView v;
    v.zoom = previewScale(widget, image, mode, haveOriginal, view);
    v.centre = view.fit() ? contentAt(widget, image, mode, haveOriginal, view,
                                      QPointF(widget.width() / 2.0, widget.height() / 2.0))
                          : view.centre;
    v.centre -=
        QPointF(delta.x() / (content.width() * v.zoom), delta.y() / (content.height() * v.zoom));
    // Some of the content stays in the middle of the widget.
    v.centre = QPointF(std::clamp(v.centre.x(), 0.0, 1.0), std::clamp(v.centre.y(), 0.0, 1.0));
    return v;
}

Eigen::Vector3d directionAtPoint(const QRectF& imageRect, QSize widget, QPointF point) {
    const QRectF visible = imageRect.intersected(QRectF(QPointF(0, 0), QSizeF(widget)));
    const QRectF r = visible.isEmpty() ? imageRect : visible;
    if (r.isEmpty())
        return Eigen::Vector3d(0, 0, 1);
    double x = (point.x() - r.center().x()) / (r.width() / 2.0);
    double y = (r.center().y() - point.y()) / (r.height() / 2.0);
    const double len = std::hypot(x, y);
    if (len > 1.0) {
        x /= len;
        y /= len;
    }
    const double z = std::sqrt(std::max(0.0, 1.0 - x * x - y * y));
    return Eigen::Vector3d(x, y, z).normalized();
}

} // namespace relume::ui
