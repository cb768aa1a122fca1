#include "import/sphere_view.h"

#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>

#include <algorithm>
#include <cmath>

namespace relume::ui {

SphereView::SphereView(Mode mode, QWidget* parent) : QWidget(parent), mode_(mode) {
    setMouseTracking(true);
    setFocusPolicy(Qt::ClickFocus);
    setToolTip(mode == Mode::CircleEdit
                   ? tr("Drag inside the circle to move it, near its rim to resize it; the wheel "
                        "resizes it too")
                   : tr("Click the highlight on the sphere to set this image's light by hand"));
}

void SphereView::setImage(const QImage& image, QPointF origin, double scale) {
    image_ = image;
    origin_ = origin;
    scale_ = scale > 0 ? scale : 1.0;
    update();
}

void SphereView::setCircle(const relume::SphereCircle& circle) {
    circle_ = circle;
    update();
}

void SphereView::setMarkers(std::vector<Marker> markers) {
    markers_ = std::move(markers);
    update();
}

void SphereView::setPlaceholder(const QString& text) {
    placeholder_ = text;
    update();
}

QRectF SphereView::imageRect() const {
    if (image_.isNull())
        return {};
    const double f = std::min((width() - 8.0) / image_.width(), (height() - 8.0) / image_.height());
    const double w = image_.width() * std::max(f, 1e-3), h = image_.height() * std::max(f, 1e-3);
    return QRectF((width() - w) / 2.0, (height() - h) / 2.0, w, h);
}

double SphereView::pixelsPerImagePixel() const {
    const QRectF r = imageRect();
    return image_.isNull() ? 1.0 : r.width() / (image_.width() * scale_);
}

QPointF SphereView::toImage(QPointF p) const {
    const QRectF r = imageRect();
    if (r.isEmpty())
        return {};
    const double f = r.width() / image_.width(); // widget px per shown pixel
    const double ux = (p.x() - r.left()) / f, uy = (p.y() - r.top()) / f;
    return {origin_.x() + ux * scale_ - 0.5, origin_.y() + uy * scale_ - 0.5};
}

QPointF SphereView::toWidget(QPointF q) const {
    const QRectF r = imageRect();
    if (r.isEmpty())
        return {};
    const double f = r.width() / image_.width();
    return {r.left() + (q.x() + 0.5 - origin_.x()) / scale_ * f,
            r.top() + (q.y() + 0.5 - origin_.y()) / scale_ * f};
}

void SphereView::clampCircle(relume::SphereCircle& c) const {
    if (frame_.isEmpty())
        return;
    const double maxR = std::max(3.0, std::min(frame_.width(), frame_.height()) / 2.0);
    c.radius = std::clamp(c.radius, 3.0, maxR);
    c.cx = std::clamp(c.cx, c.radius - 0.5, frame_.width() - 0.5 - c.radius);
    c.cy = std::clamp(c.cy, c.radius - 0.5, frame_.height() - 0.5 - c.radius);
}

void SphereView::paintEvent(QPaintEvent*) {
    QPainter p(this);
    p.fillRect(rect(), palette().color(QPalette::Dark));
    if (image_.isNull()) {
        p.setPen(palette().color(QPalette::BrightText));
        p.drawText(rect().adjusted(12, 12, -12, -12), Qt::AlignCenter | Qt::TextWordWrap,
                   placeholder_);
        return;
    }
    p.setRenderHint(QPainter::SmoothPixmapTransform, pixelsPerImagePixel() < 1.0);
    p.drawImage(imageRect(), image_);
    p.setRenderHint(QPainter::Antialiasing, true);
    if (circle_.radius > 0) {
        const QPointF c = toWidget({circle_.cx, circle_.cy});
        const double r = circle_.radius * pixelsPerImagePixel();
        p.setBrush(Qt::NoBrush);
        p.setPen(QPen(QColor(0, 0, 0, 160), 3.0));
        p.drawEllipse(c, r, r);
        p.setPen(QPen(QColor(80, 220, 255), 1.5));
        p.drawEllipse(c, r, r);
        p.drawLine(c - QPointF(5, 0), c + QPointF(5, 0));
        p.drawLine(c - QPointF(0, 5), c + QPointF(0, 5));
    }
    for (const Marker& m : markers_) {
        const QPointF c = toWidget({m.x, m.y});
        p.setPen(QPen(QColor(0, 0, 0, 180), 3.5));
        for (int pass = 0; pass < 2; ++pass) {
            if (m.cross) {
                p.drawLine(c - QPointF(7, 0), c - QPointF(2, 0));
                p.drawLine(c + QPointF(2, 0), c + QPointF(7, 0));
                p.drawLine(c - QPointF(0, 7), c - QPointF(0, 2));
                p.drawLine(c + QPointF(0, 2), c + QPointF(0, 7));
            } else {
                p.drawEllipse(c, 6.0, 6.0);
            }
            p.setPen(QPen(m.color, 1.6));
        }
    }
}

void SphereView::mousePressEvent(QMouseEvent* e) {
    if (e->button() != Qt::LeftButton || image_.isNull())
        return;
    const QPointF q = toImage(e->position());
    const double d = std::hypot(q.x() - circle_.cx, q.y() - circle_.cy);
    if (mode_ == Mode::PointPick) {
        if (circle_.radius > 0 && d <= circle_.radius)
            emit pointPicked(q.x(), q.y());
        return;
    }
    // The rim band: at least 6 widget pixels or a fifth of the radius either side of the rim.
    const double band = std::max(6.0 / pixelsPerImagePixel(), 0.2 * circle_.radius);
    if (std::abs(d - circle_.radius) <= band)
        drag_ = Drag::Resize;
    else if (d < circle_.radius)
        drag_ = Drag::Move;
    else
        return;
    dragStart_ = q;
    circleAtStart_ = circle_;
}

void SphereView::mouseMoveEvent(QMouseEvent* e) {
    if (drag_ == Drag::None) {
        if (mode_ == Mode::CircleEdit && !image_.isNull()) {
            const QPointF q = toImage(e->position());
            const double d = std::hypot(q.x() - circle_.cx, q.y() - circle_.cy);
            const double band = std::max(6.0 / pixelsPerImagePixel(), 0.2 * circle_.radius);
            setCursor(std::abs(d - circle_.radius) <= band ? Qt::SizeFDiagCursor
                      : d < circle_.radius                 ? Qt::SizeAllCursor
                                                           : Qt::ArrowCursor);
        }
        return;
    }
    const QPointF q = toImage(e->position());
    relume::SphereCircle c = circleAtStart_;
    if (drag_ == Drag::Move) {
        c.cx += q.x() - dragStart_.x();
        c.cy += q.y() - dragStart_.y();
    } else {
        c.radius = std::hypot(q.x() - c.cx, q.y() - c.cy);
    }
    clampCircle(c);
    circle_ = c;
    update();
    emit circleEdited(circle_);
}

void SphereView::mouseReleaseEvent(QMouseEvent*) {
    drag_ = Drag::None;
}

void SphereView::wheelEvent(QWheelEvent* e) {
    if (mode_ != Mode::CircleEdit || circle_.radius <= 0)
        return;
    const double steps = e->angleDelta().y() / 120.0;
    relume::SphereCircle c = circle_;
    c.radius *= std::pow(1.01, steps);
    clampCircle(c);
    circle_ = c;
    update();
    emit circleEdited(circle_);
    e->accept();
}

} // namespace relume::ui
