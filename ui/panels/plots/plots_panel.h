// The live error plots: PSNR against k, R_B and R_A through the current settings (background
// sweeps, refined while the user works), and PSNR against encode and relight time for every
// setting tried in this session.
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

    void setCurrentSettings(const relume::EncodeSettings& s);
    void setSweepProgress(int done, int total);
    // (file stem, plot) of every plot, for export.
    std::vector<std::pair<QString, PlotWidget*>> plots() const;
    PlotWidget* plotK() const { return plots_[0]; }
    PlotWidget* plotTime() const { return plots_[3]; }

protected:
    void resizeEvent(QResizeEvent*) override;

private:
    void refreshSweeps();
    void refreshTime();
    void relayout();
    SweepModel* sweeps_;
    HistoryModel* history_;
    relume::EncodeSettings current_;
    PlotWidget* plots_[4];
    QGridLayout* grid_;
    QLabel* status_;
    int columns_ = 0;
};

} // namespace relume::ui
