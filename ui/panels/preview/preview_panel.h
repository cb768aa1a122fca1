// The relighting preview: the OpenGL renderer when a context can be made, else the CPU engine
// with a notice; view mode (relit, side by side or difference against the original image
// nearest to the chosen light) and exposure.
#pragma once

#include "panels/preview/preview_surface.h"

#include <QHash>
#include <QWidget>

class QComboBox;
class QToolButton;
class QLabel;
class QStackedLayout;
class QVBoxLayout;

namespace relume::ui {

class LabeledSlider;
class LightsModel;
class StudioSession;

class PreviewPanel : public QWidget {
    Q_OBJECT
public:
    PreviewPanel(StudioSession* session, LightsModel* lights, QWidget* parent = nullptr);

    void setCurrentLight(int row);
    bool usingGl() const { return usingGl_; }
    QString notice() const; // empty when OpenGL is used
    // The frame on screen shows the current model, lights, exposure and mode.
    bool upToDate() const;
    PreviewSurface* surface() const { return surface_; }
    double exposure() const;
    void setExposure(double ev);
    PreviewMode mode() const;
    void setMode(PreviewMode m);
    int nearestSample() const { return nearest_; }
    // Moves the selected light onto the nearest captured direction (a fair comparison).
    void snapLightToSample();

signals:
    void frameReady();
    void exposureChanged(double ev);

private:
    void installSurface(PreviewSurface* s);
    void switchToCpu(const QString& reason);
    void onSnapshot(const SnapshotPtr& snap);
    void refresh();
    void updateNearest();
    // The captured light direction closest to the selected light (-1: none).
    int nearestSampleToSelectedLight() const;
    void updateInfo();

    StudioSession* session_;
    LightsModel* lights_;
    SnapshotPtr snap_;
    PreviewSurface* surface_ = nullptr;
    bool usingGl_ = false;
    int currentLight_ = 0;
    int nearest_ = -1;
    QHash<int, QImage> originals_;
    QString noticeText_;

    QComboBox* modeBox_;
    QToolButton* snapButton_;
    LabeledSlider* exposure_;
    QLabel* notice_;
    QLabel* info_;
    QVBoxLayout* layout_;
};

} // namespace relume::ui
