#include "widgets/coefficient_map.h"

#include "render/light_coverage.h"
#include "util/color_maps.h"

#include <QMouseEvent>
#include <QPainter>
#include <QToolTip>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace relume::ui {

namespace {
constexpr double kLegendBar = 10.0;
const QColor kUncovered(58, 60, 68);
const QColor kBackground(250, 250, 250);
} // namespace

CoefficientMap::CoefficientMap(QWidget* parent) : QWidget(parent) {
    setMouseTracking(true);
    setToolTip(tr("The selected tile's coefficient of one component at every captured light, "
                  "over the light dome seen from above (the zenith in the centre, the horizon on "
                  "the rim, as in the Lights panel). Each point shows the nearest captured light: "
                  "blue negative, white 0, red positive; grey: no captured light near."));
}

void CoefficientMap::setValues(std::vector<Eigen::Vector3d> directions, std::vector<double> values,
                               const QString& title, std::vector<QString> tips) {
    const size_t n = std::min(directions.size(), values.size());
    directions.resize(n);
    values.resize(n);
    dirs_.clear();
    values_.clear();
    tips_.clear();
    // Only the upper hemisphere is drawn (as on the Lights dome).
    for (size_t i = 0; i < n; ++i) {
        if (!directions[i].allFinite() || !(directions[i].norm() > 0))
            continue;
        dirs_.push_back(directions[i].normalized());
        values_.push_back(std::isfinite(values[i]) ? values[i] : 0.0);
        tips_.push_back(i < tips.size() ? tips[i] : QString());
    }
    scale_ = 0;
    for (double v : values_)
        scale_ = std::max(scale_, std::abs(v));
    const LightCoverage coverage(dirs_);
    maxGapCos_ =
        dirs_.size() < 2
            ? -1.0
            : std::cos(std::min(180.0, coverage.maxGapDegrees()) * std::numbers::pi / 180.0);
    title_ = title;
    fill_ = QImage();
    update();
}

void CoefficientMap::clear() {
    setValues({}, {}, QString());
}

void CoefficientMap::setEmptyText(const QString& text) {
    emptyText_ = text;
    update();
}

QRgb CoefficientMap::colorOf(double value) const {
    return signedColor(scale_ > 0 ? float(value / scale_) : 0.0f);
}

CoefficientMap::Disc CoefficientMap::discIn(QRectF area, const QFontMetrics& fm) const {
    Disc d;
    const double top = area.top() + fm.height() + 4;
    const double legendH = kLegendBar + fm.height() + 6;
    const double bottom = area.bottom() - legendH;
    const double side = std::min(area.width(), bottom - top);
    d.radius = std::max(10.0, side / 2.0 - 4);
    d.centre = QPointF(std::round(area.center().x()), std::round((top + bottom) / 2.0));
    const double lw = std::min(area.width() - 16, std::max(120.0, 2 * d.radius));
    d.legend = QRectF(area.center().x() - lw / 2, bottom + 4, lw, kLegendBar);
    return d;
}

QPointF CoefficientMap::pointOf(const Eigen::Vector3d& dir) const {
    const Disc d = discIn(QRectF(rect()), fontMetrics());
    return {d.centre.x() + dir.x() * d.radius, d.centre.y() - dir.y() * d.radius};
}

Eigen::Vector3d CoefficientMap::directionAt(QPointF p) const {
    const Disc d = discIn(QRectF(rect()), fontMetrics());
    double x = (p.x() - d.centre.x()) / d.radius, y = (d.centre.y() - p.y()) / d.radius;
    const double r = std::hypot(x, y);
    if (r > 1.0) {
        x /= r;
        y /= r;
    }
    return Eigen::Vector3d(x, y, std::sqrt(std::max(0.0, 1.0 - x * x - y * y))).normalized();
}

int CoefficientMap::nearest(const Eigen::Vector3d& d) const {
    int best = -1;
    double bestDot = -2;
    for (size_t i = 0; i < dirs_.size(); ++i) {
        const double c = dirs_[i].dot(d);
        if (c > bestDot) {
            bestDot = c;
            best = int(i);
        }
    }
    return best >= 0 && bestDot >= maxGapCos_ ? best : -1;
}

int CoefficientMap::sampleAt(QPointF p) const {
    const Disc d = discIn(QRectF(rect()), fontMetrics());
    if (std::hypot(p.x() - d.centre.x(), p.y() - d.centre.y()) > d.radius)
        return -1;
    return nearest(directionAt(p));
}

QImage CoefficientMap::fillImage(const Disc& disc) const {
    const QRectF key(disc.centre, QSizeF(disc.radius, disc.radius));
    if (!fill_.isNull() && key == fillDisc_)
        return fill_;
    const int x0 = int(std::floor(disc.centre.x() - disc.radius)) - 1;
    const int y0 = int(std::floor(disc.centre.y() - disc.radius)) - 1;
    const int side = int(std::ceil(2 * disc.radius)) + 3;
    QImage img(side, side, QImage::Format_ARGB32_Premultiplied);
    img.fill(Qt::transparent);
    // Many lights on a big disc: one nearest-light search per s x s pixels (at most ~3e7 dot
    // products a fill).
    const double work = double(side) * side * std::max<size_t>(1, dirs_.size());
    const int step = std::max(1, int(std::ceil(std::sqrt(work / 3e7))));
    for (int y = 0; y < side; y += step)
        for (int x = 0; x < side; x += step) {
            const double px = x0 + x + 0.5 * step, py = y0 + y + 0.5 * step;
            const double u = (px - disc.centre.x()) / disc.radius;
            const double v = (disc.centre.y() - py) / disc.radius;
            const double r2 = u * u + v * v;
            if (r2 > 1.0)
                continue;
            const int i = nearest(Eigen::Vector3d(u, v, std::sqrt(1.0 - r2)));
            const QRgb c = i >= 0 ? colorOf(values_[size_t(i)]) : kUncovered.rgb();
            for (int yy = y; yy < std::min(side, y + step); ++yy)
                for (int xx = x; xx < std::min(side, x + step); ++xx)
                    img.setPixel(xx, yy, c);
        }
    fill_ = img;
    fillDisc_ = key;
    return fill_;
}

