#include "widgets/plot_widget.h"

#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <QToolTip>

#include <algorithm>
#include <cmath>
#include <limits>

namespace relume::ui {

std::vector<double> niceTicks(double lo, double hi, int maxTicks, bool log, double minStep) {
    std::vector<double> t;
    if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi))
        return t;
    if (log) {
        const double a = std::floor(std::log10(lo)), b = std::ceil(std::log10(hi));
        const bool fine = b - a <= 2;
        for (double e = a; e <= b; ++e)
            for (double m : fine ? std::vector<double>{1, 2, 5} : std::vector<double>{1}) {
                const double v = m * std::pow(10.0, e);
                if (v >= lo * 0.999 && v <= hi * 1.001)
                    t.push_back(v);
            }
        return t;
    }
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

QString tickLabel(double v, double step) {
    if (std::abs(v) >= 1e5 || (v != 0 && std::abs(v) < 1e-3))
        return QString::number(v, 'g', 3);
    int decimals = 0;
    if (step > 0 && step < 1)
        decimals = std::min(4, int(std::ceil(-std::log10(step) - 1e-9)));
    if (std::abs(v - std::round(v)) > 1e-9 && decimals == 0)
        decimals = 1;
    return QString::number(v, 'f', decimals);
}

struct PlotWidget::Frame {
    QRectF plot;
    double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
    bool logX = false, logY = false, empty = true;
    double tx(double x) const {
        const double a = logX ? std::log10(x0) : x0, b = logX ? std::log10(x1) : x1;
        const double v = logX ? std::log10(std::max(x, 1e-300)) : x;
        return plot.left() + (v - a) / (b - a) * plot.width();
    }
    double ty(double y) const {
        const double a = logY ? std::log10(y0) : y0, b = logY ? std::log10(y1) : y1;
        const double v = logY ? std::log10(std::max(y, 1e-300)) : y;
        return plot.bottom() - (v - a) / (b - a) * plot.height();
    }
};

PlotWidget::PlotWidget(QWidget* parent) : QWidget(parent) {
    setMouseTracking(true);
    setEmptyText(tr("No data yet"));
}

void PlotWidget::setTitle(const QString& t) {
    title_ = t;
    update();
}
void PlotWidget::setAxisLabels(const QString& x, const QString& y) {
    xLabel_ = x;
    yLabel_ = y;
    update();
}
void PlotWidget::setLogX(bool on) {
    logX_ = on;
    update();
}
void PlotWidget::setLogY(bool on) {
    logY_ = on;
    update();
}
void PlotWidget::setIntegerX(bool on) {
    integerX_ = on;
    update();
}
void PlotWidget::setSeries(std::vector<PlotSeries> s) {
    series_ = std::move(s);
    hoverSeries_ = hoverPoint_ = -1;
    update();
}
void PlotWidget::setMarkers(std::vector<PlotMarker> m) {
    markers_ = std::move(m);
    update();
}
void PlotWidget::setEmptyText(const QString& t) {
    emptyText_ = t;
    update();
}

PlotWidget::Frame PlotWidget::frame(QRectF area, const QFontMetrics& fm) const {
    Frame f;
    f.logX = logX_;
    f.logY = logY_;
    double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
    bool anyBars = false;
    for (const auto& s : series_) {
        anyBars |= s.bars;
        for (const auto& p : s.points) {
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || (logX_ && p.x <= 0) ||
                (logY_ && p.y <= 0))
                continue;
            xmin = std::min(xmin, p.x);
            xmax = std::max(xmax, p.x);
            ymin = std::min(ymin, p.y);
            ymax = std::max(ymax, p.y);
        }
    }
    for (const auto& m : markers_)
        if (std::isfinite(m.x) && (!logX_ || m.x > 0) && std::isfinite(xmin)) {
            xmin = std::min(xmin, m.x);
            xmax = std::max(xmax, m.x);
        }
    f.empty = !std::isfinite(xmin);
    if (f.empty) {
        xmin = ymin = logX_ ? 1 : 0;
        xmax = ymax = 10;
    }
    auto pad = [](double& lo, double& hi, bool log, double frac) {
        if (log) {
            if (hi <= lo * 1.0001) {
                lo /= 2;
                hi *= 2;
            } else {
                const double r = std::pow(hi / lo, frac);
                lo /= r;
                hi *= r;
            }
        } else {
            if (hi - lo < 1e-12) {
                const double d = std::max(std::abs(lo) * 0.1, 1.0);
                lo -= d;
                hi += d;
            } else {
                const double d = (hi - lo) * frac;
                lo -= d;
                hi += d;
            }
        }
    };
    pad(xmin, xmax, logX_, anyBars ? 0.08 : 0.05);
    if (anyBars && !logY_)
        ymin = std::min(0.0, ymin);
    pad(ymin, ymax, logY_, 0.08);
    if (anyBars && !logY_ && ymin < 0 && ymin > -1e-12)
        ymin = 0;
    f.x0 = xmin;
    f.x1 = xmax;
    f.y0 = ymin;
    f.y1 = ymax;
    const double lh = fm.height();
    const double left = area.left() + lh + 6 + fm.horizontalAdvance(QStringLiteral("-00.00")) + 6;
    const double top = area.top() + (title_.isEmpty() ? 8 : lh + 10);
    const double bottom = area.bottom() - 2 * lh - 10;
    f.plot = QRectF(QPointF(left, top), QPointF(area.right() - 12, bottom));
    return f;
}

