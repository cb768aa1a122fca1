#include "widgets/image_view.h"

#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>

#include <algorithm>
#include <cmath>

namespace relume::ui {

ImageView::ImageView(QWidget* parent) : QWidget(parent) {
    setMouseTracking(true);
    setFocusPolicy(Qt::WheelFocus);
    setAttribute(Qt::WA_OpaquePaintEvent);
}

void ImageView::setImage(const QImage& image) {
    const bool sameSize = image.size() == image_.size();
    image_ = image;
    if (!sameSize)
        followRect_ = QRectF();
    if (!sameSize || fitted_)
        fitToWindow();
    update();
}

void ImageView::setOverlay(const QImage& overlay, double opacity, QSize covered) {
    overlay_ = overlay;
    overlayCovered_ = covered;
    overlayOpacity_ = opacity;
    update();
}

void ImageView::setGrid(int cellPixels) {
    grid_ = std::max(0, cellPixels);
    update();
}

void ImageView::setGridShown(bool shown) {
    gridShown_ = shown;
    update();
}

void ImageView::setHighlight(const QRect& r) {
    highlight_ = r;
    update();
}

void ImageView::setPlaceholder(const QString& text) {
    placeholder_ = text;
    update();
}

void ImageView::setCaption(const QString& text) {
    caption_ = text;
    update();
}

QPointF ImageView::widgetToImage(QPointF p) const {
    return (p - QPointF(width() / 2.0, height() / 2.0)) / zoom_ + center_;
}

QPointF ImageView::imageToWidget(QPointF p) const {
    return (p - center_) * zoom_ + QPointF(width() / 2.0, height() / 2.0);
}

void ImageView::applyView(double zoom, QPointF center, bool propagate) {
    zoom_ = std::clamp(zoom, 0.02, 64.0);
    center_ = center;
    update();
    if (propagate && linked_) {
        linked_->fitted_ = fitted_;
        linked_->applyView(zoom_, center_, false);
    }
    emit viewChanged(zoom_, center_);
}

QRectF ImageView::visibleImageRect() const {
    return QRectF(widgetToImage(QPointF(0, 0)), widgetToImage(QPointF(width(), height())));
}

void ImageView::showImageRect(const QRectF& r) {
    if (!(r.width() > 0) || !(r.height() > 0))
        return;
    followRect_ = r;
    if (linked_)
        linked_->followRect_ = r;
    if (width() <= 0 || height() <= 0)
        return; // applied when the widget gets its size
    fitted_ = false;
    applyView(std::min(width() / r.width(), height() / r.height()), r.center(), true);
}

void ImageView::stopFollowing() {
    followRect_ = QRectF();
    if (linked_)
        linked_->followRect_ = QRectF();
}

void ImageView::setView(double zoom, QPointF center) {
    stopFollowing();
    fitted_ = false;
    applyView(zoom, center, true);
}

void ImageView::zoomBy(double factor) {
    stopFollowing();
    fitted_ = false;
    applyView(zoom_ * factor, center_, true);
}

void ImageView::fitToWindow() {
    stopFollowing();
    fitted_ = true;
    if (image_.isNull() || width() <= 0 || height() <= 0) {
        zoom_ = 1.0;
        center_ = QPointF(image_.width() / 2.0, image_.height() / 2.0);
        update();
        return;
    }
    const double z =
        std::min(double(width() - 8) / image_.width(), double(height() - 8) / image_.height());
    applyView(std::max(z, 0.02), QPointF(image_.width() / 2.0, image_.height() / 2.0), true);
}

void ImageView::linkTo(ImageView* other) {
    linked_ = other;
    if (other && other->linked_ != this)
        other->linkTo(this);
}

void ImageView::paintEvent(QPaintEvent*) {
    QPainter p(this);
    p.fillRect(rect(), QColor(48, 48, 48));
    if (image_.isNull()) {
        p.setPen(QColor(200, 200, 200));
        p.drawText(rect().adjusted(8, 8, -8, -8), Qt::AlignCenter | Qt::TextWordWrap, placeholder_);
        return;
    }
    const QPointF tl = imageToWidget(QPointF(0, 0));
    const QRectF target(tl, QSizeF(image_.width() * zoom_, image_.height() * zoom_));
    p.setRenderHint(QPainter::SmoothPixmapTransform, zoom_ < 1.0);
    p.drawImage(target, image_);
    if (!overlay_.isNull()) {
        p.setOpacity(overlayOpacity_);
        p.setRenderHint(QPainter::SmoothPixmapTransform, false);
        const QSizeF c =
            overlayCovered_.isEmpty() ? QSizeF(image_.size()) : QSizeF(overlayCovered_);
        p.save();
        p.setClipRect(target);
        p.drawImage(QRectF(tl, c * zoom_), overlay_);
        p.restore();
        p.setOpacity(1.0);
    }
    if (gridShown_ && grid_ > 0 && grid_ * zoom_ >= 6.0) {
        p.setPen(QPen(QColor(255, 255, 255, 60), 1));
        for (int x = grid_; x < image_.width(); x += grid_) {
            const double wx = tl.x() + x * zoom_;
            p.drawLine(QPointF(wx, target.top()), QPointF(wx, target.bottom()));
        }
        for (int y = grid_; y < image_.height(); y += grid_) {
            const double wy = tl.y() + y * zoom_;
            p.drawLine(QPointF(target.left(), wy), QPointF(target.right(), wy));
        }
    }
    if (!highlight_.isNull()) {
        p.setPen(QPen(QColor(255, 220, 0), 2));
        p.setBrush(Qt::NoBrush);
        p.drawRect(QRectF(imageToWidget(highlight_.topLeft()),
                          QSizeF(highlight_.width() * zoom_, highlight_.height() * zoom_)));
    }
    if (!caption_.isEmpty()) {
        const QRect box = p.fontMetrics().boundingRect(caption_).adjusted(-4, -2, 4, 2);
        p.fillRect(box.translated(6 - box.left(), 6 - box.top()), QColor(0, 0, 0, 150));
        p.setPen(Qt::white);
        p.drawText(QPoint(6 + 4, 6 + 2 + p.fontMetrics().ascent()), caption_);
    }
}

void ImageView::wheelEvent(QWheelEvent* e) {
    if (image_.isNull())
        return;
    const double steps = e->angleDelta().y() / 120.0;
    if (steps == 0)
        return;
    const double factor = std::pow(1.25, steps);
    // Keep the image point under the cursor in place.
    const QPointF anchor = widgetToImage(e->position());
    const double z = std::clamp(zoom_ * factor, 0.02, 64.0);
    const QPointF c = anchor - (e->position() - QPointF(width() / 2.0, height() / 2.0)) / z;
    stopFollowing();
    fitted_ = false;
    applyView(z, c, true);
    e->accept();
}

void ImageView::mousePressEvent(QMouseEvent* e) {
    pressPos_ = lastPos_ = e->position().toPoint();
    dragging_ = false;
}

void ImageView::mouseMoveEvent(QMouseEvent* e) {
    const QPoint pos = e->position().toPoint();
    if (e->buttons() & (Qt::LeftButton | Qt::MiddleButton)) {
        if ((pos - pressPos_).manhattanLength() > 3)
            dragging_ = true;
        if (dragging_) {
            stopFollowing();
            fitted_ = false;
            applyView(zoom_, center_ - QPointF(pos - lastPos_) / zoom_, true);
        }
        lastPos_ = pos;
    }
    const QPointF ip = widgetToImage(e->position());
    const QPoint px(int(std::floor(ip.x())), int(std::floor(ip.y())));
    emit hovered(QRect(QPoint(0, 0), image_.size()).contains(px) ? px : QPoint(-1, -1));
}

void ImageView::mouseReleaseEvent(QMouseEvent* e) {
    if (!dragging_ && e->button() == Qt::LeftButton && !image_.isNull()) {
        const QPointF ip = widgetToImage(e->position());
        const QPoint px(int(std::floor(ip.x())), int(std::floor(ip.y())));
        if (QRect(QPoint(0, 0), image_.size()).contains(px))
            emit clicked(px);
    }
    dragging_ = false;
}

void ImageView::mouseDoubleClickEvent(QMouseEvent*) {
    fitToWindow();
}

void ImageView::resizeEvent(QResizeEvent*) {
    if (!followRect_.isNull())
        showImageRect(followRect_);
    else if (fitted_)
        fitToWindow();
}

void ImageView::leaveEvent(QEvent*) {
    emit hovered(QPoint(-1, -1));
}

} // namespace relume::ui
