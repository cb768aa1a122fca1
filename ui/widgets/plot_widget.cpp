#include "widgets/plot_widget.h"

#include <QMouseEvent>
#include <QPainter>
#include <QToolTip>

namespace relume::ui {

PlotWidget::PlotWidget(QWidget* parent) : QWidget(parent) {
    setMouseTracking(true);
    setEmptyText(tr("No data yet"));
}

void PlotWidget::setTitle(const QString& t) {
    plot_.title = t;
    update();
}
void PlotWidget::setAxisLabels(const QString& x, const QString& y) {
    plot_.xLabel = x;
    plot_.yLabel = y;
    update();
}
void PlotWidget::setLogX(bool on) {
    plot_.logX = on;
    update();
}
void PlotWidget::setLogY(bool on) {
    plot_.logY = on;
    update();
}
void PlotWidget::setIntegerX(bool on) {
    plot_.integerX = on;
    update();
}
void PlotWidget::setSeries(std::vector<PlotSeries> s) {
    plot_.series = std::move(s);
    hover_ = {};
    update();
}
void PlotWidget::setMarkers(std::vector<PlotMarker> m) {
    plot_.guides = std::move(m);
    update();
}
void PlotWidget::setEmptyText(const QString& t) {
    plot_.emptyText = t;
    update();
}

plot::Frame PlotWidget::frame() const {
    return plot::layout(plot_, QRectF(rect()), fontMetrics());
}

plot::Style PlotWidget::style() const {
    plot::Style s;
    s.base = palette().color(QPalette::Base);
    s.text = palette().color(QPalette::Text);
    s.grid = palette().color(QPalette::Mid).lighter(130);
    s.placeholder = palette().color(QPalette::PlaceholderText);
    return s;
}

QPointF PlotWidget::toWidget(double x, double y) const {
    const plot::Frame f = frame();
    return {f.tx(x), f.ty(y)};
}

void PlotWidget::paintEvent(QPaintEvent*) {
    QPainter p(this);
    plot::paint(p, plot_, QRectF(rect()), style(), hover_);
}

QString PlotWidget::tipAt(QPoint pos) const {
    const plot::Hit h = plot::nearest(plot_, frame(), QPointF(pos));
    return h.series >= 0 ? plot_.series[size_t(h.series)].points[size_t(h.point)].tip : QString();
}

void PlotWidget::mouseMoveEvent(QMouseEvent* e) {
    const plot::Hit h = plot::nearest(plot_, frame(), e->position());
    if (h.series != hover_.series || h.point != hover_.point) {
        hover_ = h;
        update();
    }
    const QString tip =
        h.series >= 0 ? plot_.series[size_t(h.series)].points[size_t(h.point)].tip : QString();
    if (!tip.isEmpty())
        QToolTip::showText(e->globalPosition().toPoint(), tip, this);
    else
        QToolTip::hideText();
}

void PlotWidget::leaveEvent(QEvent*) {
    hover_ = {};
    update();
}

QImage PlotWidget::renderImage(QSize size) const {
    return plot::render(plot_, size, style(), font());
}

} // namespace relume::ui
