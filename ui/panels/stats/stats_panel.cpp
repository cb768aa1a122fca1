#include "panels/stats/stats_panel.h"

#include "models/history_model.h"
#include "models/stats_model.h"

#include <QHeaderView>
#include <QLabel>
#include <QSplitter>
#include <QTableView>
#include <QVBoxLayout>

namespace relume::ui {

StatsPanel::StatsPanel(StatsModel* stats, HistoryModel* history, QWidget* parent)
    : QWidget(parent), history_(history) {
    stats_ = new QTableView(this);
    stats_->setModel(stats);
    stats_->verticalHeader()->hide();
    stats_->verticalHeader()->setDefaultSectionSize(stats_->fontMetrics().height() + 4);
    stats_->horizontalHeader()->setSectionResizeMode(0, QHeaderView::ResizeToContents);
    stats_->horizontalHeader()->setStretchLastSection(true);
    stats_->setSelectionMode(QAbstractItemView::SingleSelection);
    stats_->setWordWrap(false);
    historyView_ = new QTableView(this);
    historyView_->setModel(history);
    historyView_->setSelectionBehavior(QAbstractItemView::SelectRows);
    historyView_->verticalHeader()->setDefaultSectionSize(historyView_->fontMetrics().height() + 4);
    historyView_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
    historyView_->setToolTip(tr("Double-click a row to encode with its settings again"));
    auto* historyBox = new QWidget(this);
    auto* hl = new QVBoxLayout(historyBox);
    hl->setContentsMargins(0, 0, 0, 0);
    hl->addWidget(new QLabel(tr("Settings tried in this session (double-click to apply)"), this));
    hl->addWidget(historyView_);
    auto* split = new QSplitter(Qt::Vertical, this);
    split->addWidget(stats_);
    split->addWidget(historyBox);
    split->setStretchFactor(0, 3);
    split->setStretchFactor(1, 2);
    auto* top = new QVBoxLayout(this);
    top->setContentsMargins(4, 4, 4, 4);
    top->addWidget(split);
    connect(historyView_, &QTableView::doubleClicked, this, [this](const QModelIndex& i) {
        if (i.isValid() && size_t(i.row()) < history_->entries().size())
            emit applySettings(history_->entries()[size_t(i.row())].settings);
    });
    connect(history, &QAbstractItemModel::rowsInserted, historyView_, [this] {
        showProfileColumns();
        historyView_->scrollToBottom();
    });
    connect(history, &QAbstractItemModel::modelReset, this, &StatsPanel::showProfileColumns);
    connect(history, &QAbstractItemModel::dataChanged, this, &StatsPanel::showProfileColumns);
    showProfileColumns();
}

void StatsPanel::showProfileColumns() {
    // The quality column when a row is rd, the rate columns when one is paper.
    bool rd = false, paper = false;
    for (const auto& e : history_->entries())
        (e.settings.profile == relume::Profile::Rd ? rd : paper) = true;
    if (!rd && !paper)
        rd = paper = true; // empty: every heading
    historyView_->setColumnHidden(ColQuality, !rd);
    for (int c : {int(ColRateEigen), int(ColRateCoeff), int(ColRateMean)})
        historyView_->setColumnHidden(c, !paper);
}

} // namespace relume::ui
