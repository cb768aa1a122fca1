#include "plot/plot_render.h"

#include <QFontMetrics>
#include <QPainter>
#include <QPainterPath>
#include <QPolygonF>

#include <algorithm>
#include <cmath>
#include <limits>

namespace relume::plot {

namespace {

// Matplotlib's "tab10": distinct in colour and in lightness.
constexpr QRgb kPalette[] = {0x1f77b4, 0xd62728, 0x2ca02c, 0xff7f0e, 0x9467bd,
                             0x8c564b, 0xe377c2, 0x7f7f7f, 0xbcbd22, 0x17becf};
constexpr int kPaletteSize = int(sizeof(kPalette) / sizeof(kPalette[0]));

std::vector<double> linearTicks(double lo, double hi, int maxTicks, double minStep) {
    std::vector<double> t;
    // The smallest 1-2-2.5-5 step giving at most maxTicks ticks, but never fewer than two.
    auto count = [&](double step) {
        return int(std::floor(hi / step + 1e-9) - std::ceil(lo / step - 1e-9)) + 1;
    };
    const double e0 = std::floor(std::log10(hi - lo));
    double chosen = 0, lastTwo = 0;
    for (double e = e0 - 3; e <= e0 + 1 && chosen == 0; ++e)
        for (double m : {1.0, 2.0, 2.5, 5.0}) {
            const double step = m * std::pow(10.0, e);
            if (step < minStep * (1 - 1e-9) ||
                (minStep >= 1 && std::abs(step - std::round(step)) > 1e-9))
                continue;
            const int n = count(step);
            if (n >= 2)
                lastTwo = step;
            if (n >= 2 && n <= std::max(2, maxTicks)) {
                chosen = step;
                break;
            }
        }
    if (chosen == 0)
        chosen = lastTwo > 0 ? lastTwo : std::max(minStep, hi - lo);
    for (double v = std::ceil(lo / chosen - 1e-9) * chosen; v <= hi + chosen * 1e-9; v += chosen)
        t.push_back(std::abs(v) < chosen * 1e-9 ? 0.0 : v);
    return t;
}

// The labels of ticks t: as many digits as the gap between ticks needs (on a log axis: the
// tick's decade, or the gap to a neighbour where that is finer, as inside one decade).
std::vector<QString> tickLabels(const std::vector<double>& t, bool log) {
    std::vector<QString> out;
    for (size_t i = 0; i < t.size(); ++i) {
        double step = t.size() > 1 ? t[1] - t[0] : 1.0;
        if (log) {
            step = t[i] > 0 ? std::pow(10.0, std::floor(std::log10(t[i]) + 1e-9)) : 1.0;
            if (i > 0)
                step = std::min(step, t[i] - t[i - 1]);
            if (i + 1 < t.size())
                step = std::min(step, t[i + 1] - t[i]);
        }
        out.push_back(tickLabel(t[i], step));
    }
    return out;
}

void pad(double& lo, double& hi, bool log, double frac, double extraHi) {
    if (log) {
        double a = std::log10(lo), b = std::log10(hi);
        if (b - a < 1e-4) {
            a -= std::log10(2.0);
            b += std::log10(2.0);
        }
        const double d = (b - a) * frac;
        lo = std::pow(10.0, a - d);
        hi = std::pow(10.0, b + d + (b - a) * extraHi);
    } else {
        if (hi - lo < 1e-12) {
            const double d = std::max(std::abs(lo) * 0.1, 1.0);
            lo -= d;
            hi += d;
        }
        const double d = (hi - lo) * frac;
        const double e = (hi - lo) * extraHi;
        lo -= d;
        hi += d + e;
    }
}

QColor seriesColor(const Series& s, size_t i) {
    return s.color.isValid() ? s.color : paletteColor(int(i));
}

void drawMarker(QPainter& p, QPointF c, Shape shape, QColor color) {
    const double r = 3.5;
    p.setPen(QPen(color.darker(130), 1));
    p.setBrush(color);
    switch (shape) {
    case Shape::Disc:
        p.drawEllipse(c, r, r);
        break;
    case Shape::Square:
        p.drawRect(QRectF(c.x() - r, c.y() - r, 2 * r, 2 * r));
        break;
    case Shape::Triangle:
        p.drawPolygon(
            QPolygonF({c + QPointF(0, -r - 1), c + QPointF(r + 0.5, r), c + QPointF(-r - 0.5, r)}));
        break;
    case Shape::Diamond:
        p.drawPolygon(QPolygonF({c + QPointF(0, -r - 1), c + QPointF(r + 1, 0),
                                 c + QPointF(0, r + 1), c + QPointF(-r - 1, 0)}));
        break;
    case Shape::Cross:
        p.setPen(QPen(color, 2));
        p.drawLine(c + QPointF(-r, -r), c + QPointF(r, r));
        p.drawLine(c + QPointF(-r, r), c + QPointF(r, -r));
        break;
    }
}

int namedSeries(const Plot& plot) {
    return int(std::count_if(plot.series.begin(), plot.series.end(),
                             [](const Series& s) { return !s.name.isEmpty(); }));
}

bool showLegend(const Plot& plot) {
    const int n = namedSeries(plot);
    return plot.legend == Legend::Right ? n > 0 : n > 1;
}

double legendTextWidth(const Plot& plot, const QFontMetrics& fm) {
    double w = 0;
    for (const auto& s : plot.series)
        if (!s.name.isEmpty())
            w = std::max(w, double(fm.horizontalAdvance(s.name)));
    return w;
}

int xTickCount(const Frame& f) {
    return std::max(2, int(f.plot.width() / 70));
}
int yTickCount(const Frame& f) {
    return std::max(2, int(f.plot.height() / 40));
}

} // namespace

QColor paletteColor(int i) {
    return QColor::fromRgb(kPalette[((i % kPaletteSize) + kPaletteSize) % kPaletteSize]);
}

std::vector<double> niceTicks(double lo, double hi, int maxTicks, bool log, double minStep) {
    std::vector<double> t;
    if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi) || (log && !(lo > 0)))
        return t;
    if (!log)
        return linearTicks(lo, hi, maxTicks, minStep);
    const double a = std::floor(std::log10(lo) + 1e-9), b = std::ceil(std::log10(hi) - 1e-9);
    const int decades = int(b - a);
    const bool fine = decades <= 2 || 3 * decades <= maxTicks; // 1, 2, 5 per decade where room
    const int every = std::max(1, int(std::ceil(decades / double(std::max(2, maxTicks)))));
    for (double e = a; e <= b; ++e) {
        if (int(e - a) % every != 0)
            continue;
        for (double m : fine ? std::vector<double>{1, 2, 5} : std::vector<double>{1}) {
            const double v = m * std::pow(10.0, e);
            if (v >= lo * 0.999 && v <= hi * 1.001)
                t.push_back(v);
        }
    }
    if (t.size() < 2) { // a narrow range inside about one decade: linear ticks
        t = linearTicks(lo, hi, std::min(maxTicks, 5), minStep);
        t.erase(std::remove_if(t.begin(), t.end(), [](double v) { return v <= 0; }), t.end());
    }
    return t;
}

