// The bit-rate controls (k, R_B, R_A, mean bits, block size, colour mode) and the figures that
// must always be in sight: bundle size, compression ratio and PSNR of the latest encode.
#pragma once

#include "session/session_types.h"

#include "relume/encoder.h"

#include <QWidget>

class QComboBox;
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

signals:
    void settingsChanged(const relume::EncodeSettings& s);

private:
    void emitChanged();
    LabeledSlider *k_, *rateEigen_, *rateCoeff_, *rateMean_;
    QComboBox *block_, *color_;
    QPushButton* reset_;
    QLabel *size_, *ratio_, *psnr_, *state_, *readOnly_;
    relume::EncodeSettings base_; // solver options etc. that have no control here
};

} // namespace relume::ui
