// A small 2-D plot: line/marker/bar series, labelled axes with readable ticks (linear or log),
// vertical markers (the current setting), a legend, and a tooltip with the hovered point's
// settings. Renders to an image for export.
#pragma once

#include <QColor>
#include <QString>
#include <QWidget>

#include <vector>

namespace relume::ui {

struct PlotPoint {
    double x = 0, y = 0;
    QString tip; // shown on hover
};

struct PlotSeries {
    QString name;
    QColor color;
    std::vector<PlotPoint> points;
    bool lines = true;
    bool markers = true;
    bool bars = false;
    bool dashed = false;
};

struct PlotMarker {
    double x = 0;
    QString label;
    QColor color{90, 90, 90};
    bool labelAtBottom = false; // where the legend (top right) would cover it
};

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
    const std::vector<PlotSeries>& series() const { return series_; }
    const QString& title() const { return title_; }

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
    struct Frame; // the axes' ranges and the plot rectangle of one paint
    Frame frame(QRectF area, const QFontMetrics& fm) const;
    void paintTo(QPainter& p, QRectF area) const;
    QString title_, xLabel_, yLabel_, emptyText_;
    bool logX_ = false, logY_ = false, integerX_ = false;
    std::vector<PlotSeries> series_;
    std::vector<PlotMarker> markers_;
    int hoverSeries_ = -1, hoverPoint_ = -1;
};

// Tick positions for [lo, hi]: "nice" steps (1, 2, 5 x 10^n), or decades on a log axis.
std::vector<double> niceTicks(double lo, double hi, int maxTicks, bool log, double minStep = 0);
QString tickLabel(double v, double step);

} // namespace relume::ui
