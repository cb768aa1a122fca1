// The live error plots: PSNR against the current profile's knobs through the current settings
// (k and the quality under rd; k, R_B and R_A under paper; background sweeps, refined while the
// user works), and PSNR against encode and relight time for every setting tried in this session.
#pragma once

#include "relume/encoder.h"

#include <QWidget>

#include <utility>
#include <vector>

class QGridLayout;
class QLabel;

namespace relume::ui {

class HistoryModel;
class PlotWidget;
class SweepModel;

class PlotsPanel : public QWidget {
    Q_OBJECT
public:
    PlotsPanel(SweepModel* sweeps, HistoryModel* history, QWidget* parent = nullptr);
    // A bundle has no images: the plots say so instead of promising background encodes.
    void setHasImages(bool hasImages);

    void setCurrentSettings(const relume::EncodeSettings& s);
    void setSweepProgress(int done, int total);
    // (file stem, plot) of every plot the current profile shows, for export.
    std::vector<std::pair<QString, PlotWidget*>> plots() const;
    PlotWidget* plotK() const { return plots_[0]; }
    PlotWidget* plotTime() const { return plots_[3]; }
    PlotWidget* plotQuality() const { return plots_[4]; }

protected:
    void resizeEvent(QResizeEvent*) override;

private:
    void refreshSweeps();
    void refreshTime();
    void relayout();
    SweepModel* sweeps_;
    HistoryModel* history_;
    relume::EncodeSettings current_;
    // The visible plots, in order: k, quality (rd) or R_B, R_A (paper), then time.
    std::vector<int> shown() const;
    PlotWidget* plots_[5]; // k, R_B, R_A, time, quality
    bool rd_ = true;       // the profile the layout shows
    QGridLayout* grid_;
    QLabel* status_;
    int columns_ = 0;
};

} // namespace relume::ui
