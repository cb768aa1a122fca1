// The plot renderer shared by the studio's PlotWidget and the bench's PNG figures: line, marker
// and bar series, labelled axes with readable ticks (linear or log), guide lines, per-point
// labels, a legend, drawn with QPainter on any paint device. Needs only Qt6::Gui (a QImage and a
// QGuiApplication, which may run on the offscreen platform), no widgets.
#pragma once

#include <QColor>
#include <QFont>
#include <QImage>
#include <QRectF>
#include <QString>

#include <vector>

class QPainter;
class QFontMetrics;

namespace relume::plot {

enum class Shape { Disc, Square, Triangle, Diamond, Cross };

struct Point {
    double x = 0, y = 0;
    QString tip{};   // shown on hover (PlotWidget)
    QString label{}; // drawn beside the point's marker
};

// Non-finite points, and points <= 0 on a log axis, are skipped (a line breaks there).
struct Series {
    QString name{};
    QColor color{}; // invalid: paletteColor(series index)
    std::vector<Point> points{};
    bool lines = true;
    bool markers = true;
    bool bars = false;
    bool dashed = false;
    Shape shape = Shape::Disc;
};

// A dashed reference line at a value of x (vertical) or y (horizontal), with a label.
struct Guide {
    double value = 0;
    QString label{};
    QColor color{90, 90, 90};
    bool labelAtBottom = false; // vertical guides: where a legend (top right) would cover it
    bool vertical = true;
};

enum class Legend {
    Inside,
    Right
}; // top right inside the plot (two or more named series),
   // or right of the plot (any named series)

struct Plot {
    QString title, xLabel, yLabel;
    QString emptyText = QStringLiteral("no data"); // shown when no point can be drawn
    bool logX = false, logY = false;
    bool integerX = false; // ticks on whole numbers only (k, orders, components)
    std::vector<Series> series;
    std::vector<Guide> guides;
    Legend legend = Legend::Inside;
};

struct Style {
    QColor base{255, 255, 255}, text{0, 0, 0}, grid{200, 200, 200}, placeholder{128, 128, 128};
};

// The axes' ranges and the plot rectangle of one paint.
struct Frame {
    QRectF plot;
    double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    bool logX = false, logY = false, empty = true;
    double tx(double x) const;
    double ty(double y) const;
    bool drawable(double x, double y) const; // finite, and > 0 on a log axis
};

Frame layout(const Plot& plot, QRectF area, const QFontMetrics& fm);

struct Hit {
    int series = -1, point = -1;
};
// The drawable point nearest to pos within radius pixels (none: -1, -1).
Hit nearest(const Plot& plot, const Frame& f, QPointF pos, double radius = 10);

// Paints the plot into area (background included); hover: a point drawn with a ring.
void paint(QPainter& p, const Plot& plot, QRectF area, const Style& style = {}, Hit hover = {});
// The plot as an image of the given size, in the given font (default: the application's).
QImage render(const Plot& plot, QSize size, const Style& style = {}, const QFont& font = {});

// Palette entry i (cycled): the default colours of series without one.
QColor paletteColor(int i);

// Tick positions for [lo, hi]: "nice" steps (1, 2, 2.5, 5 x 10^n) giving at most maxTicks, or
// on a log axis decades (with 2 and 5 between them over few decades, every n-th decade over
// many, linear ticks inside one decade).
std::vector<double> niceTicks(double lo, double hi, int maxTicks, bool log, double minStep = 0);
// A tick label with no more digits than the step between ticks needs.
QString tickLabel(double v, double step);

} // namespace relume::plot
