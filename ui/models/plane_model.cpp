#include "models/plane_model.h"

#include "util/format.h"

namespace relume::ui {

PlaneModel::PlaneModel(QObject* parent) : QAbstractTableModel(parent) {}

void PlaneModel::setSnapshot(const SnapshotPtr& snapshot) {
    beginResetModel();
    snap_ = snapshot;
    channelEnergy_[0] = channelEnergy_[1] = channelEnergy_[2] = 0;
    if (snap_)
        for (const auto& p : snap_->planes())
            if (!p.mean)
                channelEnergy_[p.channel] += p.energy;
    endResetModel();
}

const PlaneSummary* PlaneModel::plane(int row) const {
    if (!snap_ || row < 0 || size_t(row) >= snap_->planes().size())
        return nullptr;
    return &snap_->planes()[size_t(row)];
}

int PlaneModel::rowOf(int comp, int channel) const {
    if (!snap_)
        return -1;
    for (size_t i = 0; i < snap_->planes().size(); ++i) {
        const auto& p = snap_->planes()[i];
        if (p.channel == channel && (comp < 0 ? p.mean : (!p.mean && p.comp == comp)))
            return int(i);
    }
    return -1;
}

int PlaneModel::rowCount(const QModelIndex& parent) const {
    return parent.isValid() || !snap_ ? 0 : int(snap_->planes().size());
}

int PlaneModel::columnCount(const QModelIndex& parent) const {
    return parent.isValid() ? 0 : ColumnCount;
}

QVariant PlaneModel::data(const QModelIndex& index, int role) const {
    const PlaneSummary* p = index.isValid() ? plane(index.row()) : nullptr;
    if (!p)
        return {};
    if (role == PlaneRole)
        return index.row();
    if (role == Qt::TextAlignmentRole)
        return index.column() >= Energy ? QVariant(Qt::AlignRight | Qt::AlignVCenter) : QVariant();
    if (role == Qt::ToolTipRole && index.column() == Sigma)
        return tr("Mean over tiles of the singular value of this order");
    if (role != Qt::DisplayRole)
        return {};
    const double total = channelEnergy_[p->channel];
    switch (index.column()) {
    case Name:
        return p->mean ? tr("Mean") : tr("Eigenimage %1").arg(p->order + 1);
    case Channel:
        return channelName(p->channel);
    case Energy:
        return QString::number(p->energy, 'g', 4);
    case Share:
        return p->mean || total <= 0
                   ? QStringLiteral("-")
                   : QStringLiteral("%1 %").arg(100.0 * p->energy / total, 0, 'f', 1);
    case Sigma:
        return p->meanSingular > 0 ? QString::number(p->meanSingular, 'g', 4) : QStringLiteral("-");
    case Rate:
        return p->rate > 0 ? QStringLiteral("%1 b").arg(p->rate, 0, 'f', 2) : QStringLiteral("-");
    }
    return {};
}

QVariant PlaneModel::headerData(int section, Qt::Orientation o, int role) const {
    if (o != Qt::Horizontal || role != Qt::DisplayRole)
        return {};
    switch (section) {
    case Name:
        return tr("Plane");
    case Channel:
        return tr("Ch");
    case Energy:
        return tr("Energy");
    case Share:
        return tr("Share");
    case Sigma:
        return tr("σ mean");
    case Rate:
        return tr("Rate");
    }
    return {};
}

} // namespace relume::ui
