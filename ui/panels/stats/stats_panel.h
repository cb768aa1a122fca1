// The figures of the current encode (StatsModel) and the encodes tried in this session
// (HistoryModel); activating a history row asks for its settings again. The history shows the
// quality column while an rd row is there and the rate columns while a paper row is.
#pragma once

#include "relume/encoder.h"

#include <QWidget>

class QTableView;

namespace relume::ui {

class HistoryModel;
class StatsModel;

class StatsPanel : public QWidget {
    Q_OBJECT
public:
    StatsPanel(StatsModel* stats, HistoryModel* history, QWidget* parent = nullptr);
    QTableView* historyView() const { return historyView_; }

signals:
    void applySettings(const relume::EncodeSettings& s);

private:
    void showProfileColumns();
    HistoryModel* history_;
    QTableView* stats_;
    QTableView* historyView_;
};

} // namespace relume::ui
