// The relighting preview: the OpenGL renderer when a context can be made, else the CPU engine
// with a notice; view mode (relit, side by side or difference against the original image
// nearest to the chosen light; the RTI views: normal map, specular enhancement, raking light)
// and the display's colour: what the data came in as, exposure and white balance (display
// only: the bundle and the encode are never touched), shown in sRGB.
#pragma once

#include "panels/preview/preview_surface.h"
#include "render/light_coverage.h"

#include <QHash>
#include <QWidget>

#include <memory>
#include <mutex>

class QComboBox;
class QToolButton;
class QLabel;
class QStackedLayout;
class QVBoxLayout;

namespace relume::ui {

class LabeledSlider;
class LightsModel;
class PreviewOverlay;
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
    // White balance in stops (temperature: red against blue; tint: green against magenta).
    void setWhiteBalance(double temperature, double tint);
    Eigen::Vector3f whiteBalanceGains() const;
    // Raking mode: the light's elevation in degrees (its azimuth is the selected light's).
    void setRakingElevation(double degrees);
    void setSpecular(double exponent, double strength);
    // The normal map of the current model (null until estimated; Normals and Specular ask
    // for it, on a worker thread).
    std::shared_ptr<const relume::NormalMap> normals() const;
    bool normalsPending() const { return normalsPending_ != nullptr; }
    // "8-bit sRGB · coded: stored values (sRGB) · profile rd · display sRGB" and the like.
    QString colorInfo() const;
    int nearestSample() const { return nearest_; }
    // Moves the selected light onto the nearest captured direction (a fair comparison).
    void snapLightToSample();
    // Zoom and pan (shared by every mode and both renderers), the split divider.
    PreviewOverlay* overlay() const { return overlay_; }
    PreviewView view() const;
    void setView(const PreviewView& view);
    void setSplit(double split);
    // The image pixels the preview shows now (the relit image's coordinates; the whole surface
    // mapped, so it may reach past the image). Null when nothing is shown.
    QRectF visibleImageRect() const;
    // The warning shown when a light is outside the captured directions (empty: none).
    QString lightWarning() const { return lightWarning_; }
    // The label naming the captured image compared with ("Captured #3 img.png · 4.1° from the
    // light"), empty when there is none.
    QString capturedLabel() const;
    const LightCoverage& coverage() const { return coverage_; }

    ~PreviewPanel() override;

signals:
    void frameReady();
    void exposureChanged(double ev);
    void normalsReady();
    // Zoom or pan changed (view.fit(): back to fit); the eigenimage and tile views follow.
    void viewChanged(const relume::ui::PreviewView& view);

private:
    void installSurface(PreviewSurface* s);
    void switchToCpu(const QString& reason);
    void onSnapshot(const SnapshotPtr& snap);
    void refresh();
    void updateNearest();
    // The captured light direction closest to the selected light (-1: none).
    int nearestSampleToSelectedLight() const;
    void updateInfo();
    void updateColorInfo();
    void updateModeControls();
    void ensureNormals();
    void updateOverlay(const PreviewState& s);
    void followDifferenceGain();
    const std::vector<Eigen::Vector3d>& capturedDirections() const;

    StudioSession* session_;
    LightsModel* lights_;
    SnapshotPtr snap_;
    PreviewSurface* surface_ = nullptr;
    bool usingGl_ = false;
    int currentLight_ = 0;
    int nearest_ = -1;
    QHash<int, QImage> originals_;
    QString noticeText_;
    PreviewOverlay* overlay_ = nullptr;
    PreviewView view_;
    double split_ = 0.5;
    double shownGain_ = 0;
    LightCoverage coverage_;
    QString lightWarning_;

    std::shared_ptr<const relume::NormalMap> normals_;
    std::shared_ptr<const relume::Model> normalsModel_, normalsPending_;
    QString normalsError_;
    // Lets a worker deliver to this panel only while it lives.
    struct Alive {
        std::mutex mutex;
        PreviewPanel* panel = nullptr;
    };
    std::shared_ptr<Alive> alive_;

    QComboBox* modeBox_;
    QToolButton* snapButton_;
    QToolButton* fitButton_;
    QToolButton* oneToOneButton_;
    LabeledSlider* exposure_;
    LabeledSlider* temperature_;
    LabeledSlider* tint_;
    LabeledSlider* elevation_;
    LabeledSlider* specExponent_;
    LabeledSlider* specStrength_;
    QLabel* colorInfo_;
    QLabel* notice_;
    QLabel* info_;
    QVBoxLayout* layout_;
};

} // namespace relume::ui
