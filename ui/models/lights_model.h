// The preview's directional lights: direction (shown as theta/phi in degrees), intensity and
// colour. Editable; the light-dome widget and the table both edit through it.
#pragma once

#include "render/light_coverage.h"

#include "relume/relight.h"

#include <QAbstractTableModel>
#include <QColor>

#include <vector>

namespace relume::ui {

class LightsModel : public QAbstractTableModel {
    Q_OBJECT
public:
    enum Column { Theta, Phi, Intensity, Colour, ColumnCount };
    static constexpr int kMaxLights = 16;

    explicit LightsModel(QObject* parent = nullptr);

    const std::vector<relume::Light>& lights() const { return lights_; }
    void setLights(std::vector<relume::Light> lights);
    // Returns the new row, or -1 when kMaxLights are there already.
    int addLight(const relume::Light& light);
    bool removeLight(int row);
    void setDirection(int row, const Eigen::Vector3d& dir); // normalised; z clamped to >= 0
    void setIntensity(int row, double intensity);           // clamped to [0, 100]
    void setColor(int row, const QColor& color);            // components taken as linear RGB
    static QColor toQColor(const Eigen::Vector3d& linear);
    // The data set's captured light directions: a light outside them (LightCoverage: below the
    // horizon or the lowest captured light, or far from every captured one) is flagged in its
    // row (a warning icon and "outside" by θ, the reason as the row's tooltip).
    void setCaptured(const std::vector<Eigen::Vector3d>& directions);
    // Why the light of this row is outside the captured directions; empty when inside.
    QString outsideReason(int row) const;

    int rowCount(const QModelIndex& parent = {}) const override;
    int columnCount(const QModelIndex& parent = {}) const override;
    QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
    bool setData(const QModelIndex& index, const QVariant& value, int role = Qt::EditRole) override;
    Qt::ItemFlags flags(const QModelIndex& index) const override;
    QVariant headerData(int section, Qt::Orientation o, int role) const override;

    // Why the last edit was refused (a colour without its scale, ...); empty when it was not.
    const QString& lastError() const { return lastError_; }

signals:
    void lightsChanged();
    void inputRejected(const QString& message);

private:
    void changed(int row);
    std::vector<relume::Light> lights_;
    LightCoverage coverage_;
    QString lastError_;
};

} // namespace relume::ui
