// The bit-rate controls (k, R_B, R_A, mean bits, block size, colour mode, rank mode) and the
// figures that must always be in sight: bundle size, compression ratio and PSNR of the latest
// encode. The mode selector picks Manual (the sliders), Target PSNR or Target size: in a target
// mode rate control chooses R_B, R_A and the mean rate, and the (disabled) sliders show its
// choice.
#pragma once

#include "session/session_types.h"

#include "relume/encoder.h"

#include <QWidget>

class QComboBox;
class QDoubleSpinBox;
class QFormLayout;
class QLabel;
class QPushButton;

namespace relume::ui {

class LabeledSlider;

class SettingsPanel : public QWidget {
    Q_OBJECT
public:
    explicit SettingsPanel(QWidget* parent = nullptr);

    relume::EncodeSettings settings() const;
    // Shows these settings without emitting settingsChanged.
    void setSettings(const relume::EncodeSettings& s);
    RateGoal rateGoal() const;
    // Shows this goal without emitting settingsChanged.
    void setRateGoal(const RateGoal& goal);
    void setMaxK(int maxK);
    // No source images (a bundle): the controls show the bundle's settings, read-only.
    void setEditable(bool editable, const QString& why = {});
    void setEncoding(bool encoding);
    void showSnapshot(const SnapshotPtr& snap);
    void clearFigures();

    LabeledSlider* kSlider() const { return k_; }
    LabeledSlider* rateEigenSlider() const { return rateEigen_; }
    LabeledSlider* rateCoeffSlider() const { return rateCoeff_; }
    LabeledSlider* rateMeanSlider() const { return rateMean_; }
    QLabel* psnrLabel() const { return psnr_; }
    QLabel* sizeLabel() const { return size_; }
    QLabel* ratioLabel() const { return ratio_; }
    QLabel* rateControlLabel() const { return rateControl_; }
    QComboBox* modeBox() const { return mode_; }
    QComboBox* rankBox() const { return rank_; }
    QComboBox* splitBox() const { return split_; }
    QDoubleSpinBox* targetPsnrBox() const { return targetPsnr_; }
    QDoubleSpinBox* targetSizeBox() const { return targetSize_; }
    QComboBox* sizeUnitBox() const { return sizeUnit_; }

signals:
    // Any change of the settings or of the rate goal (read rateGoal() for the latter).
    void settingsChanged(const relume::EncodeSettings& s);

private:
    void emitChanged();
    void updateEnabled();
    void showTargetSize(int unit); // targetBytes_ in the spin box, in KB (0) or MB (1)
    LabeledSlider *k_, *rateEigen_, *rateCoeff_, *rateMean_;
    QComboBox *block_, *color_, *rank_, *split_, *mode_, *sizeUnit_;
    QDoubleSpinBox *targetPsnr_, *targetSize_;
    QWidget *psnrRow_, *sizeRow_;
    QFormLayout* modeForm_;
    QPushButton* reset_;
    QLabel *size_, *ratio_, *psnr_, *state_, *readOnly_, *rateControl_;
    bool editable_ = true;
    double targetBytes_ = 64e3;
    relume::EncodeSettings base_; // solver options etc. that have no control here
};

} // namespace relume::ui
