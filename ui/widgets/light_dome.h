// The light-direction widget: the upper hemisphere seen from above (x right, y up, the zenith in
// the centre, the horizon on the rim), the captured sample directions as dots, and the preview's
// lights as coloured discs that can be dragged. Double-click adds a light there.
#pragma once

#include <Eigen/Core>
#include <QWidget>

#include <vector>

namespace relume::ui {

class LightsModel;

class LightDome : public QWidget {
    Q_OBJECT
public:
    explicit LightDome(LightsModel* lights, QWidget* parent = nullptr);

    void setSamples(std::vector<Eigen::Vector3d> directions);
    int current() const { return current_; }
    void setCurrent(int row);
    // Direction under a widget point (clamped to the rim), and the point of a direction.
    Eigen::Vector3d directionAt(QPointF p) const;
    QPointF pointOf(const Eigen::Vector3d& dir) const;

    QSize sizeHint() const override { return {220, 220}; }
    QSize minimumSizeHint() const override { return {120, 120}; }

signals:
    void currentChanged(int row);
    void draggingChanged(bool dragging);

protected:
    void paintEvent(QPaintEvent*) override;
    void mousePressEvent(QMouseEvent*) override;
    void mouseMoveEvent(QMouseEvent*) override;
    void mouseReleaseEvent(QMouseEvent*) override;
    void mouseDoubleClickEvent(QMouseEvent*) override;

private:
    QPointF centre() const;
    double radius() const;
    int lightAt(QPointF p) const;
    LightsModel* lights_;
    std::vector<Eigen::Vector3d> samples_;
    int current_ = -1;
    bool dragging_ = false;
};

} // namespace relume::ui
