// One value per captured light, drawn over the light dome as a map: the upper hemisphere seen
// from above with the projection of the Lights dome (x right, y up, the zenith in the centre, the
// horizon on the rim), every point of the disc coloured by the value of the captured light
// nearest to it (within the captured coverage: twice the lights' spacing), the captured
// directions as dots, and a legend of the diverging scale (blue negative, white 0, red positive,
// symmetric about 0) under the disc. The Tiles panel shows a tile's coefficient of one component
// at every light this way: scattered lights read as a map, not as noise along a sample index.
#pragma once

#include <Eigen/Core>
#include <QImage>
#include <QString>
#include <QWidget>

#include <vector>

namespace relume::ui {

class CoefficientMap : public QWidget {
    Q_OBJECT
public:
    explicit CoefficientMap(QWidget* parent = nullptr);

    // values[i] belongs to directions[i]; tips[i] (optional) is its hover text.
    void setValues(std::vector<Eigen::Vector3d> directions, std::vector<double> values,
                   const QString& title, std::vector<QString> tips = {});
    void clear();
    void setEmptyText(const QString& text);

    const std::vector<double>& values() const { return values_; }
    const std::vector<Eigen::Vector3d>& directions() const { return dirs_; }
    const QString& title() const { return title_; }
    // The colour scale: ±scale() (the largest |value|).
    double scale() const { return scale_; }
    QRgb colorOf(double value) const;
    // Where a direction is drawn in the widget, and the direction under a widget point (the
    // Lights dome's projection, on this widget's disc).
    QPointF pointOf(const Eigen::Vector3d& dir) const;
    Eigen::Vector3d directionAt(QPointF p) const;
    // The captured light nearest to a widget point on the disc (-1: off the disc, or farther
    // than the coverage from every light).
    int sampleAt(QPointF p) const;
    QImage renderImage(QSize size) const;

    QSize sizeHint() const override { return {260, 280}; }
    QSize minimumSizeHint() const override { return {150, 170}; }

protected:
    void paintEvent(QPaintEvent*) override;
    void mouseMoveEvent(QMouseEvent*) override;

private:
    struct Disc {
        QPointF centre;
        double radius = 0;
        QRectF legend;
    };
    Disc discIn(QRectF area, const QFontMetrics& fm) const;
    int nearest(const Eigen::Vector3d& d) const;
    QImage fillImage(const Disc& disc) const;
    void paintTo(QPainter& p, QRectF area) const;

    std::vector<Eigen::Vector3d> dirs_;
    std::vector<double> values_;
    std::vector<QString> tips_;
    QString title_, emptyText_;
    double scale_ = 0;
    double maxGapCos_ = -1; // cos of the coverage: farther from every light is not filled
    mutable QImage fill_;   // the disc's fill for the last disc drawn
    mutable QRectF fillDisc_;
};

} // namespace relume::ui
