// A splitter that lays its panes side by side when it is wide and stacked when it is tall, and
// turns an inner splitter the other way, so a panel docked in a narrow column or spread over a
// large screen keeps its image big.
#pragma once

#include <QPointer>
#include <QResizeEvent>
#include <QSplitter>

#include <algorithm>

namespace relume::ui {

class AdaptiveSplitter : public QSplitter {
    Q_OBJECT
public:
    explicit AdaptiveSplitter(QWidget* parent = nullptr) : QSplitter(parent) {}
    // Turned perpendicular to this splitter.
    void setInner(QSplitter* inner) { inner_ = inner; }
    // Wide when width > ratio * height.
    void setRatio(double r) { ratio_ = r; }
    // Stacked, the inner splitter lays its panes side by side only from this width on (below
    // it they are stacked too, so that neither is squeezed).
    // `firstPane`: the width the inner splitter's first pane gets when they go side by side.
    void setInnerMinWidth(int w, int firstPane = 0) {
        innerMinWidth_ = w;
        innerFirst_ = firstPane;
        applyInner(width(), true);
    }

protected:
    void resizeEvent(QResizeEvent* e) override {
        const Qt::Orientation o = width() > ratio_ * height() ? Qt::Horizontal : Qt::Vertical;
        if (o != orientation()) {
            setOrientation(o);
            // Give the first pane (the image) the larger share.
            const int total = o == Qt::Horizontal ? width() : height();
            setSizes({total * 3 / 5, total * 2 / 5});
        }
        applyInner(e->size().width(), false);
        QSplitter::resizeEvent(e);
    }

private:
    void applyInner(int width, bool resize) {
        if (!inner_)
            return;
        const Qt::Orientation in = orientation() == Qt::Horizontal ? Qt::Vertical
                                   : width >= innerMinWidth_       ? Qt::Horizontal
                                                                   : Qt::Vertical;
        const bool turned = in != inner_->orientation();
        if (turned)
            inner_->setOrientation(in);
        if ((turned || resize) && in == Qt::Horizontal && innerFirst_ > 0)
            inner_->setSizes({innerFirst_, std::max(1, width - innerFirst_)});
    }

    QPointer<QSplitter> inner_;
    double ratio_ = 1.25;
    int innerMinWidth_ = 0, innerFirst_ = 0;
};

} // namespace relume::ui
