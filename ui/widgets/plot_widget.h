// A small 2-D plot widget: line/marker/bar series, labelled axes with readable ticks (linear or
// log), vertical markers (the current setting), a legend, and a tooltip with the hovered point's
// settings. Drawn by the shared plot renderer (plot/plot_render.h, also the bench's figures);
// renders to an image for export.
#pragma once

#include "plot/plot_render.h"

#include <QColor>
#include <QString>
#include <QWidget>

#include <vector>

namespace relume::ui {

using PlotPoint = plot::Point;
using PlotSeries = plot::Series;
using PlotMarker = plot::Guide; // {value, label, colour, labelAtBottom, vertical}
using plot::niceTicks;
using plot::tickLabel;

class PlotWidget : public QWidget {
    Q_OBJECT
public:
    explicit PlotWidget(QWidget* parent = nullptr);

    void setTitle(const QString& title);
    void setAxisLabels(const QString& x, const QString& y);
    void setLogX(bool on);
    void setLogY(bool on);
    // Ticks on whole numbers only (k, orders, components).
    void setIntegerX(bool on);
    void setSeries(std::vector<PlotSeries> series);
    void setMarkers(std::vector<PlotMarker> markers);
    void setEmptyText(const QString& text);
    const std::vector<PlotSeries>& series() const { return plot_.series; }
    const QString& title() const { return plot_.title; }

    // The tip of the point nearest to a widget position (within a few pixels), or empty.
    QString tipAt(QPoint pos) const;
    // Widget position of a data point (for tests and tooltips).
    QPointF toWidget(double x, double y) const;
    QImage renderImage(QSize size) const;

    QSize sizeHint() const override { return {380, 240}; }
    QSize minimumSizeHint() const override { return {180, 120}; }

protected:
    void paintEvent(QPaintEvent*) override;
    void mouseMoveEvent(QMouseEvent*) override;
    void leaveEvent(QEvent*) override;

private:
    plot::Frame frame() const;
    plot::Style style() const;
    plot::Plot plot_;
    plot::Hit hover_;
};

} // namespace relume::ui
