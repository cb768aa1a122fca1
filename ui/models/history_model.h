// The encodes the user tried in this session, one row per setting (trying a setting again
// updates its row): what the error-against-time plot shows.
#pragma once

#include "models/settings_columns.h"

#include "session/session_types.h"

#include <QAbstractTableModel>

#include <vector>

namespace relume::ui {

class HistoryModel : public QAbstractTableModel {
    Q_OBJECT
public:
    enum Column { Psnr = kSettingsColumns, Size, Ratio, Encode, Relight, ColumnCount };

    explicit HistoryModel(QObject* parent = nullptr);
    void add(const HistoryEntry& entry);
    void clear();
    const std::vector<HistoryEntry>& entries() const { return entries_; }
    int latestRow() const { return latest_; }

    int rowCount(const QModelIndex& parent = {}) const override;
    int columnCount(const QModelIndex& parent = {}) const override;
    QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
    QVariant headerData(int section, Qt::Orientation o, int role) const override;

private:
    std::vector<HistoryEntry> entries_;
    int latest_ = -1;
};

} // namespace relume::ui