QString tickLabel(double v, double step) {
    if (std::abs(v) >= 1e5 || (v != 0 && std::abs(v) < 1e-3))
        return QString::number(v, 'g', 3);
    // The fewest decimals that write the step exactly (0.025: 3, 2.5: 1, 10: 0), at most 6.
    int decimals = 0;
    if (step > 0 && std::isfinite(step))
        for (double scaled = step;
             decimals < 6 && std::abs(scaled - std::round(scaled)) > 1e-6 * std::max(1.0, scaled);
             scaled *= 10)
            ++decimals;
    if (std::abs(v - std::round(v)) > 1e-9 && decimals == 0)
        decimals = 1;
    return QString::number(v, 'f', decimals);
}

double Frame::tx(double x) const {
    const double a = logX ? std::log10(x0) : x0, b = logX ? std::log10(x1) : x1;
    const double v = logX ? std::log10(std::max(x, 1e-300)) : x;
    return plot.left() + (v - a) / (b - a) * plot.width();
}

double Frame::ty(double y) const {
    const double a = logY ? std::log10(y0) : y0, b = logY ? std::log10(y1) : y1;
    const double v = logY ? std::log10(std::max(y, 1e-300)) : y;
    return plot.bottom() - (v - a) / (b - a) * plot.height();
}

