#include "panels/preview/preview_panel.h"

#include "models/lights_model.h"
#include "panels/preview/cpu_preview.h"
#include "panels/preview/gl_preview.h"
#include "render/gl_probe.h"
#include "session/studio_session.h"
#include "util/format.h"
#include "widgets/labeled_slider.h"

#include "relume/light_grid.h"

#include <QComboBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QStandardItemModel>
#include <QTimer>
#include <QToolButton>
#include <QVBoxLayout>

#include <cmath>
#include <numbers>

namespace relume::ui {

PreviewPanel::PreviewPanel(StudioSession* session, LightsModel* lights, QWidget* parent)
    : QWidget(parent), session_(session), lights_(lights) {
    modeBox_ = new QComboBox(this);
    modeBox_->addItem(tr("Relit"), int(PreviewMode::Relit));
    modeBox_->addItem(tr("Side by side"), int(PreviewMode::SideBySide));
    modeBox_->addItem(tr("Difference ×%1").arg(kDifferenceGain), int(PreviewMode::Difference));
    modeBox_->setToolTip(tr("Compare with the captured image nearest to the selected light: "
                            "side by side, or their difference amplified"));
    exposure_ = new LabeledSlider(tr("Exposure"), -6.0, 6.0, 0.1, 1, tr(" EV"), this);
    exposure_->setToolTips(tr("Exposure in stops: the image is multiplied by 2^EV"));
    exposure_->setValue(0.0);
    exposure_->slider()->setMinimumWidth(60);
    notice_ = new QLabel(this);
    notice_->setWordWrap(true);
    notice_->setStyleSheet(QStringLiteral(
        "QLabel { background: #5a4a1a; color: #ffe9a8; padding: 4px; border-radius: 3px; }"));
    notice_->hide();
    info_ = new QLabel(this);
    info_->setTextInteractionFlags(Qt::TextSelectableByMouse);
    info_->setWordWrap(true);
    info_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);

    snapButton_ = new QToolButton(this);
    snapButton_->setText(tr("Snap"));
    snapButton_->setToolTip(
        tr("Move the selected light onto the nearest captured light direction, so "
           "that the comparison shows the codec's error only"));
    auto* bar = new QHBoxLayout;
    bar->addWidget(new QLabel(tr("View"), this));
    bar->addWidget(modeBox_);
    bar->addWidget(snapButton_);
    bar->addSpacing(12);
    bar->addWidget(exposure_, 1);
    layout_ = new QVBoxLayout(this);
    layout_->setContentsMargins(4, 4, 4, 4);
    layout_->addLayout(bar);
    layout_->addWidget(notice_);
    layout_->addWidget(info_);

    const GlProbe& probe = probeOpenGL();
    if (probe.ok) {
        auto* gl = new GlPreview(this);
        connect(gl, &GlPreview::frameReady, this, [this] {
            updateInfo();
            emit frameReady();
        });
        connect(gl, &GlPreview::glFailed, this, [this](const QString& reason) {
            // Not from inside paintGL's call stack: the widget is replaced.
            QTimer::singleShot(0, this, [this, reason] { switchToCpu(reason); });
        });
        usingGl_ = true;
        installSurface(gl);
    } else {
        switchToCpu(probe.reason);
    }

    connect(modeBox_, &QComboBox::currentIndexChanged, this, [this] { refresh(); });
    connect(snapButton_, &QToolButton::clicked, this, &PreviewPanel::snapLightToSample);
    connect(exposure_, &LabeledSlider::valueChanged, this, [this](double ev) {
        refresh();
        emit exposureChanged(ev);
    });
    connect(lights_, &LightsModel::lightsChanged, this, [this] {
        updateNearest();
        refresh();
    });
    connect(session_, &StudioSession::encoded, this, &PreviewPanel::onSnapshot);
    // On opened, not opening: a source that fails to open leaves the preview as it was.
    connect(session_, &StudioSession::opened, this, [this] {
        snap_.reset();
        originals_.clear();
        nearest_ = -1;
        refresh();
    });
    connect(session_, &StudioSession::originalReady, this, [this](int sample, const QImage& img) {
        if (originals_.size() > 8)
            originals_.clear();
        originals_.insert(sample, img);
        if (sample == nearest_)
            refresh();
    });
}

void PreviewPanel::installSurface(PreviewSurface* s) {
    if (surface_) {
        layout_->removeWidget(surface_->widget());
        surface_->widget()->deleteLater();
    }
    surface_ = s;
    layout_->insertWidget(1, s->widget(), 1);
    refresh();
}

void PreviewPanel::switchToCpu(const QString& reason) {
    usingGl_ = false;
    noticeText_ =
        tr("OpenGL is not available (%1). The preview uses the CPU relighting engine.").arg(reason);
    notice_->setText(noticeText_);
    notice_->show();
    auto* cpu = new CpuPreview(session_, this);
    connect(cpu, &CpuPreview::frameReady, this, [this] {
        updateInfo();
        emit frameReady();
    });
    installSurface(cpu);
}

