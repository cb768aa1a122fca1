#include "widgets/light_dome.h"

#include "models/lights_model.h"

#include <QMouseEvent>
#include <QPainter>

#include <algorithm>
#include <cmath>

namespace relume::ui {

LightDome::LightDome(LightsModel* lights, QWidget* parent) : QWidget(parent), lights_(lights) {
    current_ = lights_->rowCount() > 0 ? 0 : -1;
    setMouseTracking(false);
    setToolTip(tr("Light directions seen from above: the zenith in the centre, the horizon on "
                  "the rim. Drag a light to move it; double-click to add one."));
    connect(lights_, &LightsModel::lightsChanged, this, qOverload<>(&QWidget::update));
    connect(lights_, &QAbstractItemModel::modelReset, this,
            [this] { setCurrent(lights_->rowCount() > 0 ? 0 : -1); });
    connect(lights_, &QAbstractItemModel::rowsRemoved, this, [this] {
        if (current_ >= lights_->rowCount())
            setCurrent(lights_->rowCount() - 1);
    });
}

void LightDome::setSamples(std::vector<Eigen::Vector3d> d) {
    samples_ = std::move(d);
    update();
}

void LightDome::setCurrent(int row) {
    row = std::clamp(row, -1, lights_->rowCount() - 1);
    if (row == current_)
        return;
    current_ = row;
    update();
    emit currentChanged(row);
}

QPointF LightDome::centre() const {
    return QPointF(width() / 2.0, height() / 2.0);
}
double LightDome::radius() const {
    return std::max(10.0, std::min(width(), height()) / 2.0 - 12);
}

Eigen::Vector3d LightDome::directionAt(QPointF p) const {
    const QPointF c = centre();
    double x = (p.x() - c.x()) / radius(), y = (c.y() - p.y()) / radius();
    const double r = std::hypot(x, y);
    if (r > 1.0) {
        x /= r;
        y /= r;
    }
    const double z = std::sqrt(std::max(0.0, 1.0 - x * x - y * y));
    return Eigen::Vector3d(x, y, z).normalized();
}

QPointF LightDome::pointOf(const Eigen::Vector3d& dir) const {
    const QPointF c = centre();
    return {c.x() + dir.x() * radius(), c.y() - dir.y() * radius()};
}

int LightDome::lightAt(QPointF p) const {
    const auto& ls = lights_->lights();
    int best = -1;
    double bestD = 12.0;
    for (size_t i = 0; i < ls.size(); ++i) {
        const QPointF q = pointOf(ls[i].dir);
        const double d = std::hypot(q.x() - p.x(), q.y() - p.y());
        if (d <= bestD) {
            bestD = d;
            best = int(i);
        }
    }
    return best;
}

void LightDome::paintEvent(QPaintEvent*) {
    QPainter p(this);
    p.setRenderHint(QPainter::Antialiasing);
    const QPointF c = centre();
    const double R = radius();
    QRadialGradient g(c, R);
    g.setColorAt(0, QColor(70, 74, 84));
    g.setColorAt(1, QColor(36, 38, 44));
    p.setBrush(g);
    p.setPen(QPen(QColor(150, 150, 150), 1));
    p.drawEllipse(c, R, R);
    // Rings every 30 degrees from the zenith, and the axes.
    p.setPen(QPen(QColor(110, 110, 120), 1, Qt::DotLine));
    for (double t : {30.0, 60.0}) {
        const double r = std::sin(t * M_PI / 180.0) * R;
        p.drawEllipse(c, r, r);
    }
    p.drawLine(QPointF(c.x() - R, c.y()), QPointF(c.x() + R, c.y()));
    p.drawLine(QPointF(c.x(), c.y() - R), QPointF(c.x(), c.y() + R));
    p.setPen(QColor(170, 170, 170));
    const QFontMetrics fm = p.fontMetrics();
    p.drawText(QPointF(c.x() + R - fm.horizontalAdvance(QStringLiteral("+x")) - 2, c.y() - 3),
               QStringLiteral("+x"));
    p.drawText(QPointF(c.x() + 3, c.y() - R + fm.ascent()), QStringLiteral("+y"));
    // Captured samples.
    p.setPen(Qt::NoPen);
    p.setBrush(QColor(150, 160, 175, 150));
    const double dot = samples_.size() > 400 ? 1.2 : 2.0;
    for (const auto& d : samples_)
        if (d.z() >= -1e-6)
            p.drawEllipse(pointOf(d), dot, dot);
    // Lights.
    const auto& ls = lights_->lights();
    for (size_t i = 0; i < ls.size(); ++i) {
        const QPointF q = pointOf(ls[i].dir);
        const double r = 6.0 + 2.0 * std::clamp(std::log2(1.0 + ls[i].intensity), 0.0, 3.0);
        p.setBrush(LightsModel::toQColor(ls[i].color));
        p.setPen(QPen(int(i) == current_ ? QColor(255, 210, 0) : QColor(20, 20, 20),
                      int(i) == current_ ? 3 : 1.5));
        p.drawEllipse(q, r, r);
        p.setPen(QColor(20, 20, 20));
        p.drawText(QRectF(q.x() - r, q.y() - r, 2 * r, 2 * r), Qt::AlignCenter,
                   QString::number(i + 1));
    }
}

void LightDome::mousePressEvent(QMouseEvent* e) {
    if (e->button() != Qt::LeftButton)
        return;
    const int hit = lightAt(e->position());
    if (hit >= 0) {
        setCurrent(hit);
    } else if (current_ >= 0) {
        // Clicking elsewhere moves the current light there.
        lights_->setDirection(current_, directionAt(e->position()));
    } else {
        return;
    }
    dragging_ = true;
    emit draggingChanged(true);
}

void LightDome::mouseMoveEvent(QMouseEvent* e) {
    if (dragging_ && current_ >= 0)
        lights_->setDirection(current_, directionAt(e->position()));
}

void LightDome::mouseReleaseEvent(QMouseEvent*) {
    if (dragging_) {
        dragging_ = false;
        emit draggingChanged(false);
    }
}

void LightDome::mouseDoubleClickEvent(QMouseEvent* e) {
    if (lightAt(e->position()) >= 0)
        return;
    relume::Light l;
    l.dir = directionAt(e->position());
    const int row = lights_->addLight(l);
    if (row >= 0)
        setCurrent(row);
}

} // namespace relume::ui
