// The tiled planes of the current model: the mean image (Y, Cr, Cb) and every eigenimage
// channel, with its energy (for an eigenimage: the sum over tiles of its singular value), its
// share of the channel's eigen-energy and the rate it was coded with.
#pragma once

#include "session/session_types.h"

#include <QAbstractTableModel>

namespace relume::ui {

class PlaneModel : public QAbstractTableModel {
    Q_OBJECT
public:
    enum Column { Name, Channel, Energy, Share, Sigma, Rate, ColumnCount };
    static constexpr int PlaneRole = Qt::UserRole + 1; // index into planes(), in column 0

    explicit PlaneModel(QObject* parent = nullptr);
    void setSnapshot(const SnapshotPtr& snapshot);
    const SnapshotPtr& snapshot() const { return snap_; }
    const PlaneSummary* plane(int row) const;
    // Row of the plane with this component and channel (mean: comp -1), or -1.
    int rowOf(int comp, int channel) const;

    int rowCount(const QModelIndex& parent = {}) const override;
    int columnCount(const QModelIndex& parent = {}) const override;
    QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
    QVariant headerData(int section, Qt::Orientation o, int role) const override;

private:
    SnapshotPtr snap_;
    double channelEnergy_[3] = {0, 0, 0};
};

} // namespace relume::ui
