#include "models/lights_model.h"

#include "util/light_text.h"

#include "relume/light_grid.h"

#include <QApplication>
#include <QPixmap>
#include <QStyle>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace relume::ui {

namespace {
constexpr double kDeg = 180.0 / std::numbers::pi;
}

LightsModel::LightsModel(QObject* parent) : QAbstractTableModel(parent) {}

void LightsModel::setLights(std::vector<relume::Light> lights) {
    if (lights.size() > size_t(kMaxLights))
        lights.resize(kMaxLights);
    beginResetModel();
    lights_ = std::move(lights);
    endResetModel();
    emit lightsChanged();
}

int LightsModel::addLight(const relume::Light& light) {
    if (int(lights_.size()) >= kMaxLights)
        return -1;
    const int row = int(lights_.size());
    beginInsertRows({}, row, row);
    lights_.push_back(light);
    endInsertRows();
    emit lightsChanged();
    return row;
}

bool LightsModel::removeLight(int row) {
    if (row < 0 || row >= int(lights_.size()))
        return false;
    beginRemoveRows({}, row, row);
    lights_.erase(lights_.begin() + row);
    endRemoveRows();
    emit lightsChanged();
    return true;
}

void LightsModel::changed(int row) {
    emit dataChanged(index(row, 0), index(row, ColumnCount - 1));
    emit lightsChanged();
}

void LightsModel::setDirection(int row, const Eigen::Vector3d& dir) {
    if (row < 0 || row >= int(lights_.size()) || !dir.allFinite() || dir.norm() < 1e-12)
        return;
    Eigen::Vector3d d = dir.normalized();
    if (d.z() < 0) {
        d.z() = 0;
        if (d.norm() < 1e-12)
            d = Eigen::Vector3d(0, 0, 1);
        d.normalize();
    }
    lights_[size_t(row)].dir = d;
    changed(row);
}

void LightsModel::setIntensity(int row, double intensity) {
    if (row < 0 || row >= int(lights_.size()) || !std::isfinite(intensity))
        return;
    lights_[size_t(row)].intensity = std::clamp(intensity, 0.0, 100.0);
    changed(row);
}

void LightsModel::setColor(int row, const QColor& color) {
    if (row < 0 || row >= int(lights_.size()) || !color.isValid())
        return;
    lights_[size_t(row)].color = Eigen::Vector3d(color.redF(), color.greenF(), color.blueF());
    changed(row);
}

void LightsModel::setCaptured(const std::vector<Eigen::Vector3d>& directions) {
    coverage_ = LightCoverage(directions);
    if (!lights_.empty())
        emit dataChanged(index(0, 0), index(int(lights_.size()) - 1, ColumnCount - 1));
}

QString LightsModel::outsideReason(int row) const {
    if (row < 0 || row >= int(lights_.size()) || coverage_.empty())
        return {};
    const LightCheck c = coverage_.check(lights_[size_t(row)].dir);
    return c.outside ? QString::fromStdString(c.reason) : QString();
}

QColor LightsModel::toQColor(const Eigen::Vector3d& c) {
    return QColor::fromRgbF(float(std::clamp(c.x(), 0.0, 1.0)), float(std::clamp(c.y(), 0.0, 1.0)),
                            float(std::clamp(c.z(), 0.0, 1.0)));
}

int LightsModel::rowCount(const QModelIndex& parent) const {
    return parent.isValid() ? 0 : int(lights_.size());
}

int LightsModel::columnCount(const QModelIndex& parent) const {
    return parent.isValid() ? 0 : ColumnCount;
}