QString PreviewPanel::notice() const {
    return usingGl_ ? QString() : noticeText_;
}

bool PreviewPanel::upToDate() const {
    return surface_ && surface_->upToDate();
}

double PreviewPanel::exposure() const {
    return exposure_->value();
}
void PreviewPanel::setExposure(double ev) {
    exposure_->setValue(ev);
    refresh();
}

PreviewMode PreviewPanel::mode() const {
    return PreviewMode(modeBox_->currentData().toInt());
}
void PreviewPanel::setMode(PreviewMode m) {
    modeBox_->setCurrentIndex(modeBox_->findData(int(m)));
}

void PreviewPanel::setCurrentLight(int row) {
    currentLight_ = row;
    updateNearest();
    refresh();
}

void PreviewPanel::onSnapshot(const SnapshotPtr& snap) {
    const bool newModelDirections =
        !snap_ || !snap || snap_->model->directions.size() != snap->model->directions.size();
    snap_ = snap;
    if (newModelDirections) {
        nearest_ = -1;
        if (snap)
            snapLightToSample(); // a new data set: start on a captured direction
    }
    const bool comparable = session_->info().hasImages;
    if (auto* items = qobject_cast<QStandardItemModel*>(modeBox_->model()))
        for (int i = 1; i < items->rowCount(); ++i)
            items->item(i)->setEnabled(comparable);
    if (!comparable)
        setMode(PreviewMode::Relit);
    modeBox_->setToolTip(comparable ? tr("Compare with the captured image nearest to the selected "
                                         "light")
                                    : tr("A bundle has no original images to compare with"));
    updateNearest();
    refresh();
}

int PreviewPanel::nearestSampleToSelectedLight() const {
    if (!snap_ || lights_->rowCount() == 0)
        return -1;
    const int row = std::clamp(currentLight_, 0, lights_->rowCount() - 1);
    const Eigen::Vector3d d = lights_->lights()[size_t(row)].dir;
    const auto& dirs = snap_->model->directions;
    int best = -1;
    double bestDot = -2;
    for (size_t i = 0; i < dirs.size(); ++i) {
        const double dot = dirs[i].normalized().dot(d);
        if (dot > bestDot) {
            bestDot = dot;
            best = int(i);
        }
    }
    return best;
}

void PreviewPanel::snapLightToSample() {
    const int best = nearestSampleToSelectedLight();
    if (best >= 0)
        lights_->setDirection(std::clamp(currentLight_, 0, lights_->rowCount() - 1),
                              snap_->model->directions[size_t(best)]);
}

void PreviewPanel::updateNearest() {
    if (!snap_ || lights_->rowCount() == 0)
        return;
    const int best = nearestSampleToSelectedLight();
    if (best != nearest_) {
        nearest_ = best;
        if (best >= 0 && session_->info().hasImages && !originals_.contains(best))
            session_->requestOriginal(best);
    }
}

void PreviewPanel::refresh() {
    if (!surface_)
        return;
    PreviewState s;
    s.snapshot = snap_;
    s.lights = lights_->lights();
    s.exposureEv = exposure_->value();
    s.mode = mode();
    if (s.mode != PreviewMode::Relit && originals_.contains(nearest_)) {
        s.original = originals_.value(nearest_);
        const int row = std::clamp(currentLight_, 0, std::max(0, lights_->rowCount() - 1));
        if (row < lights_->rowCount()) {
            const auto& l = lights_->lights()[size_t(row)];
            s.originalScale = (l.color * l.intensity).cast<float>();
        }
    }
    surface_->setState(s);
    updateInfo();
}

void PreviewPanel::updateInfo() {
    QStringList parts;
    parts << (surface_ ? surface_->rendererName() : QString());
    if (snap_ && nearest_ >= 0 && size_t(nearest_) < snap_->model->directions.size()) {
        double t = 0, p = 0;
        relume::directionToAngles(snap_->model->directions[size_t(nearest_)], t, p);
        constexpr double deg = 180.0 / std::numbers::pi;
        parts << tr("nearest sample #%1 (θ %2°, φ %3°)")
                     .arg(nearest_)
                     .arg(t * deg, 0, 'f', 0)
                     .arg(p * deg, 0, 'f', 0);
    }
    if (surface_ && surface_->lastFrameSeconds() > 0)
        parts << tr("frame %1").arg(formatSeconds(surface_->lastFrameSeconds()));
    if (mode() != PreviewMode::Relit && !session_->info().hasImages && snap_)
        parts << tr("no original images in a bundle");
    info_->setText(parts.join(QStringLiteral("  ·  ")));
}

} // namespace relume::ui
