// The encode controls and the figures that must always be in sight: bundle size, compression
// ratio and PSNR of the latest encode. The profile picks the knobs: Rd (the default) has one
// quality slider, k as a cap and an optional coded domain; Paper (the method as published) has
// the R_B, R_A and mean sliders, k and the rate split. Block size, colour (paper only) and rank
// mode are shared. The mode selector picks Manual (the sliders), Target PSNR or Target size: in
// a target mode rate control chooses the quality (rd) or the three rates (paper), and the
// (disabled) sliders show its choice.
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
    // The bytes of the input image files (0: none): the second ratio.
    void setInputFileBytes(uint64_t bytes);
    QLabel* fileRatioLabel() const { return fileRatio_; }
    void clearFigures();

    LabeledSlider* kSlider() const { return k_; }
    LabeledSlider* qualitySlider() const { return quality_; }
    QComboBox* profileBox() const { return profile_; }
    QComboBox* blockBox() const { return block_; }
    QComboBox* domainBox() const { return domain_; }
    QComboBox* colorBox() const { return color_; }
    QPushButton* resetButton() const { return reset_; }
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
    relume::Profile profile() const;
    // A profile brings its usual k and rank (paper: k 9, fixed, as relume-cli does), shown
    // without emitting.
    void showProfileDefaults(relume::Profile p);
    LabeledSlider *k_, *quality_, *rateEigen_, *rateCoeff_, *rateMean_;
    QComboBox *profile_, *block_, *color_, *domain_, *rank_, *split_, *mode_, *sizeUnit_;
    QDoubleSpinBox *targetPsnr_, *targetSize_;
    QWidget *psnrRow_, *sizeRow_, *blockRow_, *rankRow_;
    QFormLayout *modeForm_, *form_;
    QPushButton* reset_;
    QLabel *size_, *ratio_, *psnr_, *state_, *readOnly_, *rateControl_, *fileRatio_;
    uint64_t fileBytes_ = 0;
    bool editable_ = true;
    double targetBytes_ = 64e3;
    relume::EncodeSettings base_; // solver options etc. that have no control here
};

} // namespace relume::ui