QVariant LightsModel::data(const QModelIndex& index, int role) const {
    if (!index.isValid() || index.row() >= int(lights_.size()))
        return {};
    const auto& l = lights_[size_t(index.row())];
    double theta = 0, phi = 0;
    relume::directionToAngles(l.dir, theta, phi);
    // A light outside the captured directions: flagged by its θ, the reason on the whole row.
    if (role == Qt::ToolTipRole || role == Qt::BackgroundRole ||
        (index.column() == Theta && (role == Qt::DecorationRole || role == Qt::DisplayRole))) {
        const QString why = outsideReason(index.row());
        if (!why.isEmpty()) {
            if (role == Qt::ToolTipRole)
                return tr("Outside the captured directions (%1): the relighting extrapolates")
                    .arg(why);
            if (role == Qt::BackgroundRole)
                return QColor(255, 236, 200);
            if (role == Qt::DecorationRole)
                return QApplication::style()->standardIcon(QStyle::SP_MessageBoxWarning);
            return tr("%1 outside").arg(theta * kDeg, 0, 'f', 1);
        }
        if (role != Qt::DisplayRole)
            return {};
    }
    if (index.column() == Colour) {
        if (role == Qt::DecorationRole) {
            QPixmap swatch(12, 12);
            swatch.fill(toQColor(l.color));
            return swatch;
        }
        if (role == Qt::DisplayRole)
            return toQColor(l.color).name();
        if (role == Qt::EditRole)
            return toQColor(l.color);
        return {};
    }
    if (role != Qt::DisplayRole && role != Qt::EditRole)
        return {};
    const bool edit = role == Qt::EditRole;
    switch (index.column()) {
    case Theta:
        return edit ? QVariant(theta * kDeg) : QVariant(QString::number(theta * kDeg, 'f', 1));
    case Phi:
        return edit ? QVariant(phi * kDeg) : QVariant(QString::number(phi * kDeg, 'f', 1));
    case Intensity:
        return edit ? QVariant(l.intensity) : QVariant(QString::number(l.intensity, 'f', 2));
    }
    return {};
}

bool LightsModel::setData(const QModelIndex& index, const QVariant& value, int role) {
    if (!index.isValid() || role != Qt::EditRole || index.row() >= int(lights_.size()))
        return false;
    const int row = index.row();
    auto& l = lights_[size_t(row)];
    double theta = 0, phi = 0;
    relume::directionToAngles(l.dir, theta, phi);
    bool ok = true;
    switch (index.column()) {
    case Theta: {
        const double t = value.toDouble(&ok);
        if (!ok || !std::isfinite(t))
            return false;
        setDirection(row, relume::anglesToDirection(std::clamp(t, 0.0, 90.0) / kDeg, phi));
        return true;
    }
    case Phi: {
        const double p = value.toDouble(&ok);
        if (!ok || !std::isfinite(p))
            return false;
        setDirection(row, relume::anglesToDirection(theta, p / kDeg));
        return true;
    }
    case Intensity: {
        const double v = value.toDouble(&ok);
        if (!ok)
            return false;
        setIntensity(row, v);
        return true;
    }
    case Colour: {
        if (value.typeId() == QMetaType::QString) {
            // Text says its scale: R,G,B in 0-1, R,G,B/255 or #rrggbb (util/light_text.h).
            Eigen::Vector3d rgb;
            QString error;
            if (!parseLightColour(value.toString(), rgb, error)) {
                lastError_ = error;
                emit inputRejected(error);
                return false;
            }
            lastError_.clear();
            lights_[size_t(row)].color = rgb;
            changed(row);
            return true;
        }
        const QColor c = value.value<QColor>();
        if (!c.isValid())
            return false;
        setColor(row, c);
        return true;
    }
    }
    return false;
}

Qt::ItemFlags LightsModel::flags(const QModelIndex& index) const {
    if (!index.isValid())
        return Qt::NoItemFlags;
    return Qt::ItemIsSelectable | Qt::ItemIsEnabled | Qt::ItemIsEditable;
}

QVariant LightsModel::headerData(int section, Qt::Orientation o, int role) const {
    if (role != Qt::DisplayRole)
        return {};
    if (o == Qt::Vertical)
        return section + 1;
    switch (section) {
    case Theta:
        return tr("θ°");
    case Phi:
        return tr("φ°");
    case Intensity:
        return tr("Intensity");
    case Colour:
        return tr("Colour");
    }
    return {};
}

} // namespace relume::ui