bool Frame::drawable(double x, double y) const {
    return std::isfinite(x) && std::isfinite(y) && (!logX || x > 0) && (!logY || y > 0);
}

Frame layout(const Plot& plot, QRectF area, const QFontMetrics& fm) {
    Frame f;
    f.logX = plot.logX;
    f.logY = plot.logY;
    double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
    bool anyBars = false, anyLabels = false;
    for (const auto& s : plot.series) {
        anyBars |= s.bars;
        for (const auto& p : s.points) {
            if (!f.drawable(p.x, p.y))
                continue;
            anyLabels |= !p.label.isEmpty();
            xmin = std::min(xmin, p.x);
            xmax = std::max(xmax, p.x);
            ymin = std::min(ymin, p.y);
            ymax = std::max(ymax, p.y);
        }
    }
    f.empty = !std::isfinite(xmin);
    for (const auto& g : plot.guides)
        if (!f.empty && std::isfinite(g.value) &&
            (!(g.vertical ? f.logX : f.logY) || g.value > 0)) {
            double& lo = g.vertical ? xmin : ymin;
            double& hi = g.vertical ? xmax : ymax;
            lo = std::min(lo, g.value);
            hi = std::max(hi, g.value);
        }
    if (f.empty) {
        xmin = f.logX ? 1 : 0;
        ymin = f.logY ? 1 : 0;
        xmax = ymax = 10;
    }
    // Point labels are drawn right of their markers: room for them on the x axis.
    pad(xmin, xmax, f.logX, anyBars ? 0.08 : 0.05, anyLabels ? 0.12 : 0.0);
    if (anyBars && !f.logY)
        ymin = std::min(0.0, ymin);
    pad(ymin, ymax, f.logY, 0.08, 0.0);
    if (anyBars && !f.logY && ymin < 0 && ymin > -1e-12)
        ymin = 0;
    f.x0 = xmin;
    f.x1 = xmax;
    f.y0 = ymin;
    f.y1 = ymax;
    const double lh = fm.height();
    const double top = area.top() + (plot.title.isEmpty() ? 8 : lh + 12);
    const double bottom = area.bottom() - 2 * lh - 10;
    // The left margin fits the widest y tick label (ticks depend on the height only).
    f.plot = QRectF(QPointF(area.left(), top), QPointF(area.right(), bottom));
    const auto yt = niceTicks(f.y0, f.y1, yTickCount(f), f.logY);
    double labelW = fm.horizontalAdvance(QStringLiteral("00.0"));
    for (const QString& l : tickLabels(yt, f.logY))
        labelW = std::max(labelW, double(fm.horizontalAdvance(l)));
    const double left = area.left() + lh + 8 + labelW + 6;
    double right = area.right() - 14;
    if (plot.legend == Legend::Right && showLegend(plot))
        right -= legendTextWidth(plot, fm) + 34;
    // On pixel centres: the 1-pixel frame and grid lines stay crisp.
    auto snap = [](double v) { return std::floor(v) + 0.5; };
    f.plot = QRectF(QPointF(snap(left), snap(top)), QPointF(snap(right), snap(bottom)));
    return f;
}

Hit nearest(const Plot& plot, const Frame& f, QPointF pos, double radius) {
    double best = radius * radius;
    Hit hit;
    for (size_t si = 0; si < plot.series.size(); ++si)
        for (size_t pi = 0; pi < plot.series[si].points.size(); ++pi) {
            const auto& pt = plot.series[si].points[pi];
            if (!f.drawable(pt.x, pt.y))
                continue;
            const double dx = f.tx(pt.x) - pos.x(), dy = f.ty(pt.y) - pos.y();
            if (dx * dx + dy * dy <= best) {
                best = dx * dx + dy * dy;
                hit = {int(si), int(pi)};
            }
        }
    return hit;
}

