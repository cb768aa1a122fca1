#include "panels/lights/lights_panel.h"

#include "models/lights_model.h"
#include "widgets/labeled_slider.h"
#include "widgets/light_dome.h"

#include <QColorDialog>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QItemSelectionModel>
#include <QPushButton>
#include <QTableView>
#include <QVBoxLayout>

#include <cmath>

namespace relume::ui {

LightsPanel::LightsPanel(LightsModel* lights, QWidget* parent) : QWidget(parent), lights_(lights) {
    dome_ = new LightDome(lights_, this);
    table_ = new QTableView(this);
    table_->setModel(lights_);
    table_->setSelectionBehavior(QAbstractItemView::SelectRows);
    table_->setSelectionMode(QAbstractItemView::SingleSelection);
    table_->horizontalHeader()->setSectionResizeMode(QHeaderView::Stretch);
    table_->verticalHeader()->setDefaultSectionSize(table_->fontMetrics().height() + 6);
    table_->setMaximumHeight(table_->fontMetrics().height() * 6);
    table_->setEditTriggers(QAbstractItemView::DoubleClicked | QAbstractItemView::EditKeyPressed);
    intensity_ = new LabeledSlider(tr("Intensity"), 0.0, 8.0, 0.05, 2, QString(), this);
    add_ = new QPushButton(tr("Add"), this);
    remove_ = new QPushButton(tr("Remove"), this);
    colour_ = new QPushButton(tr("Colour…"), this);
    add_->setToolTip(tr("Add a light (or double-click the hemisphere)"));

    auto* buttons = new QHBoxLayout;
    buttons->addWidget(add_);
    buttons->addWidget(remove_);
    buttons->addWidget(colour_);
    auto* top = new QVBoxLayout(this);
    top->setContentsMargins(4, 4, 4, 4);
    top->addWidget(dome_, 1);
    top->addLayout(buttons);
    top->addWidget(intensity_);
    top->addWidget(table_);

    connect(dome_, &LightDome::currentChanged, this, [this](int row) {
        if (row >= 0)
            table_->selectRow(row);
        syncControls();
        emit currentLightChanged(row);
    });
    connect(table_->selectionModel(), &QItemSelectionModel::currentRowChanged, this,
            [this](const QModelIndex& cur) {
                if (cur.isValid())
                    dome_->setCurrent(cur.row());
            });
    connect(lights_, &LightsModel::lightsChanged, this, &LightsPanel::syncControls);
    connect(add_, &QPushButton::clicked, this, [this] {
        relume::Light l;
        // Spread new lights around the dome so that they are visible and distinct.
        const int n = lights_->rowCount();
        const double phi = 0.9 + n * 2.4, theta = 0.6;
        l.dir = Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                std::cos(theta));
        const int row = lights_->addLight(l);
        if (row >= 0)
            dome_->setCurrent(row);
    });
    connect(remove_, &QPushButton::clicked, this, [this] {
        const int row = dome_->current();
        if (row >= 0 && lights_->rowCount() > 1)
            lights_->removeLight(row);
        dome_->setCurrent(std::min(row, lights_->rowCount() - 1));
        syncControls();
    });
    connect(colour_, &QPushButton::clicked, this, [this] {
        const int row = dome_->current();
        if (row < 0)
            return;
        const QColor c = QColorDialog::getColor(
            LightsModel::toQColor(lights_->lights()[size_t(row)].color), this, tr("Light colour"));
        if (c.isValid())
            lights_->setColor(row, c);
    });
    connect(intensity_, &LabeledSlider::valueChanged, this, [this](double v) {
        if (dome_->current() >= 0)
            lights_->setIntensity(dome_->current(), v);
    });
    syncControls();
}

void LightsPanel::setSamples(std::vector<Eigen::Vector3d> directions) {
    lights_->setCaptured(directions); // the table flags lights outside them
    dome_->setSamples(std::move(directions));
}

int LightsPanel::currentLight() const {
    return dome_->current();
}
void LightsPanel::setCurrentLight(int row) {
    dome_->setCurrent(row);
}

void LightsPanel::syncControls() {
    const int row = dome_->current();
    const bool have = row >= 0 && row < lights_->rowCount();
    intensity_->setEnabled(have);
    colour_->setEnabled(have);
    remove_->setEnabled(have && lights_->rowCount() > 1);
    add_->setEnabled(lights_->rowCount() < LightsModel::kMaxLights);
    if (have)
        intensity_->setValue(lights_->lights()[size_t(row)].intensity);
}

} // namespace relume::ui
