// The preview's lights: the hemisphere widget to drag them, a table to type exact values,
// add / remove, intensity and colour of the selected light.
#pragma once

#include <QWidget>

#include <Eigen/Core>
#include <vector>

class QPushButton;
class QTableView;

namespace relume::ui {

class LabeledSlider;
class LightDome;
class LightsModel;

class LightsPanel : public QWidget {
    Q_OBJECT
public:
    LightsPanel(LightsModel* lights, QWidget* parent = nullptr);

    void setSamples(std::vector<Eigen::Vector3d> directions);
    int currentLight() const;
    void setCurrentLight(int row);
    LightDome* dome() const { return dome_; }

signals:
    void currentLightChanged(int row);

private:
    void syncControls();
    LightsModel* lights_;
    LightDome* dome_;
    QTableView* table_;
    LabeledSlider* intensity_;
    QPushButton *add_, *remove_, *colour_;
};

} // namespace relume::ui
