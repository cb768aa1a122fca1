#include "panels/preview/preview_overlay.h"

#include <QKeyEvent>
#include <QLinearGradient>
#include <QMouseEvent>
#include <QPainter>
#include <QWheelEvent>

#include <algorithm>
#include <cmath>

namespace relume::ui {

PreviewOverlay::PreviewOverlay(PreviewSurface* surface, QWidget* parent)
    : QWidget(parent), surface_(surface) {
    setAttribute(Qt::WA_NoSystemBackground);
    setAutoFillBackground(false);
    setMouseTracking(true);
    setFocusPolicy(Qt::StrongFocus);
    setObjectName(QStringLiteral("previewOverlay"));
    setWhatsThis(tr("<b>Preview</b><br>The data set relit from the compressed bundle. Drag with "
                    "the left button to move the selected light (the image's centre is overhead, "
                    "its edge the horizon). Wheel: zoom about the pointer; middle button or "
                    "Space + drag: pan. <i>Fit</i> and <i>1:1</i> set the zoom. Side by side and "
                    "Split compare with the captured image nearest to the light, named with its "
                    "angle to the light; Difference shows |relit − captured| with an automatic "
                    "gain and a scale bar."));
    if (parent) {
        parent->installEventFilter(this);
        setGeometry(parent->rect());
    }
    raise();
}

bool PreviewOverlay::eventFilter(QObject* watched, QEvent* event) {
    if (watched == parentWidget() && event->type() == QEvent::Resize)
        setGeometry(parentWidget()->rect());
    return QWidget::eventFilter(watched, event);
}

void PreviewOverlay::setContent(const OverlayContent& content) {
    content_ = content;
    setToolTip(content.warning);
    update();
}

void PreviewOverlay::setView(const PreviewView& view) {
    const bool same = view.fit() == view_.fit() &&
                      (view.fit() || (view.zoom == view_.zoom && view.centre == view_.centre));
    view_ = view;
    update();
    if (!same)
        emit viewChanged(view_);
}

void PreviewOverlay::setSplit(double split) {
    split_ = std::clamp(split, 0.0, 1.0);
    update();
}

std::vector<QRectF> PreviewOverlay::imageRects() const {
    const QSize image = surface_ ? surface_->imageSize() : QSize();
    return previewRects(size(), image, content_.mode, content_.originalShown, view_);
}

QString PreviewOverlay::zoomText() const {
    const QSize image = surface_ ? surface_->imageSize() : QSize();
    const double s = previewScale(size(), image, content_.mode, content_.originalShown, view_);
    const QString pct = QStringLiteral("%1%").arg(std::lround(s * 100.0));
    return view_.fit() ? tr("Fit %1").arg(pct) : pct;
}

void PreviewOverlay::zoomToFit() {
    setView(PreviewView{});
}

void PreviewOverlay::zoomTo(double zoom) {
    const QSize image = surface_ ? surface_->imageSize() : QSize();
    setView(zoomViewTo(view_, size(), image, content_.mode, content_.originalShown, zoom));
}

double PreviewOverlay::splitX() const {
    const auto rects = imageRects();
    if (rects.empty())
        return -1;
    const QSize image = surface_->imageSize();
    const double px = std::round(split_ * image.width());
    return rects[0].left() + px * rects[0].width() / std::max(1, image.width());
}

namespace {
// A label on a dark rounded box at `at` (top-left), elided to end `maxRight` at the latest.
QRectF drawTag(QPainter& p, QPointF at, const QString& full, const QColor& bg,
               const QColor& fg = QColor(240, 240, 240), double maxRight = 1e9) {
    const QFontMetrics fm(p.font());
    // (QFontMetrics works in 26.6 fixed point: a huge width would overflow)
    const int room = int(std::clamp(maxRight - at.x() - 12, 40.0, 30000.0));
    const QString text = fm.elidedText(full, Qt::ElideRight, room);
    const QRectF box(at, QSizeF(fm.horizontalAdvance(text) + 12, fm.height() + 6));
    p.setPen(Qt::NoPen);
    p.setBrush(bg);
    p.drawRoundedRect(box, 3, 3);
    p.setPen(fg);
    p.drawText(box, Qt::AlignCenter, text);
    return box;
}
} // namespace

void PreviewOverlay::paintEvent(QPaintEvent*) {
    QPainter p(this);
    p.setRenderHint(QPainter::Antialiasing);
    const QColor tagBg(20, 20, 22, 200);
    const QColor tagFg(240, 240, 240);
    const double right = width() - 6.0;
    const auto rects = imageRects();
    const bool haveFrame = surface_ && !surface_->imageSize().isEmpty();
    if (!haveFrame && !content_.placeholder.isNull()) {
        const auto r = previewRects(size(), content_.placeholder.size(), PreviewMode::Relit, false);
        if (!r.empty()) {
            p.drawImage(r[0], content_.placeholder);
            if (!content_.placeholderLabel.isEmpty())
                drawTag(p, r[0].topLeft() + QPointF(6, 6), content_.placeholderLabel, tagBg);
        }
    }
    if (haveFrame && !rects.empty()) {
        const QRectF clip = QRectF(rect()).adjusted(6, 6, -6, -6);
        auto tagAt = [&](const QRectF& r) {
            const QRectF v = r.intersected(clip);
            return (v.isEmpty() ? clip : v).topLeft();
        };
        if (content_.mode == PreviewMode::SideBySide && content_.originalShown &&
            rects.size() > 1) {
            drawTag(p, tagAt(rects[0]), content_.relitLabel, tagBg, tagFg,
                    std::min(right, rects[1].left() - 4));
            drawTag(p, tagAt(rects[1]), content_.capturedLabel, tagBg, tagFg, right);
        } else if (content_.mode == PreviewMode::Split && content_.originalShown) {
            const double x = splitX();
            p.setPen(QPen(QColor(255, 255, 255, 220), 2));
            p.drawLine(QPointF(x, rects[0].top()), QPointF(x, rects[0].bottom()));
            const double cy = std::clamp(height() / 2.0, rects[0].top(), rects[0].bottom());
            p.setBrush(QColor(255, 255, 255, 220));
            p.setPen(Qt::NoPen);
            p.drawEllipse(QPointF(x, cy), 7, 7);
            const QFontMetrics fm(font());
            const QString left = tr("◀ %1").arg(content_.relitLabel);
            const QString rightText = tr("%1 ▶").arg(content_.capturedLabel);
            const double top = tagAt(rects[0]).y();
            drawTag(p, QPointF(std::max(6.0, x - 8 - fm.horizontalAdvance(left) - 12), top), left,
                    tagBg);
            drawTag(p, QPointF(x + 8, top + fm.height() + 10), rightText, tagBg, tagFg, right);
        } else if (content_.mode == PreviewMode::Difference && content_.originalShown) {
            const double gain = surface_->differenceGain();
            if (gain > 0) {
                // Scale bar: black = equal, white = 255 / gain levels of 255 or more.
                const QRectF bar(width() - 190, height() - 44, 160, 10);
                QLinearGradient g(bar.topLeft(), bar.topRight());
                g.setColorAt(0, Qt::black);
                g.setColorAt(1, Qt::white);
                p.setPen(Qt::NoPen);
                p.setBrush(tagBg);
                p.drawRoundedRect(bar.adjusted(-8, -22, 8, 20), 3, 3);
                p.setBrush(g);
                p.setPen(QPen(QColor(160, 160, 160), 1));
                p.drawRect(bar);
                p.setPen(QColor(240, 240, 240));
                const QString max =
                    tr("%1 levels").arg(255.0 / gain, 0, 'f', 255.0 / gain < 10 ? 1 : 0);
                p.drawText(QRectF(bar.left(), bar.top() - 20, bar.width(), 18),
                           Qt::AlignLeft | Qt::AlignVCenter,
                           tr("|relit − captured|  ×%1").arg(gain, 0, 'f', 1));
                p.drawText(QRectF(bar.left(), bar.bottom() + 2, bar.width(), 16),
                           Qt::AlignLeft | Qt::AlignVCenter, QStringLiteral("0"));
                p.drawText(QRectF(bar.left(), bar.bottom() + 2, bar.width(), 16),
                           Qt::AlignRight | Qt::AlignVCenter, max);
            }
            drawTag(
                p, tagAt(rects[0]),
                tr("Difference: %1 against %2").arg(content_.relitLabel, content_.capturedLabel),
                tagBg, tagFg, right);
        }
    }
    double y = 6;
    if (!content_.warning.isEmpty()) {
        // Left of the difference view's scale bar; the whole text is the tooltip.
        const bool bar = content_.mode == PreviewMode::Difference && content_.originalShown;
        drawTag(p, QPointF(6, height() - 32), content_.warning, QColor(120, 70, 0, 230),
                QColor(255, 236, 180), bar ? width() - 206.0 : right);
    }
    if (!content_.status.isEmpty())
        drawTag(
            p,
            QPointF(width() - 6 - QFontMetrics(font()).horizontalAdvance(content_.status) - 12, y),
            content_.status, QColor(30, 60, 100, 220));
    if (haveFrame)
        drawTag(p, QPointF(6, height() - 58 + (content_.warning.isEmpty() ? 26 : 0)), zoomText(),
                tagBg);
}

void PreviewOverlay::wheelEvent(QWheelEvent* e) {
    const QSize image = surface_ ? surface_->imageSize() : QSize();
    const double steps = e->angleDelta().y() / 120.0;
    if (image.isEmpty() || steps == 0) {
        e->ignore();
        return;
    }
    setView(zoomView(view_, size(), image, content_.mode, content_.originalShown, e->position(),
                     std::pow(1.25, steps)));
    e->accept();
}

void PreviewOverlay::dragLight(QPointF at) {
    if (!dragRect_.isEmpty())
        emit lightDragged(directionAtPoint(dragRect_, size(), at));
}

void PreviewOverlay::mousePressEvent(QMouseEvent* e) {
    setFocus(Qt::MouseFocusReason);
    last_ = e->position();
    const auto rects = imageRects();
    if (e->button() == Qt::MiddleButton || (e->button() == Qt::LeftButton && space_)) {
        drag_ = Drag::Pan;
        setCursor(Qt::ClosedHandCursor);
    } else if (e->button() == Qt::LeftButton && !rects.empty()) {
        if (content_.mode == PreviewMode::Split && content_.originalShown &&
            std::abs(e->position().x() - splitX()) <= 8) {
            drag_ = Drag::Split;
        } else {
            drag_ = Drag::Light;
            dragRect_ = rects[0];
            for (const QRectF& r : rects)
                if (r.contains(e->position()))
                    dragRect_ = r;
            dragLight(e->position());
        }
    }
    e->accept();
}

void PreviewOverlay::mouseMoveEvent(QMouseEvent* e) {
    const QPointF at = e->position();
    switch (drag_) {
    case Drag::Pan: {
        const QSize image = surface_ ? surface_->imageSize() : QSize();
        setView(panView(view_, size(), image, content_.mode, content_.originalShown, at - last_));
        break;
    }
    case Drag::Light:
        dragLight(at);
        break;
    case Drag::Split: {
        const auto rects = imageRects();
        if (!rects.empty() && rects[0].width() > 0) {
            setSplit((at.x() - rects[0].left()) / rects[0].width());
            emit splitChanged(split_);
        }
        break;
    }
    case Drag::None:
        if (content_.mode == PreviewMode::Split && content_.originalShown &&
            std::abs(at.x() - splitX()) <= 8)
            setCursor(Qt::SplitHCursor);
        else if (space_)
            setCursor(Qt::OpenHandCursor);
        else
            setCursor(Qt::CrossCursor);
        break;
    }
    last_ = at;
    e->accept();
}

void PreviewOverlay::mouseReleaseEvent(QMouseEvent* e) {
    drag_ = Drag::None;
    dragRect_ = QRectF();
    setCursor(space_ ? Qt::OpenHandCursor : Qt::CrossCursor);
    e->accept();
}

void PreviewOverlay::keyPressEvent(QKeyEvent* e) {
    if (e->key() == Qt::Key_Space) {
        if (!e->isAutoRepeat())
            space_ = true;
        setCursor(Qt::OpenHandCursor);
        e->accept();
        return;
    }
    QWidget::keyPressEvent(e);
}

void PreviewOverlay::keyReleaseEvent(QKeyEvent* e) {
    if (e->key() == Qt::Key_Space) {
        if (!e->isAutoRepeat())
            space_ = false;
        setCursor(Qt::CrossCursor);
        e->accept();
        return;
    }
    QWidget::keyReleaseEvent(e);
}

} // namespace relume::ui
