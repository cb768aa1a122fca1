// A splitter that lays its panes side by side when it is wide and stacked when it is tall, and
// turns an inner splitter the other way, so a panel docked in a narrow column or spread over a
// large screen keeps its image big.
#pragma once

#include <QPointer>
#include <QSplitter>

namespace relume::ui {

class AdaptiveSplitter : public QSplitter {
    Q_OBJECT
public:
    explicit AdaptiveSplitter(QWidget* parent = nullptr) : QSplitter(parent) {}
    // Turned perpendicular to this splitter.
    void setInner(QSplitter* inner) { inner_ = inner; }
    // Wide when width > ratio * height.
    void setRatio(double r) { ratio_ = r; }

protected:
    void resizeEvent(QResizeEvent* e) override {
        const Qt::Orientation o = width() > ratio_ * height() ? Qt::Horizontal : Qt::Vertical;
        if (o != orientation()) {
            setOrientation(o);
            if (inner_)
                inner_->setOrientation(o == Qt::Horizontal ? Qt::Vertical : Qt::Horizontal);
            // Give the first pane (the image) the larger share.
            const int total = o == Qt::Horizontal ? width() : height();
            setSizes({total * 3 / 5, total * 2 / 5});
        }
        QSplitter::resizeEvent(e);
    }

private:
    QPointer<QSplitter> inner_;
    double ratio_ = 1.25;
};

} // namespace relume::ui