void CoefficientMap::paintTo(QPainter& p, QRectF area) const {
    p.fillRect(area, kBackground);
    const QFontMetrics fm = p.fontMetrics();
    if (dirs_.empty()) {
        p.setPen(QColor(110, 110, 110));
        p.drawText(area, Qt::AlignCenter | Qt::TextWordWrap, emptyText_);
        return;
    }
    const Disc d = discIn(area, fm);
    const double R = d.radius;
    const QPointF c = d.centre;
    p.setPen(QColor(40, 40, 40));
    p.drawText(QRectF(area.left() + 4, area.top() + 2, area.width() - 8, fm.height()),
               Qt::AlignHCenter | Qt::AlignVCenter,
               fm.elidedText(title_, Qt::ElideRight, int(area.width()) - 8));
    // The disc: the nearest light's value at every point (pixel-exact, no smoothing).
    const int x0 = int(std::floor(c.x() - R)) - 1, y0 = int(std::floor(c.y() - R)) - 1;
    p.drawImage(QPoint(x0, y0), fillImage(d));
    p.setRenderHint(QPainter::Antialiasing);
    p.setBrush(Qt::NoBrush);
    p.setPen(QPen(QColor(120, 120, 120), 1));
    p.drawEllipse(c, R, R);
    // Rings every 30 degrees from the zenith and the axes, faint, as on the Lights dome.
    p.setPen(QPen(QColor(90, 90, 100, 110), 1, Qt::DotLine));
    for (double t : {30.0, 60.0}) {
        const double r = std::sin(t * std::numbers::pi / 180.0) * R;
        p.drawEllipse(c, r, r);
    }
    p.drawLine(QPointF(c.x() - R, c.y()), QPointF(c.x() + R, c.y()));
    p.drawLine(QPointF(c.x(), c.y() - R), QPointF(c.x(), c.y() + R));
    p.setPen(QColor(90, 90, 90));
    p.drawText(QPointF(c.x() + R - fm.horizontalAdvance(QStringLiteral("+x")) - 2, c.y() - 3),
               QStringLiteral("+x"));
    p.drawText(QPointF(c.x() + 3, c.y() - R + fm.ascent()), QStringLiteral("+y"));
    // The captured lights, each in its own value's colour.
    const double dot = dirs_.size() > 400 ? 1.6 : dirs_.size() > 120 ? 2.4 : 3.2;
    p.setPen(QPen(QColor(30, 30, 30, 170), 0.8));
    for (size_t i = 0; i < dirs_.size(); ++i) {
        if (dirs_[i].z() < -1e-6)
            continue;
        p.setBrush(QColor::fromRgb(colorOf(values_[i])));
        p.drawEllipse(QPointF(c.x() + dirs_[i].x() * R, c.y() - dirs_[i].y() * R), dot, dot);
    }
    // The legend: the diverging scale with its ends and 0.
    p.setRenderHint(QPainter::Antialiasing, false);
    const QRectF lr = d.legend;
    p.drawImage(lr, legendImage(true, 256, 1));
    p.setPen(QColor(150, 150, 150));
    p.setBrush(Qt::NoBrush);
    p.drawRect(lr);
    p.setPen(QColor(40, 40, 40));
    const QRectF text(lr.left(), lr.bottom() + 1, lr.width(), fm.height());
    const QString s = QString::number(scale_, 'g', 3);
    p.drawText(text, Qt::AlignLeft | Qt::AlignTop, QStringLiteral("−") + s);
    p.drawText(text, Qt::AlignHCenter | Qt::AlignTop, QStringLiteral("0"));
    p.drawText(text, Qt::AlignRight | Qt::AlignTop, QStringLiteral("+") + s);
}

void CoefficientMap::paintEvent(QPaintEvent*) {
    QPainter p(this);
    paintTo(p, QRectF(rect()));
}

QImage CoefficientMap::renderImage(QSize size) const {
    QImage img(size, QImage::Format_RGB32);
    QPainter p(&img);
    QFont f = font();
    f.setPixelSize(std::max(11, size.height() / 40));
    p.setFont(f);
    const QImage keep = fill_;
    const QRectF keepDisc = fillDisc_;
    paintTo(p, QRectF(QPointF(0, 0), QSizeF(size)));
    p.end();
    fill_ = keep; // the widget's own fill stays cached
    fillDisc_ = keepDisc;
    return img;
}

void CoefficientMap::mouseMoveEvent(QMouseEvent* e) {
    const int i = sampleAt(e->position());
    if (i < 0) {
        QToolTip::hideText();
        return;
    }
    const QString tip = tips_[size_t(i)].isEmpty()
                            ? tr("light #%1: %2").arg(i).arg(values_[size_t(i)], 0, 'g', 4)
                            : tips_[size_t(i)];
    QToolTip::showText(e->globalPosition().toPoint(), tip, this);
}

} // namespace relume::ui
