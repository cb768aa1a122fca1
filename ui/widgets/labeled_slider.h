// A named setting: label, slider and spin box kept in step. The slider moves in `step`
// increments and reports every value while it is dragged (the worker coalesces them).
#pragma once

#include <QWidget>

class QDoubleSpinBox;
class QLabel;
class QSlider;

namespace relume::ui {

class LabeledSlider : public QWidget {
    Q_OBJECT
public:
    LabeledSlider(const QString& label, double min, double max, double step, int decimals,
                  const QString& suffix, QWidget* parent = nullptr);

    double value() const { return value_; }
    // Sets without emitting valueChanged.
    void setValue(double v);
    void setRange(double min, double max);
    void setToolTips(const QString& tip);
    QSlider* slider() const { return slider_; }
    QDoubleSpinBox* spinBox() const { return spin_; }
    QLabel* label() const { return label_; }

signals:
    void valueChanged(double value);

private:
    int toTicks(double v) const;
    double fromTicks(int t) const;
    void setFromUser(double v);
    QLabel* label_;
    QSlider* slider_;
    QDoubleSpinBox* spin_;
    double min_, max_, step_;
    double value_;
};

} // namespace relume::ui