QPointF PlotWidget::toWidget(double x, double y) const {
    const Frame f = frame(QRectF(rect()), fontMetrics());
    return {f.tx(x), f.ty(y)};
}

void PlotWidget::paintTo(QPainter& p, QRectF area) const {
    p.setRenderHint(QPainter::Antialiasing, true);
    p.fillRect(area, palette().base());
    const QFontMetrics fm = p.fontMetrics();
    const Frame f = frame(area, fm);
    const QColor text = palette().color(QPalette::Text);
    const QColor gridColor = palette().color(QPalette::Mid).lighter(130);
    if (!title_.isEmpty()) {
        p.save();
        QFont bold = p.font();
        bold.setBold(true);
        p.setFont(bold);
        p.setPen(text);
        p.drawText(QRectF(area.left(), area.top() + 4, area.width(), fm.height()),
                   Qt::AlignHCenter | Qt::AlignTop, title_);
        p.restore();
    }
    if (f.plot.width() < 20 || f.plot.height() < 20)
        return;
    // Grid and ticks.
    const auto xt =
        niceTicks(f.x0, f.x1, std::max(2, int(f.plot.width() / 70)), f.logX, integerX_ ? 1.0 : 0.0);
    const auto yt = niceTicks(f.y0, f.y1, std::max(2, int(f.plot.height() / 40)), f.logY);
    const double xs = xt.size() > 1 ? xt[1] - xt[0] : 1, ys = yt.size() > 1 ? yt[1] - yt[0] : 1;
    p.setPen(QPen(gridColor, 1, Qt::DotLine));
    for (double v : xt)
        p.drawLine(QPointF(f.tx(v), f.plot.top()), QPointF(f.tx(v), f.plot.bottom()));
    for (double v : yt)
        p.drawLine(QPointF(f.plot.left(), f.ty(v)), QPointF(f.plot.right(), f.ty(v)));
    p.setPen(text);
    for (double v : xt) {
        const QString s = f.logX ? QString::number(v, 'g', 3) : tickLabel(v, xs);
        p.drawText(QRectF(f.tx(v) - 40, f.plot.bottom() + 3, 80, fm.height()), Qt::AlignHCenter, s);
    }
    for (double v : yt) {
        const QString s = f.logY ? QString::number(v, 'g', 3) : tickLabel(v, ys);
        p.drawText(QRectF(area.left(), f.ty(v) - fm.height() / 2.0, f.plot.left() - area.left() - 5,
                          fm.height()),
                   Qt::AlignRight | Qt::AlignVCenter, s);
    }
    p.setPen(QPen(text, 1));
    p.drawRect(f.plot);
    // Axis labels.
    p.drawText(
        QRectF(f.plot.left(), f.plot.bottom() + fm.height() + 4, f.plot.width(), fm.height()),
        Qt::AlignHCenter, xLabel_);
    p.save();
    p.translate(area.left() + 2, f.plot.center().y());
    p.rotate(-90);
    p.drawText(QRectF(-f.plot.height() / 2, 0, f.plot.height(), fm.height()), Qt::AlignHCenter,
               yLabel_);
    p.restore();
    if (f.empty) {
        p.setPen(palette().color(QPalette::PlaceholderText));
        p.drawText(f.plot, Qt::AlignCenter | Qt::TextWordWrap, emptyText_);
        return;
    }
    p.save();
    p.setClipRect(f.plot.adjusted(-4, -4, 4, 4));
    for (const auto& m : markers_) {
        p.setPen(QPen(m.color, 1.5, Qt::DashLine));
        const double x = f.tx(m.x);
        p.drawLine(QPointF(x, f.plot.top()), QPointF(x, f.plot.bottom()));
        // The label on a light box, left of the line when it would leave the plot.
        const double tw = fm.horizontalAdvance(m.label) + 6;
        const double lx = x + 3 + tw > f.plot.right() ? x - 3 - tw : x + 3;
        QColor bg = palette().color(QPalette::Base);
        bg.setAlpha(210);
        const QRectF box(lx, m.labelAtBottom ? f.plot.bottom() - fm.height() - 2 : f.plot.top() + 2,
                         tw, fm.height());
        p.fillRect(box, bg);
        p.drawText(box, Qt::AlignCenter, m.label);
    }
    for (size_t si = 0; si < series_.size(); ++si) {
        const auto& s = series_[si];
        std::vector<QPointF> pts;
        for (const auto& pt : s.points)
            if (std::isfinite(pt.x) && std::isfinite(pt.y) && (!f.logX || pt.x > 0) &&
                (!f.logY || pt.y > 0))
                pts.push_back({f.tx(pt.x), f.ty(pt.y)});
        if (s.bars) {
            double w = f.plot.width() / std::max<size_t>(8, pts.size() * 2);
            const double base = f.ty(f.logY ? f.y0 : std::max(0.0, f.y0));
            p.setPen(Qt::NoPen);
            p.setBrush(s.color);
            for (const auto& q : pts)
                p.drawRect(QRectF(q.x() - w / 2, q.y(), w, base - q.y()));
            continue;
        }
        if (s.lines && pts.size() > 1) {
            p.setPen(QPen(s.color, 2, s.dashed ? Qt::DashLine : Qt::SolidLine));
            QPainterPath path(pts[0]);
            for (size_t i = 1; i < pts.size(); ++i)
                path.lineTo(pts[i]);
            p.setBrush(Qt::NoBrush);
            p.drawPath(path);
        }
        if (s.markers) {
            p.setPen(QPen(s.color.darker(130), 1));
            p.setBrush(s.color);
            for (const auto& q : pts)
                p.drawEllipse(q, 3.5, 3.5);
        }
    }
    if (hoverSeries_ >= 0 && size_t(hoverSeries_) < series_.size() && hoverPoint_ >= 0 &&
        size_t(hoverPoint_) < series_[size_t(hoverSeries_)].points.size()) {
        const auto& pt = series_[size_t(hoverSeries_)].points[size_t(hoverPoint_)];
        p.setPen(QPen(text, 2));
        p.setBrush(Qt::NoBrush);
        p.drawEllipse(QPointF(f.tx(pt.x), f.ty(pt.y)), 7, 7);
    }
    p.restore();
    // Legend (top-right, inside the plot).
    int named = 0;
    double lw = 0;
    for (const auto& s : series_)
        if (!s.name.isEmpty()) {
            ++named;
            lw = std::max(lw, double(fm.horizontalAdvance(s.name)));
        }
    if (named > 1) {
        QRectF box(f.plot.right() - lw - 34, f.plot.top() + 4, lw + 28, named * fm.height() + 6);
        p.setPen(QPen(gridColor));
        QColor bg = palette().color(QPalette::Base);
        bg.setAlpha(220);
        p.setBrush(bg);
        p.drawRect(box);
        double y = box.top() + 3;
        for (const auto& s : series_) {
            if (s.name.isEmpty())
                continue;
            p.setPen(QPen(s.color, 2, s.dashed ? Qt::DashLine : Qt::SolidLine));
            p.drawLine(QPointF(box.left() + 4, y + fm.height() / 2.0),
                       QPointF(box.left() + 18, y + fm.height() / 2.0));
            p.setPen(text);
            p.drawText(QPointF(box.left() + 22, y + fm.ascent()), s.name);
            y += fm.height();
        }
    }
}

