#include "models/history_model.h"

#include "models/settings_columns.h"
#include "util/format.h"

#include <QFont>

namespace relume::ui {

HistoryModel::HistoryModel(QObject* parent) : QAbstractTableModel(parent) {}

void HistoryModel::add(const HistoryEntry& e) {
    const QString key = settingsKey(e.settings);
    const int previous = latest_;
    for (size_t i = 0; i < entries_.size(); ++i) {
        if (settingsKey(entries_[i].settings) == key) {
            entries_[i] = e;
            latest_ = int(i);
            emit dataChanged(index(int(i), 0), index(int(i), ColumnCount - 1));
            if (previous >= 0 && previous != latest_)
                emit dataChanged(index(previous, 0), index(previous, ColumnCount - 1));
            return;
        }
    }
    const int row = int(entries_.size());
    beginInsertRows({}, row, row);
    entries_.push_back(e);
    latest_ = row;
    endInsertRows();
    if (previous >= 0)
        emit dataChanged(index(previous, 0), index(previous, ColumnCount - 1));
}

void HistoryModel::clear() {
    beginResetModel();
    entries_.clear();
    latest_ = -1;
    endResetModel();
}

int HistoryModel::rowCount(const QModelIndex& parent) const {
    return parent.isValid() ? 0 : int(entries_.size());
}

int HistoryModel::columnCount(const QModelIndex& parent) const {
    return parent.isValid() ? 0 : ColumnCount;
}

QVariant HistoryModel::data(const QModelIndex& index, int role) const {
    if (!index.isValid() || index.row() >= int(entries_.size()))
        return {};
    const auto& e = entries_[size_t(index.row())];
    if (role == Qt::FontRole && index.row() == latest_) {
        QFont f;
        f.setBold(true);
        return f;
    }
    if (role == Qt::ToolTipRole)
        return describeSettings(e.settings, e.block);
    if (role != Qt::DisplayRole && role != Qt::UserRole)
        return {};
    const bool raw = role == Qt::UserRole;
    if (index.column() == ColBlock && !raw)
        return blockText(e.settings, e.block);
    if (index.column() < kSettingsColumns)
        return settingsColumnValue(e.settings, index.column(), raw);
    switch (index.column()) {
    case Psnr:
        return raw ? QVariant(e.psnr) : QVariant(formatDb(e.psnr));
    case Size:
        return raw ? QVariant(qulonglong(e.bytes)) : QVariant(formatBytes(e.bytes));
    case Ratio:
        return raw ? QVariant(e.ratio) : QVariant(formatRatio(e.ratio));
    case Encode:
        return raw ? QVariant(e.encodeSeconds) : QVariant(formatSeconds(e.encodeSeconds));
    case Relight:
        return raw ? QVariant(e.relightSeconds) : QVariant(formatSeconds(e.relightSeconds));
    }
    return {};
}

QVariant HistoryModel::headerData(int section, Qt::Orientation o, int role) const {
    if (role != Qt::DisplayRole)
        return {};
    if (o == Qt::Vertical)
        return section + 1;
    if (section < kSettingsColumns)
        return settingsColumnName(section);
    switch (section) {
    case Psnr:
        return tr("PSNR");
    case Size:
        return tr("Size");
    case Ratio:
        return tr("Ratio");
    case Encode:
        return tr("Encode");
    case Relight:
        return tr("Relight");
    }
    return {};
}

} // namespace relume::ui
