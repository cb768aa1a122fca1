#include "panels/plots/plots_panel.h"

#include "models/history_model.h"
#include "models/sweep_model.h"
#include "session/sweep_planner.h"
#include "util/format.h"
#include "widgets/plot_widget.h"

#include <QGridLayout>
#include <QLabel>
#include <QScrollArea>
#include <QVBoxLayout>

namespace relume::ui {

namespace {
QString pointTip(const relume::EncodeSettings& s, double psnr, uint64_t bytes, double ratio) {
    return QStringLiteral("%1\nPSNR %2 · %3 · %4")
        .arg(describeSettings(s), formatDb(psnr), formatBytes(bytes), formatRatio(ratio));
}
} // namespace

PlotsPanel::PlotsPanel(SweepModel* sweeps, HistoryModel* history, QWidget* parent)
    : QWidget(parent), sweeps_(sweeps), history_(history) {
    const QString titles[5] = {tr("PSNR against k"), tr("PSNR against R_B (eigenimage bits)"),
                               tr("PSNR against R_A (coefficient bits)"),
                               tr("PSNR against run time (settings tried)"),
                               tr("PSNR against quality")};
    const QString xLabels[5] = {tr("k (components kept; the cap under rd)"),
                                tr("R_B (bits per pixel)"), tr("R_A (bits per coefficient)"),
                                tr("seconds (log scale)"), tr("quality (dB)")};
    auto* content = new QWidget(this);
    grid_ = new QGridLayout(content);
    grid_->setContentsMargins(0, 0, 0, 0);
    for (int i = 0; i < 5; ++i) {
        plots_[i] = new PlotWidget(content);
        plots_[i]->setTitle(titles[i]);
        plots_[i]->setAxisLabels(xLabels[i], tr("PSNR (dB)"));
        plots_[i]->setMinimumHeight(200);
        plots_[i]->setEmptyText(i != 3 ? tr("Computed in the background after the first encode")
                                       : tr("Every encode you try adds a point"));
    }
    plots_[3]->setLogX(true);
    plots_[0]->setIntegerX(true);
    auto* scroll = new QScrollArea(this);
    scroll->setWidget(content);
    scroll->setWidgetResizable(true);
    scroll->setFrameShape(QFrame::NoFrame);
    status_ = new QLabel(this);
    auto* top = new QVBoxLayout(this);
    top->setContentsMargins(4, 4, 4, 4);
    top->addWidget(status_);
    top->addWidget(scroll, 1);
    relayout();

    connect(sweeps_, &QAbstractItemModel::rowsInserted, this, &PlotsPanel::refreshSweeps);
    connect(sweeps_, &QAbstractItemModel::dataChanged, this, &PlotsPanel::refreshSweeps);
    connect(sweeps_, &QAbstractItemModel::modelReset, this, &PlotsPanel::refreshSweeps);
    connect(history_, &QAbstractItemModel::rowsInserted, this, &PlotsPanel::refreshTime);
    connect(history_, &QAbstractItemModel::dataChanged, this, &PlotsPanel::refreshTime);
    connect(history_, &QAbstractItemModel::modelReset, this, &PlotsPanel::refreshTime);
}

std::vector<int> PlotsPanel::shown() const {
    if (rd_)
        return {0, 4, 3};
    return {0, 1, 2, 3};
}

std::vector<std::pair<QString, PlotWidget*>> PlotsPanel::plots() const {
    const QString stems[5] = {QStringLiteral("psnr_vs_k"), QStringLiteral("psnr_vs_rate_eigen"),
                              QStringLiteral("psnr_vs_rate_coeff"), QStringLiteral("psnr_vs_time"),
                              QStringLiteral("psnr_vs_quality")};
    std::vector<std::pair<QString, PlotWidget*>> out;
    for (int i : shown())
        out.push_back({stems[i], plots_[i]});
    return out;
}

void PlotsPanel::setHasImages(bool hasImages) {
    for (int i = 0; i < 5; ++i)
        plots_[i]->setEmptyText(
            !hasImages ? tr("A bundle has no source images to encode: open the data set (.lp) "
                            "for the error plots")
            : i != 3   ? tr("Computed in the background after the first encode")
                       : tr("Every encode you try adds a point"));
}

void PlotsPanel::setCurrentSettings(const relume::EncodeSettings& s) {
    current_ = s;
    const bool rd = s.profile == relume::Profile::Rd;
    if (rd != rd_) {
        rd_ = rd;
        columns_ = 0; // lay the profile's plots out again
        relayout();
    }
    refreshSweeps();
}

void PlotsPanel::setSweepProgress(int done, int total) {
    status_->setText(
        done < total
            ? tr("Refining the curves in the background: %1 of %2 points").arg(done).arg(total)
            : tr("Curves complete for the current settings (%1 points)").arg(total));
}

void PlotsPanel::refreshSweeps() {
    const QColor color(31, 119, 180);
    for (const SweepAxis axis : sweepAxes(current_)) {
        const int a = axis == SweepAxis::Quality ? 4 : int(axis);
        PlotSeries s;
        s.name = tr("PSNR");
        s.color = color;
        for (const auto& p : sweeps_->along(axis, current_))
            if (p.psnr > 0)
                s.points.push_back(
                    {p.value, p.psnr, pointTip(p.settings, p.psnr, p.bytes, p.ratio)});
        std::vector<PlotSeries> series;
        if (!s.points.empty())
            series.push_back(std::move(s));
        plots_[a]->setSeries(std::move(series));
        const double v = axisValue(current_, axis);
        plots_[a]->setMarkers({{v, tr("current %1").arg(v, 0, 'g', 3)}});
    }
}

void PlotsPanel::refreshTime() {
    PlotSeries enc{tr("encode time"), QColor(214, 39, 40), {}, false, true, false, false};
    PlotSeries rel{
        tr("relight time (1 frame)"), QColor(44, 160, 44), {}, false, true, false, false};
    for (const auto& e : history_->entries()) {
        if (e.psnr <= 0)
            continue;
        const QString tip =
            pointTip(e.settings, e.psnr, e.bytes, e.ratio) +
            tr("\nencode %1 · relight %2")
                .arg(formatSeconds(e.encodeSeconds), formatSeconds(e.relightSeconds));
        if (e.encodeSeconds > 0)
            enc.points.push_back({e.encodeSeconds, e.psnr, tip});
        if (e.relightSeconds > 0)
            rel.points.push_back({e.relightSeconds, e.psnr, tip});
    }
    std::vector<PlotSeries> series;
    if (!enc.points.empty())
        series.push_back(std::move(enc));
    if (!rel.points.empty())
        series.push_back(std::move(rel));
    plots_[3]->setSeries(std::move(series));
}

void PlotsPanel::relayout() {
    const int cols = width() >= 760 ? 2 : 1;
    if (cols == columns_)
        return;
    columns_ = cols;
    for (auto* p : plots_) {
        grid_->removeWidget(p);
        p->hide();
    }
    const auto order = shown();
    for (size_t n = 0; n < order.size(); ++n) {
        PlotWidget* p = plots_[order[n]];
        grid_->addWidget(p, int(n) / cols, int(n) % cols);
        p->show();
    }
}

void PlotsPanel::resizeEvent(QResizeEvent* e) {
    QWidget::resizeEvent(e);
    relayout();
}

} // namespace relume::ui
