#include "widgets/labeled_slider.h"

#include <QDoubleSpinBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QSignalBlocker>
#include <QSlider>

#include <algorithm>
#include <cmath>

namespace relume::ui {

LabeledSlider::LabeledSlider(const QString& label, double min, double max, double step,
                             int decimals, const QString& suffix, QWidget* parent)
    : QWidget(parent), min_(min), max_(max), step_(step), value_(min) {
    label_ = new QLabel(label, this);
    slider_ = new QSlider(Qt::Horizontal, this);
    spin_ = new QDoubleSpinBox(this);
    spin_->setDecimals(decimals);
    spin_->setSingleStep(step);
    spin_->setSuffix(suffix);
    spin_->setKeyboardTracking(false);
    spin_->setAlignment(Qt::AlignRight);
    spin_->setMinimumWidth(spin_->fontMetrics().horizontalAdvance(QStringLiteral("00.00 bits")) +
                           30);
    setRange(min, max);
    slider_->setTracking(true);
    slider_->setPageStep(std::max(1, int(std::lround(1.0 / step))));
    label_->setBuddy(spin_);
    auto* row = new QHBoxLayout(this);
    row->setContentsMargins(0, 0, 0, 0);
    row->addWidget(label_);
    row->addWidget(slider_, 1);
    row->addWidget(spin_);
    connect(slider_, &QSlider::valueChanged, this, [this](int t) { setFromUser(fromTicks(t)); });
    connect(spin_, &QDoubleSpinBox::valueChanged, this, [this](double v) { setFromUser(v); });
}

int LabeledSlider::toTicks(double v) const {
    return int(std::lround((v - min_) / step_));
}
double LabeledSlider::fromTicks(int t) const {
    return min_ + t * step_;
}

void LabeledSlider::setRange(double min, double max) {
    min_ = min;
    max_ = std::max(min, max);
    const QSignalBlocker b1(slider_), b2(spin_);
    slider_->setRange(0, toTicks(max_));
    spin_->setRange(min_, max_);
    value_ = std::clamp(value_, min_, max_);
    slider_->setValue(toTicks(value_));
    spin_->setValue(value_);
}

void LabeledSlider::setValue(double v) {
    value_ = std::clamp(v, min_, max_);
    const QSignalBlocker b1(slider_), b2(spin_);
    slider_->setValue(toTicks(value_));
    spin_->setValue(value_);
}

void LabeledSlider::setToolTips(const QString& tip) {
    label_->setToolTip(tip);
    slider_->setToolTip(tip);
    spin_->setToolTip(tip);
}

void LabeledSlider::setFromUser(double v) {
    v = std::clamp(v, min_, max_);
    if (std::abs(v - value_) < step_ * 1e-6)
        return;
    value_ = v;
    {
        const QSignalBlocker b1(slider_), b2(spin_);
        slider_->setValue(toTicks(v));
        spin_->setValue(v);
    }
    emit valueChanged(v);
}

} // namespace relume::ui
