// An image with zoom (wheel, around the cursor) and pan (drag), an optional overlay (a heat map
// stretched over the image), a tile grid and a highlighted rectangle. Two views can be linked so
// that they zoom and pan together (the before/after comparison).
#pragma once

#include <QImage>
#include <QPointer>
#include <QWidget>

namespace relume::ui {

class ImageView : public QWidget {
    Q_OBJECT
public:
    explicit ImageView(QWidget* parent = nullptr);

    // Keeps zoom and pan when the new image has the size of the old one.
    void setImage(const QImage& image);
    const QImage& image() const { return image_; }
    // The overlay is stretched over `covered` image pixels from the top-left (default: the
    // whole image), e.g. one overlay pixel per tile over the padded tile grid.
    void setOverlay(const QImage& overlay, double opacity = 0.6, QSize covered = {});
    void setGrid(int cellPixels); // 0: none
    // Whether the grid is drawn (kept when the cell size changes; the View menu's Tile Grid).
    void setGridShown(bool shown);
    bool gridShown() const { return gridShown_; }
    void setHighlight(const QRect& imageRect);
    void setPlaceholder(const QString& text);
    void setCaption(const QString& text); // drawn in the top-left corner

    double zoom() const { return zoom_; }
    void setView(double zoom, QPointF center); // center in image pixels
    void zoomBy(double factor);
    void fitToWindow();
    void linkTo(ImageView* other); // both ways
    // The image pixels the view shows now (its whole widget, mapped; may reach past the image).
    QRectF visibleImageRect() const;
    // Shows `imageRect` whole, centred, as large as the widget allows, and keeps showing it when
    // the widget is resized, until the user zooms or pans here (the views follow the preview).
    void showImageRect(const QRectF& imageRect);
    bool following() const { return !followRect_.isNull(); }
    QPointF widgetToImage(QPointF p) const;
    QPointF imageToWidget(QPointF p) const;

    QSize sizeHint() const override { return {320, 320}; }
    QSize minimumSizeHint() const override { return {120, 120}; }

signals:
    void clicked(QPoint pixel);
    void hovered(QPoint pixel); // (-1, -1) outside the image
    void viewChanged(double zoom, QPointF center);

protected:
    void paintEvent(QPaintEvent*) override;
    void wheelEvent(QWheelEvent*) override;
    void mousePressEvent(QMouseEvent*) override;
    void mouseMoveEvent(QMouseEvent*) override;
    void mouseReleaseEvent(QMouseEvent*) override;
    void mouseDoubleClickEvent(QMouseEvent*) override;
    void resizeEvent(QResizeEvent*) override;
    void leaveEvent(QEvent*) override;

private:
    void applyView(double zoom, QPointF center, bool propagate);
    void stopFollowing(); // the user took over this view (and its linked one)
    QImage image_, overlay_;
    double overlayOpacity_ = 0.6;
    QSize overlayCovered_;
    int grid_ = 0;
    bool gridShown_ = true;
    QRect highlight_;
    QString placeholder_, caption_;
    double zoom_ = 1.0;
    QPointF center_;
    bool fitted_ = true;
    QRectF followRect_;
    QPoint pressPos_, lastPos_;
    bool dragging_ = false;
    QPointer<ImageView> linked_;
};

} // namespace relume::ui
