// One row per tile (block position) of the current encode: where it is, its k, the rank it kept,
// its bytes, its error and how much of its energy the kept components capture.
#pragma once

#include "session/session_types.h"

#include <QAbstractTableModel>

namespace relume::ui {

class TileModel : public QAbstractTableModel {
    Q_OBJECT
public:
    enum Column { Index, Position, K, Rank, Bytes, Psnr, Captured, Sigma1, ColumnCount };
    static constexpr int SortRole = Qt::UserRole + 1; // the raw number of a cell

    explicit TileModel(QObject* parent = nullptr);
    void setSnapshot(const SnapshotPtr& snapshot);
    const SnapshotPtr& snapshot() const { return snap_; }

    int rowCount(const QModelIndex& parent = {}) const override;
    int columnCount(const QModelIndex& parent = {}) const override;
    QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
    QVariant headerData(int section, Qt::Orientation o, int role) const override;

    // Raw figures (NaN-free; 0 when unknown).
    int tileCount() const;
    double tilePsnr(int tile) const;
    double tileBytes(int tile) const;
    int tileK(int tile) const; // components kept that carry energy
    // The rank map of the model: components kept at this block position, summed over the PCA
    // groups (Y, Cr, Cb when separated), 0..maxRank(); k everywhere when the rank is fixed.
    int tileRank(int tile) const;
    int tileRank(int group, int tile) const;
    int maxRank() const; // the model's components(): k, or 3k when separated
    std::vector<int> rankMap() const;
    double captured(int tile) const; // fraction of the tile's energy kept, 0..1

private:
    SnapshotPtr snap_;
};

} // namespace relume::ui
