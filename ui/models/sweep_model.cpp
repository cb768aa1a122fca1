#include "models/sweep_model.h"

#include "models/settings_columns.h"
#include "session/sweep_planner.h"
#include "util/format.h"

#include <algorithm>
#include <cmath>

namespace relume::ui {

SweepModel::SweepModel(QObject* parent) : QAbstractTableModel(parent) {}

void SweepModel::addPoint(const SweepPoint& p) {
    const QString key = settingsKey(p.settings);
    auto it = rowOfKey_.find(key);
    if (it != rowOfKey_.end()) {
        points_[size_t(*it)] = p;
        emit dataChanged(index(*it, 0), index(*it, ColumnCount - 1));
        return;
    }
    const int row = int(points_.size());
    beginInsertRows({}, row, row);
    points_.push_back(p);
    rowOfKey_.insert(key, row);
    endInsertRows();
}

void SweepModel::clear() {
    beginResetModel();
    points_.clear();
    rowOfKey_.clear();
    endResetModel();
}

bool SweepModel::contains(const relume::EncodeSettings& s) const {
    return rowOfKey_.contains(settingsKey(s));
}

std::vector<SweepPoint> SweepModel::along(SweepAxis axis,
                                          const relume::EncodeSettings& current) const {
    std::vector<SweepPoint> out;
    for (const auto& p : points_) {
        // Same settings as `current` once the axis value is taken from the point.
        const auto expect = withAxisValue(current, axis, axisValue(p.settings, axis));
        if (settingsKey(expect) == settingsKey(p.settings)) {
            SweepPoint q = p;
            q.axis = axis;
            q.value = axisValue(p.settings, axis);
            out.push_back(q);
        }
    }
    std::sort(out.begin(), out.end(),
              [](const SweepPoint& a, const SweepPoint& b) { return a.value < b.value; });
    return out;
}

int SweepModel::rowCount(const QModelIndex& parent) const {
    return parent.isValid() ? 0 : int(points_.size());
}

int SweepModel::columnCount(const QModelIndex& parent) const {
    return parent.isValid() ? 0 : ColumnCount;
}

QVariant SweepModel::data(const QModelIndex& index, int role) const {
    if (!index.isValid() || index.row() >= int(points_.size()))
        return {};
    if (role != Qt::DisplayRole && role != Qt::UserRole)
        return {};
    const bool raw = role == Qt::UserRole;
    const auto& p = points_[size_t(index.row())];
    if (index.column() < kSettingsColumns)
        return settingsColumnValue(p.settings, index.column(), raw);
    switch (index.column()) {
    case Psnr:
        return raw ? QVariant(p.psnr) : QVariant(formatDb(p.psnr));
    case Size:
        return raw ? QVariant(qulonglong(p.bytes)) : QVariant(formatBytes(p.bytes));
    case Ratio:
        return raw ? QVariant(p.ratio) : QVariant(formatRatio(p.ratio));
    case Time:
        return raw ? QVariant(p.encodeSeconds) : QVariant(formatSeconds(p.encodeSeconds));
    }
    return {};
}

QVariant SweepModel::headerData(int section, Qt::Orientation o, int role) const {
    if (o != Qt::Horizontal || role != Qt::DisplayRole)
        return {};
    if (section < kSettingsColumns)
        return settingsColumnName(section);
    switch (section) {
    case Psnr:
        return tr("PSNR");
    case Size:
        return tr("Size");
    case Ratio:
        return tr("Ratio");
    case Time:
        return tr("Encode");
    }
    return {};
}

} // namespace relume::ui
