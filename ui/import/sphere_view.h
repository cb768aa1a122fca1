// The sphere-light import's image view: an image (a whole frame, downscaled, or a crop around the
// sphere) drawn to fit, with the sphere's circle over it and markers (the highlights found, a
// point the user set). In CircleEdit mode the circle is dragged (inside: move; near the rim:
// resize) and the wheel resizes it; in PointPick mode a click inside the circle emits the point.
//
// Every coordinate in the interface is a full-resolution image coordinate: x right, y down, the
// centre of the top-left pixel at (0, 0), as relume/sphere_lights.h takes them.
#pragma once

#include "relume/sphere_lights.h"

#include <QColor>
#include <QImage>
#include <QString>
#include <QWidget>

#include <vector>

namespace relume::ui {

class SphereView : public QWidget {
    Q_OBJECT
public:
    enum class Mode { CircleEdit, PointPick };
    struct Marker {
        double x = 0, y = 0; // full-resolution pixels
        QColor color;
        bool cross = true; // a cross; false: a ring
    };

    explicit SphereView(Mode mode, QWidget* parent = nullptr);

    // `image` shows the full-resolution region starting at `origin` (its top-left pixel's left
    // and top edge), each of its pixels covering `scale` full-resolution pixels a side.
    void setImage(const QImage& image, QPointF origin = {}, double scale = 1.0);
    void setCircle(const relume::SphereCircle& circle);
    const relume::SphereCircle& circle() const { return circle_; }
    void setMarkers(std::vector<Marker> markers);
    void setPlaceholder(const QString& text);
    // Bounds for the circle (the full image's size); the circle is kept inside.
    void setFrameSize(QSize size) { frame_ = size; }

    // Full-resolution coordinates of a widget point and back.
    QPointF toImage(QPointF widget) const;
    QPointF toWidget(QPointF image) const;
    double pixelsPerImagePixel() const; // widget pixels per full-resolution pixel

    QSize sizeHint() const override { return {420, 360}; }
    QSize minimumSizeHint() const override { return {160, 140}; }

signals:
    void circleEdited(const relume::SphereCircle& circle); // CircleEdit: while dragging too
    void pointPicked(double x, double y);                  // PointPick: inside the circle

protected:
    void paintEvent(QPaintEvent*) override;
    void mousePressEvent(QMouseEvent*) override;
    void mouseMoveEvent(QMouseEvent*) override;
    void mouseReleaseEvent(QMouseEvent*) override;
    void wheelEvent(QWheelEvent*) override;

private:
    enum class Drag { None, Move, Resize };
    QRectF imageRect() const; // where the image is drawn, widget pixels
    void clampCircle(relume::SphereCircle& c) const;
    Mode mode_;
    QImage image_;
    QPointF origin_;
    double scale_ = 1.0;
    QSize frame_;
    relume::SphereCircle circle_;
    std::vector<Marker> markers_;
    QString placeholder_;
    Drag drag_ = Drag::None;
    QPointF dragStart_;                  // full-resolution
    relume::SphereCircle circleAtStart_; // the circle when the drag began
};

} // namespace relume::ui
