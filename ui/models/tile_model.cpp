#include "models/tile_model.h"

#include "util/format.h"

#include "relume/metrics.h"

#include <algorithm>

namespace relume::ui {

TileModel::TileModel(QObject* parent) : QAbstractTableModel(parent) {}

void TileModel::setSnapshot(const SnapshotPtr& snapshot) {
    beginResetModel();
    snap_ = snapshot;
    endResetModel();
}

int TileModel::tileCount() const {
    if (!snap_ || !snap_->model)
        return 0;
    return snap_->model->layout.count();
}

double TileModel::tilePsnr(int t) const {
    if (!snap_ || !snap_->evaluated())
        return 0;
    const auto& mse = snap_->stats().metrics.msePerTile;
    return t >= 0 && size_t(t) < mse.size() ? relume::psnrFromMse(mse[size_t(t)]) : 0.0;
}

double TileModel::tileBytes(int t) const {
    if (!snap_)
        return 0;
    const auto& tiles = snap_->stats().tiles;
    return t >= 0 && size_t(t) < tiles.size() ? tiles[size_t(t)].bytes : 0.0;
}

int TileModel::tileK(int t) const {
    if (!snap_)
        return 0;
    const int k = snap_->settings.k;
    const auto& tiles = snap_->stats().tiles;
    if (t < 0 || size_t(t) >= tiles.size())
        return k;
    const auto& s = tiles[size_t(t)].singular;
    if (s.empty())
        return k;
    const float tiny = s.front() * 1e-6f;
    int n = 0;
    for (int i = 0; i < std::min<int>(k, int(s.size())); ++i)
        n += s[size_t(i)] > tiny ? 1 : 0;
    return n;
}

int TileModel::tileRank(int group, int t) const {
    if (!snap_ || !snap_->model || t < 0 || t >= tileCount() || group < 0 ||
        group >= snap_->model->groups())
        return 0;
    return snap_->model->rankOf(group, t);
}

int TileModel::tileRank(int t) const {
    if (!snap_ || !snap_->model)
        return 0;
    int r = 0;
    for (int g = 0; g < snap_->model->groups(); ++g)
        r += tileRank(g, t);
    return r;
}

int TileModel::maxRank() const {
    return snap_ && snap_->model ? snap_->model->components() : 0;
}

std::vector<int> TileModel::rankMap() const {
    std::vector<int> v(static_cast<size_t>(tileCount()));
    for (int t = 0; t < tileCount(); ++t)
        v[size_t(t)] = tileRank(t);
    return v;
}

double TileModel::captured(int t) const {
    if (!snap_)
        return 0;
    const auto& tiles = snap_->stats().tiles;
    if (t < 0 || size_t(t) >= tiles.size() || tiles[size_t(t)].energy <= 0)
        return 1.0;
    const auto& ts = tiles[size_t(t)];
    return std::clamp(1.0 - ts.discarded / ts.energy, 0.0, 1.0);
}

int TileModel::rowCount(const QModelIndex& parent) const {
    return parent.isValid() ? 0 : tileCount();
}

int TileModel::columnCount(const QModelIndex& parent) const {
    return parent.isValid() ? 0 : ColumnCount;
}

QVariant TileModel::data(const QModelIndex& index, int role) const {
    if (!index.isValid() || index.row() >= tileCount())
        return {};
    const int t = index.row();
    const auto& layout = snap_->model->layout;
    const int x = (t % layout.blocksX) * layout.block, y = (t / layout.blocksX) * layout.block;
    const auto& tiles = snap_->stats().tiles;
    const bool haveTile = size_t(t) < tiles.size();
    if (role == SortRole) {
        switch (index.column()) {
        case Index:
        case Position:
            return t;
        case K:
            return tileK(t);
        case Rank:
            return tileRank(t);
        case Bytes:
            return tileBytes(t);
        case Psnr:
            return tilePsnr(t);
        case Captured:
            return captured(t);
        case Sigma1:
            return haveTile && !tiles[size_t(t)].singular.empty()
                       ? double(tiles[size_t(t)].singular.front())
                       : 0.0;
        }
        return {};
    }
    if (role == Qt::TextAlignmentRole)
        return index.column() == Position ? QVariant()
                                          : QVariant(Qt::AlignRight | Qt::AlignVCenter);
    if (role != Qt::DisplayRole)
        return {};
    switch (index.column()) {
    case Index:
        return t;
    case Position:
        return QStringLiteral("%1, %2").arg(x).arg(y);
    case K:
        return tileK(t);
    case Rank:
        return tileRank(t);
    case Bytes:
        return haveTile ? QString::number(tileBytes(t), 'f', 0) : QStringLiteral("-");
    case Psnr:
        return formatDb(tilePsnr(t));
    case Captured:
        return haveTile ? QStringLiteral("%1 %").arg(captured(t) * 100.0, 0, 'f', 2)
                        : QStringLiteral("-");
    case Sigma1:
        return haveTile && !tiles[size_t(t)].singular.empty()
                   ? QString::number(tiles[size_t(t)].singular.front(), 'g', 4)
                   : QStringLiteral("-");
    }
    return {};
}

QVariant TileModel::headerData(int section, Qt::Orientation o, int role) const {
    if (o != Qt::Horizontal)
        return {};
    if (role == Qt::ToolTipRole) {
        switch (section) {
        case K:
            return tr("Components kept that carry energy");
        case Rank:
            return tr("Components kept in this block (the rank map; summed over Y, Cr, Cb when "
                      "separated)");
        case Bytes:
            return tr("Estimated bytes of this tile (eigenimages and coefficients)");
        case Psnr:
            return tr("PSNR of this tile over all images");
        case Captured:
            return tr("Share of the tile's energy the kept components capture");
        case Sigma1:
            return tr("Largest singular value");
        }
        return {};
    }
    if (role != Qt::DisplayRole)
        return {};
    switch (section) {
    case Index:
        return tr("Tile");
    case Position:
        return tr("x, y");
    case K:
        return tr("k");
    case Rank:
        return tr("Rank");
    case Bytes:
        return tr("Bytes");
    case Psnr:
        return tr("PSNR");
    case Captured:
        return tr("Energy kept");
    case Sigma1:
        return tr("σ₁");
    }
    return {};
}

} // namespace relume::ui