void paint(QPainter& p, const Plot& plot, QRectF area, const Style& style, Hit hover) {
    p.save();
    p.setRenderHint(QPainter::Antialiasing, true);
    p.setRenderHint(QPainter::TextAntialiasing, true);
    p.fillRect(area, style.base);
    const QFontMetrics fm = p.fontMetrics();
    const Frame f = layout(plot, area, fm);
    if (!plot.title.isEmpty()) {
        p.save();
        QFont bold = p.font();
        bold.setBold(true);
        p.setFont(bold);
        p.setPen(style.text);
        p.drawText(QRectF(area.left(), area.top() + 5, area.width(), fm.height()),
                   Qt::AlignHCenter | Qt::AlignTop, plot.title);
        p.restore();
    }
    if (f.plot.width() < 20 || f.plot.height() < 20) {
        p.restore();
        return;
    }
    // Grid and ticks.
    const auto xt = niceTicks(f.x0, f.x1, xTickCount(f), f.logX, plot.integerX ? 1.0 : 0.0);
    const auto yt = niceTicks(f.y0, f.y1, yTickCount(f), f.logY);
    p.setPen(QPen(style.grid, 1, Qt::DotLine));
    for (double v : xt)
        p.drawLine(QPointF(f.tx(v), f.plot.top()), QPointF(f.tx(v), f.plot.bottom()));
    for (double v : yt)
        p.drawLine(QPointF(f.plot.left(), f.ty(v)), QPointF(f.plot.right(), f.ty(v)));
    p.setPen(style.text);
    const auto xl = tickLabels(xt, f.logX), yl = tickLabels(yt, f.logY);
    for (size_t i = 0; i < xt.size(); ++i)
        p.drawText(QRectF(f.tx(xt[i]) - 50, f.plot.bottom() + 3, 100, fm.height()),
                   Qt::AlignHCenter, xl[i]);
    for (size_t i = 0; i < yt.size(); ++i)
        p.drawText(QRectF(area.left(), f.ty(yt[i]) - fm.height() / 2.0,
                          f.plot.left() - area.left() - 5, fm.height()),
                   Qt::AlignRight | Qt::AlignVCenter, yl[i]);
    p.setPen(QPen(style.text, 1));
    p.setBrush(Qt::NoBrush);
    p.drawRect(f.plot);
    // Axis labels.
    p.drawText(
        QRectF(f.plot.left(), f.plot.bottom() + fm.height() + 5, f.plot.width(), fm.height()),
        Qt::AlignHCenter, plot.xLabel);
    p.save();
    p.translate(area.left() + 3, f.plot.center().y());
    p.rotate(-90);
    p.drawText(QRectF(-f.plot.height() / 2, 0, f.plot.height(), fm.height()), Qt::AlignHCenter,
               plot.yLabel);
    p.restore();
    if (f.empty) {
        p.setPen(style.placeholder);
        p.drawText(f.plot, Qt::AlignCenter | Qt::TextWordWrap, plot.emptyText);
        p.restore();
        return;
    }
    p.save();
    p.setClipRect(f.plot.adjusted(-4, -4, 4, 4));
    QColor labelBg = style.base;
    labelBg.setAlpha(210);
    for (const auto& g : plot.guides) {
        if (!std::isfinite(g.value) || ((g.vertical ? f.logX : f.logY) && g.value <= 0))
            continue;
        p.setPen(QPen(g.color, 1.5, Qt::DashLine));
        const double tw = fm.horizontalAdvance(g.label) + 6;
        QRectF box;
        if (g.vertical) {
            const double x = f.tx(g.value);
            p.drawLine(QPointF(x, f.plot.top()), QPointF(x, f.plot.bottom()));
            // The label on a light box, left of the line when it would leave the plot.
            const double lx = x + 3 + tw > f.plot.right() ? x - 3 - tw : x + 3;
            box = QRectF(lx, g.labelAtBottom ? f.plot.bottom() - fm.height() - 2 : f.plot.top() + 2,
                         tw, fm.height());
        } else {
            const double y = f.ty(g.value);
            p.drawLine(QPointF(f.plot.left(), y), QPointF(f.plot.right(), y));
            // Above the line at the left, below it when it would leave the plot.
            const double ly = y - fm.height() - 2 < f.plot.top() ? y + 2 : y - fm.height() - 2;
            box = QRectF(f.plot.left() + 4, ly, tw, fm.height());
        }
        if (!g.label.isEmpty()) {
            p.fillRect(box, labelBg);
            p.drawText(box, Qt::AlignCenter, g.label);
        }
    }
    for (size_t si = 0; si < plot.series.size(); ++si) {
        const auto& s = plot.series[si];
        const QColor color = seriesColor(s, si);
        // Runs of drawable points: a skipped point breaks the line.
        std::vector<std::vector<QPointF>> runs(1);
        std::vector<QPointF> pts;
        for (const auto& pt : s.points) {
            if (!f.drawable(pt.x, pt.y)) {
                if (!runs.back().empty())
                    runs.emplace_back();
                continue;
            }
            pts.push_back({f.tx(pt.x), f.ty(pt.y)});
            runs.back().push_back(pts.back());
        }
        if (s.bars) {
            const double w = f.plot.width() / double(std::max<size_t>(8, pts.size() * 2));
            const double base = f.ty(f.logY ? f.y0 : std::max(0.0, f.y0));
            p.setPen(Qt::NoPen);
            p.setBrush(color);
            for (const auto& q : pts)
                p.drawRect(QRectF(q.x() - w / 2, q.y(), w, base - q.y()));
            continue;
        }
        if (s.lines) {
            p.setPen(QPen(color, 2, s.dashed ? Qt::DashLine : Qt::SolidLine));
            p.setBrush(Qt::NoBrush);
            for (const auto& run : runs)
                if (run.size() > 1) {
                    QPainterPath path(run[0]);
                    for (size_t i = 1; i < run.size(); ++i)
                        path.lineTo(run[i]);
                    p.drawPath(path);
                }
        }
        if (s.markers)
            for (const auto& q : pts)
                drawMarker(p, q, s.shape, color);
        p.setPen(color.darker(115));
        for (const auto& pt : s.points)
            if (!pt.label.isEmpty() && f.drawable(pt.x, pt.y))
                p.drawText(QPointF(f.tx(pt.x) + 6, f.ty(pt.y) - 4), pt.label);
    }
    if (hover.series >= 0 && size_t(hover.series) < plot.series.size() && hover.point >= 0 &&
        size_t(hover.point) < plot.series[size_t(hover.series)].points.size()) {
        const auto& pt = plot.series[size_t(hover.series)].points[size_t(hover.point)];
        p.setPen(QPen(style.text, 2));
        p.setBrush(Qt::NoBrush);
        p.drawEllipse(QPointF(f.tx(pt.x), f.ty(pt.y)), 7, 7);
    }
    p.restore();
    // Legend: top right inside the plot, or right of it.
    if (showLegend(plot)) {
        const double lw = legendTextWidth(plot, fm);
        const double rowH = fm.height() + 2;
        const QRectF box =
            plot.legend == Legend::Inside
                ? QRectF(f.plot.right() - lw - 34, f.plot.top() + 4, lw + 28,
                         namedSeries(plot) * rowH + 6)
                : QRectF(f.plot.right() + 8, f.plot.top(), lw + 28, namedSeries(plot) * rowH + 6);
        if (plot.legend == Legend::Inside) {
            p.setPen(QPen(style.grid));
            QColor bg = style.base;
            bg.setAlpha(220);
            p.setBrush(bg);
            p.drawRect(box);
        }
        double y = box.top() + 3;
        for (size_t si = 0; si < plot.series.size(); ++si) {
            const auto& s = plot.series[si];
            if (s.name.isEmpty())
                continue;
            const QColor color = seriesColor(s, si);
            const double cy = y + rowH / 2.0;
            if (s.lines || s.bars) {
                p.setPen(QPen(color, s.bars ? 6 : 2, s.dashed ? Qt::DashLine : Qt::SolidLine));
                p.drawLine(QPointF(box.left() + 4, cy), QPointF(box.left() + 20, cy));
            }
            if (s.markers && !s.bars)
                drawMarker(p, QPointF(box.left() + 12, cy), s.shape, color);
            p.setPen(style.text);
            p.drawText(QRectF(box.left() + 24, y, lw + 4, rowH), Qt::AlignLeft | Qt::AlignVCenter,
                       s.name);
            y += rowH;
        }
    }
    p.restore();
}

QImage render(const Plot& plot, QSize size, const Style& style, const QFont& font) {
    QImage img(size, QImage::Format_ARGB32_Premultiplied);
    img.fill(style.base);
    QPainter p(&img);
    p.setFont(font);
    paint(p, plot, QRectF(0, 0, size.width(), size.height()), style);
    p.end();
    return img;
}

} // namespace relume::plot