void PlotWidget::paintEvent(QPaintEvent*) {
    QPainter p(this);
    paintTo(p, QRectF(rect()));
}

QString PlotWidget::tipAt(QPoint pos) const {
    const Frame f = frame(QRectF(rect()), fontMetrics());
    double best = 10.0 * 10.0;
    QString tip;
    for (const auto& s : series_)
        for (const auto& pt : s.points) {
            if (!std::isfinite(pt.x) || !std::isfinite(pt.y))
                continue;
            const double dx = f.tx(pt.x) - pos.x(), dy = f.ty(pt.y) - pos.y();
            if (dx * dx + dy * dy <= best) {
                best = dx * dx + dy * dy;
                tip = pt.tip;
            }
        }
    return tip;
}

void PlotWidget::mouseMoveEvent(QMouseEvent* e) {
    const Frame f = frame(QRectF(rect()), fontMetrics());
    double best = 10.0 * 10.0;
    int bs = -1, bp = -1;
    for (size_t si = 0; si < series_.size(); ++si)
        for (size_t pi = 0; pi < series_[si].points.size(); ++pi) {
            const auto& pt = series_[si].points[pi];
            if (!std::isfinite(pt.x) || !std::isfinite(pt.y))
                continue;
            const double dx = f.tx(pt.x) - e->position().x(), dy = f.ty(pt.y) - e->position().y();
            if (dx * dx + dy * dy <= best) {
                best = dx * dx + dy * dy;
                bs = int(si);
                bp = int(pi);
            }
        }
    if (bs != hoverSeries_ || bp != hoverPoint_) {
        hoverSeries_ = bs;
        hoverPoint_ = bp;
        update();
    }
    if (bs >= 0 && !series_[size_t(bs)].points[size_t(bp)].tip.isEmpty())
        QToolTip::showText(e->globalPosition().toPoint(),
                           series_[size_t(bs)].points[size_t(bp)].tip, this);
    else
        QToolTip::hideText();
}

void PlotWidget::leaveEvent(QEvent*) {
    hoverSeries_ = hoverPoint_ = -1;
    update();
}

QImage PlotWidget::renderImage(QSize size) const {
    QImage img(size, QImage::Format_ARGB32_Premultiplied);
    img.fill(palette().color(QPalette::Base));
    QPainter p(&img);
    p.setFont(font());
    paintTo(p, QRectF(0, 0, size.width(), size.height()));
    return img;
}

} // namespace relume::ui
