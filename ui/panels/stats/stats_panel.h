// The figures of the current encode (StatsModel) and the encodes tried in this session
// (HistoryModel); activating a history row asks for its settings again.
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

signals:
    void applySettings(const relume::EncodeSettings& s);

private:
    HistoryModel* history_;
    QTableView* stats_;
    QTableView* historyView_;
};

} // namespace relume::ui
