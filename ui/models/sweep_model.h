// Every encode whose PSNR is known in this session (background sweeps and the user's own),
// keyed by its settings. The error plots read curves out of it: along one axis, the points
// whose other settings equal the current ones.
#pragma once

#include "models/settings_columns.h"

#include "session/session_types.h"

#include <QAbstractTableModel>
#include <QHash>

#include <vector>

namespace relume::ui {

class SweepModel : public QAbstractTableModel {
    Q_OBJECT
public:
    enum Column {
        Psnr = kSettingsColumns,
        Size,
        Ratio,
        Time,
        ColumnCount
    }; // after the settings columns

    explicit SweepModel(QObject* parent = nullptr);
    void addPoint(const SweepPoint& point); // replaces a point with the same settings
    void clear();
    bool contains(const relume::EncodeSettings& s) const;
    const SweepPoint& point(int row) const { return points_[size_t(row)]; }

    // Points along `axis` through `current`, ascending in the axis value.
    std::vector<SweepPoint> along(SweepAxis axis, const relume::EncodeSettings& current) const;

    int rowCount(const QModelIndex& parent = {}) const override;
    int columnCount(const QModelIndex& parent = {}) const override;
    QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
    QVariant headerData(int section, Qt::Orientation o, int role) const override;

private:
    std::vector<SweepPoint> points_;
    QHash<QString, int> rowOfKey_;
};

} // namespace relume::ui
