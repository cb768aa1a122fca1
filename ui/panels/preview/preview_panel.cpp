#include "panels/preview/preview_panel.h"

#include "models/lights_model.h"
#include "panels/preview/cpu_preview.h"
#include "panels/preview/gl_preview.h"
#include "panels/preview/preview_overlay.h"
#include "render/gl_probe.h"
#include "session/studio_session.h"
#include "util/format.h"
#include "widgets/labeled_slider.h"

#include "relume/color.h"
#include "relume/encoder.h"
#include "relume/light_grid.h"
#include "relume/normals.h"

#include <QComboBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QStandardItemModel>
#include <QThreadPool>
#include <QTimer>
#include <QToolButton>
#include <QVBoxLayout>

#include <cmath>
#include <numbers>

namespace relume::ui {

PreviewPanel::PreviewPanel(StudioSession* session, LightsModel* lights, QWidget* parent)
    : QWidget(parent), session_(session), lights_(lights), alive_(std::make_shared<Alive>()) {
    alive_->panel = this;
    modeBox_ = new QComboBox(this);
    modeBox_->addItem(tr("Relit"), int(PreviewMode::Relit));
    modeBox_->addItem(tr("Side by side"), int(PreviewMode::SideBySide));
    modeBox_->addItem(tr("Split"), int(PreviewMode::Split));
    modeBox_->addItem(tr("Difference (auto gain)"), int(PreviewMode::Difference));
    modeBox_->addItem(tr("Normals"), int(PreviewMode::Normals));
    modeBox_->addItem(tr("Specular"), int(PreviewMode::Specular));
    modeBox_->addItem(tr("Raking"), int(PreviewMode::Raking));
    modeBox_->setItemData(modeBox_->findData(int(PreviewMode::Split)),
                          tr("Relit left of a divider, the captured image right of it: drag the "
                             "divider"),
                          Qt::ToolTipRole);
    modeBox_->setItemData(modeBox_->findData(int(PreviewMode::Difference)),
                          tr("|relit − captured|, amplified so that the 99th percentile is "
                             "white (the scale bar gives the gain)"),
                          Qt::ToolTipRole);
    modeBox_->setItemData(modeBox_->findData(int(PreviewMode::Normals)),
                          tr("Surface normals by photometric stereo on the decoded images, "
                             "(n + 1) / 2 as RGB (+Y up, +Z toward the viewer)"),
                          Qt::ToolTipRole);
    modeBox_->setItemData(modeBox_->findData(int(PreviewMode::Specular)),
                          tr("The relit image with a highlight added from the normals"),
                          Qt::ToolTipRole);
    modeBox_->setItemData(modeBox_->findData(int(PreviewMode::Raking)),
                          tr("One light low over the surface at the selected light's azimuth"),
                          Qt::ToolTipRole);
    // The list's longest entries do not set the preview's minimum width.
    modeBox_->setSizeAdjustPolicy(QComboBox::AdjustToMinimumContentsLengthWithIcon);
    modeBox_->setMinimumContentsLength(10);
    modeBox_->setToolTip(tr("Compare with the captured image nearest to the selected light: "
                            "side by side, or their difference amplified"));
    exposure_ = new LabeledSlider(tr("Exposure"), -6.0, 6.0, 0.1, 1, tr(" EV"), this);
    exposure_->setToolTips(tr("Exposure in stops: the image is multiplied by 2^EV"));
    exposure_->setValue(0.0);
    exposure_->slider()->setMinimumWidth(60);
    temperature_ = new LabeledSlider(tr("Temperature"), -2.0, 2.0, 0.05, 2, tr(" st"), this);
    temperature_->setToolTips(tr("White balance of the preview only: red against blue, in stops "
                                 "(the bundle is not changed)"));
    temperature_->setValue(0.0);
    temperature_->slider()->setMinimumWidth(50);
    tint_ = new LabeledSlider(tr("Tint"), -2.0, 2.0, 0.05, 2, tr(" st"), this);
    tint_->setToolTips(tr("White balance of the preview only: green against magenta, in stops"));
    tint_->setValue(0.0);
    tint_->slider()->setMinimumWidth(50);
    elevation_ = new LabeledSlider(tr("Elevation"), 1.0, 60.0, 1.0, 0, tr("°"), this);
    elevation_->setToolTips(tr("Raking light: its elevation above the surface plane"));
    elevation_->setValue(15.0);
    elevation_->slider()->setMinimumWidth(50);
    specExponent_ = new LabeledSlider(tr("Exponent"), 2.0, 200.0, 1.0, 0, QString(), this);
    specExponent_->setToolTips(tr("Specular enhancement: the highlight's Blinn-Phong exponent"));
    specExponent_->setValue(40.0);
    specExponent_->slider()->setMinimumWidth(50);
    specStrength_ = new LabeledSlider(tr("Strength"), 0.0, 2.0, 0.05, 2, QString(), this);
    specStrength_->setToolTips(tr("Specular enhancement: the highlight's peak"));
    specStrength_->setValue(0.5);
    specStrength_->slider()->setMinimumWidth(50);
    colorInfo_ = new QLabel(this);
    colorInfo_->setTextInteractionFlags(Qt::TextSelectableByMouse);
    colorInfo_->setWordWrap(true);
    colorInfo_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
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
    fitButton_ = new QToolButton(this);
    fitButton_->setText(tr("Fit"));
    fitButton_->setToolTip(tr("Fit the image to the preview (zoom with the wheel; pan with the "
                              "middle button or Space + drag)"));
    oneToOneButton_ = new QToolButton(this);
    oneToOneButton_->setText(tr("1:1"));
    oneToOneButton_->setToolTip(tr("Zoom to 100%: one image pixel per screen pixel"));
    auto* bar = new QHBoxLayout;
    bar->addWidget(new QLabel(tr("View"), this));
    bar->addWidget(modeBox_);
    bar->addWidget(snapButton_);
    bar->addWidget(fitButton_);
    bar->addWidget(oneToOneButton_);
    bar->addSpacing(12);
    bar->addWidget(exposure_, 1);
    // The display's colour, then the controls of the RTI view shown (hidden in the others).
    auto* adjust = new QHBoxLayout;
    adjust->addWidget(temperature_, 1);
    adjust->addWidget(tint_, 1);
    auto* viewControls = new QHBoxLayout;
    viewControls->addWidget(elevation_, 1);
    viewControls->addWidget(specExponent_, 1);
    viewControls->addWidget(specStrength_, 1);
    layout_ = new QVBoxLayout(this);
    layout_->setContentsMargins(4, 4, 4, 4);
    layout_->addLayout(bar);
    layout_->addLayout(adjust);
    layout_->addLayout(viewControls);
    layout_->addWidget(notice_);
    layout_->addWidget(info_);
    layout_->addWidget(colorInfo_);
    updateModeControls();
    updateColorInfo();

    QString noGl;
    if (previewUsesGl(probeOpenGL(), previewChoice(), &noGl)) {
        auto* gl = new GlPreview(this);
        connect(gl, &GlPreview::frameReady, this, [this] {
            updateInfo();
            followDifferenceGain();
            emit frameReady();
        });
        connect(gl, &GlPreview::glFailed, this, [this](const QString& reason) {
            // Not from inside paintGL's call stack: the widget is replaced.
            QTimer::singleShot(0, this, [this, reason] {
                switchToCpu(tr("OpenGL is not available (%1)").arg(reason));
            });
        });
        usingGl_ = true;
        installSurface(gl);
    } else {
        switchToCpu(noGl);
    }

    connect(modeBox_, &QComboBox::currentIndexChanged, this, [this] {
        updateModeControls();
        refresh();
    });
    for (LabeledSlider* slider : {temperature_, tint_, elevation_, specExponent_, specStrength_})
        connect(slider, &LabeledSlider::valueChanged, this, [this] { refresh(); });
    connect(snapButton_, &QToolButton::clicked, this, &PreviewPanel::snapLightToSample);
    connect(fitButton_, &QToolButton::clicked, this, [this] { setView(PreviewView{}); });
    connect(oneToOneButton_, &QToolButton::clicked, this, [this] {
        if (overlay_)
            overlay_->zoomTo(1.0);
    });
    connect(session_, &StudioSession::encodeStarted, this, [this] { refresh(); });
    setWhatsThis(tr("<b>Preview</b><br>The data set relit from the compressed bundle under the "
                    "lights of the Lights panel. Drag on the image to move the selected light; "
                    "wheel to zoom, middle button or Space + drag to pan. The View list compares "
                    "with the captured image nearest to the light (side by side, split, "
                    "difference) or shows the RTI views (normals, specular, raking)."));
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
        normals_.reset();
        normalsModel_.reset();
        normalsError_.clear();
        coverage_ = LightCoverage(session_->info().directions);
        updateColorInfo();
        updateNearest();
        // A bundle's snapshot follows in the same event (StudioSession::finishOpen) and the
        // view shows what it showed until its first frame: an empty paint in between only held
        // that frame up (2 ms and more under Xvfb).
        if (!session_->info().fromBundle)
            refresh();
    });
    connect(session_, &StudioSession::originalReady, this, [this](int sample, const QImage& img) {
        if (originals_.size() > 8)
            originals_.clear();
        originals_.insert(sample, img);
        if (sample == nearest_ || !snap_)
            refresh();
    });
}

PreviewPanel::~PreviewPanel() {
    std::lock_guard<std::mutex> lock(alive_->mutex);
    alive_->panel = nullptr;
}

void PreviewPanel::setWhiteBalance(double temperature, double tint) {
    temperature_->setValue(temperature);
    tint_->setValue(tint);
    refresh();
}

Eigen::Vector3f PreviewPanel::whiteBalanceGains() const {
    return relume::ui::whiteBalanceGains(temperature_->value(), tint_->value());
}

void PreviewPanel::setRakingElevation(double degrees) {
    elevation_->setValue(degrees);
    refresh();
}

void PreviewPanel::setSpecular(double exponent, double strength) {
    specExponent_->setValue(exponent);
    specStrength_->setValue(strength);
    refresh();
}

std::shared_ptr<const relume::NormalMap> PreviewPanel::normals() const {
    return snap_ && normalsModel_ == snap_->model ? normals_ : nullptr;
}

void PreviewPanel::updateModeControls() {
    const PreviewMode m = mode();
    elevation_->setVisible(m == PreviewMode::Raking);
    specExponent_->setVisible(m == PreviewMode::Specular);
    specStrength_->setVisible(m == PreviewMode::Specular);
    snapButton_->setEnabled(m != PreviewMode::Normals && m != PreviewMode::Raking);
}

// The estimate runs on the global thread pool (it reads the model only); the result is
// delivered to the GUI thread and kept for that model.
void PreviewPanel::ensureNormals() {
    if (!snap_ || !snap_->model)
        return;
    const auto model = snap_->model;
    if (normalsModel_ == model || normalsPending_ == model)
        return;
    normalsPending_ = model;
    std::weak_ptr<Alive> alive = alive_;
    QThreadPool::globalInstance()->start([alive, model] {
        auto r = relume::estimateNormals(*model);
        std::shared_ptr<const relume::NormalMap> map;
        QString error;
        if (r)
            map = std::make_shared<const relume::NormalMap>(std::move(*r));
        else
            error = QString::fromStdString(r.status().message());
        const auto a = alive.lock();
        if (!a)
            return;
        std::lock_guard<std::mutex> lock(a->mutex);
        if (!a->panel)
            return;
        PreviewPanel* panel = a->panel;
        QMetaObject::invokeMethod(
            panel,
            [panel, model, map, error] {
                if (panel->normalsPending_ == model)
                    panel->normalsPending_.reset();
                if (!panel->snap_ || panel->snap_->model != model)
                    return; // a newer model: its own estimate is asked for when needed
                panel->normals_ = map;
                panel->normalsModel_ = model;
                panel->normalsError_ = error;
                panel->refresh();
                emit panel->normalsReady();
            },
            Qt::QueuedConnection);
    });
}

QString PreviewPanel::colorInfo() const {
    return colorInfo_->text();
}

void PreviewPanel::updateColorInfo() {
    QStringList parts;
    const DataInfo& info = session_->info();
    if (snap_ && snap_->model) {
        const relume::Model& m = *snap_->model;
        const QString source = m.sourceFormat == relume::SampleFormat::UInt8    ? tr("8-bit")
                               : m.sourceFormat == relume::SampleFormat::UInt16 ? tr("16-bit")
                                                                                : tr("float");
        const QString transfer =
            m.transfer == relume::Transfer::SRGB ? tr("sRGB-encoded") : tr("linear");
        parts << tr("Data: %1 %2").arg(source, transfer);
        if (!info.format.isEmpty() && !info.fromBundle)
            parts.last() += QStringLiteral(" (%1)").arg(info.format);
        QString domain;
        switch (m.domain) {
        case relume::CodedDomain::Stored:
            domain = tr("stored values (%1)")
                         .arg(m.transfer == relume::Transfer::SRGB ? tr("sRGB") : tr("linear"));
            break;
        case relume::CodedDomain::Log:
            domain = tr("log radiance");
            break;
        default:
            domain = tr("linear radiance");
        }
        parts << tr("coded: %1").arg(domain);
        parts << tr("profile %1")
                     .arg(QString::fromLatin1(relume::profileName(snap_->settings.profile)));
    } else if (!info.format.isEmpty()) {
        parts << tr("Data: %1").arg(info.format);
    }
    parts << tr("display: sRGB, exposure and white balance on the preview only");
    colorInfo_->setText(parts.join(QStringLiteral("  ·  ")));
}

void PreviewPanel::installSurface(PreviewSurface* s) {
    if (surface_) {
        layout_->removeWidget(surface_->widget());
        surface_->widget()->deleteLater();
    }
    surface_ = s;
    layout_->insertWidget(1, s->widget(), 1);
    overlay_ = new PreviewOverlay(s, s->widget());
    overlay_->setView(view_);
    overlay_->setSplit(split_);
    connect(overlay_, &PreviewOverlay::viewChanged, this, [this](const PreviewView& v) {
        view_ = v;
        if (surface_)
            surface_->setView(v);
        emit viewChanged(v);
    });
    connect(overlay_, &PreviewOverlay::lightDragged, this, [this](const Eigen::Vector3d& d) {
        if (lights_->rowCount() > 0)
            lights_->setDirection(std::clamp(currentLight_, 0, lights_->rowCount() - 1), d);
    });
    connect(overlay_, &PreviewOverlay::splitChanged, this, [this](double f) {
        split_ = f;
        refresh();
    });
    refresh();
}

void PreviewPanel::switchToCpu(const QString& reason) {
    usingGl_ = false;
    noticeText_ = tr("%1. The preview uses the CPU relighting engine.").arg(reason);
    notice_->setText(noticeText_);
    notice_->show();
    auto* cpu = new CpuPreview(session_, this);
    connect(cpu, &CpuPreview::frameReady, this, [this] {
        updateInfo();
        followDifferenceGain();
        emit frameReady();
    });
    installSurface(cpu);
}

QString PreviewPanel::notice() const {
    return usingGl_ ? QString() : noticeText_;
}

bool PreviewPanel::upToDate() const {
    // A view that needs the normals is not up to date while they are estimated.
    const bool waiting = needsNormals(mode()) && snap_ && !normals() && normalsError_.isEmpty();
    return surface_ && surface_->upToDate() && !waiting;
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

// The scale bar shows the gain of the frame on screen (computed with the frame): redrawn when
// it changed only (an overlay repaint may repaint the surface under it).
void PreviewPanel::followDifferenceGain() {
    const double g = surface_ ? surface_->differenceGain() : 0.0;
    if (overlay_ && g != shownGain_) {
        shownGain_ = g;
        overlay_->update();
    }
}

PreviewView PreviewPanel::view() const {
    return view_;
}

void PreviewPanel::setView(const PreviewView& view) {
    view_ = view;
    if (overlay_)
        overlay_->setView(view); // emits viewChanged when it differs
    if (surface_)
        surface_->setView(view);
}

QRectF PreviewPanel::visibleImageRect() const {
    if (!overlay_ || !surface_)
        return {};
    const auto rects = overlay_->imageRects();
    const QSize image = surface_->imageSize();
    if (rects.empty() || image.isEmpty() || rects[0].isEmpty())
        return {};
    const QRectF& r = rects[0];
    const double sx = image.width() / r.width(), sy = image.height() / r.height();
    return QRectF(QPointF(-r.left() * sx, -r.top() * sy),
                  QSizeF(overlay_->width() * sx, overlay_->height() * sy));
}

void PreviewPanel::setSplit(double split) {
    split_ = std::clamp(split, 0.0, 1.0);
    if (overlay_)
        overlay_->setSplit(split_);
    refresh();
}

const std::vector<Eigen::Vector3d>& PreviewPanel::capturedDirections() const {
    return snap_ && snap_->model ? snap_->model->directions : session_->info().directions;
}

QString PreviewPanel::capturedLabel() const {
    const auto& dirs = capturedDirections();
    if (nearest_ < 0 || size_t(nearest_) >= dirs.size() || lights_->rowCount() == 0)
        return {};
    const int row = std::clamp(currentLight_, 0, lights_->rowCount() - 1);
    const Eigen::Vector3d l = lights_->lights()[size_t(row)].dir.normalized();
    const double angle =
        std::acos(std::clamp(dirs[size_t(nearest_)].normalized().dot(l), -1.0, 1.0)) * 180.0 /
        std::numbers::pi;
    const QStringList& names = session_->info().names;
    const QString name =
        nearest_ < names.size() ? QStringLiteral(" ") + names[nearest_] : QString();
    return tr("Captured #%1%2 · %3° from the light").arg(nearest_).arg(name).arg(angle, 0, 'f', 1);
}

void PreviewPanel::updateOverlay(const PreviewState& s) {
    if (!overlay_)
        return;
    // The lights outside what was captured.
    QStringList outside;
    if (!coverage_.empty())
        for (size_t i = 0; i < s.lights.size(); ++i) {
            const LightCheck c = coverage_.check(s.lights[i].dir);
            if (c.outside)
                outside << tr("light %1: %2").arg(i + 1).arg(QString::fromStdString(c.reason));
        }
    lightWarning_ = outside.isEmpty() ? QString()
                                      : tr("⚠ Outside the captured directions (%1): the relighting "
                                           "extrapolates")
                                            .arg(outside.join(QStringLiteral("; ")));
    OverlayContent c;
    c.mode = s.mode;
    c.originalShown = comparesOriginal(s.mode) && !s.original.isNull();
    c.relitLabel = tr("Relit from the bundle");
    c.capturedLabel = capturedLabel();
    c.warning = lightWarning_;
    if (session_->encodePending())
        c.status = snap_ ? tr("Encoding… showing the previous encode") : tr("Encoding…");
    if (!snap_ && session_->info().hasImages && originals_.contains(nearest_)) {
        c.placeholder = originals_.value(nearest_);
        c.placeholderLabel = tr("%1 (the relit image follows the encode)").arg(capturedLabel());
    }
    overlay_->setContent(c);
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
    if (newModelDirections)
        coverage_ = LightCoverage(snap ? snap->model->directions : session_->info().directions);
    if (newModelDirections) {
        nearest_ = -1;
        if (snap)
            snapLightToSample(); // a new data set: start on a captured direction
    }
    const bool comparable = session_->info().hasImages;
    if (auto* items = qobject_cast<QStandardItemModel*>(modeBox_->model()))
        for (int i = 1; i < items->rowCount(); ++i)
            if (comparesOriginal(PreviewMode(items->item(i)->data(Qt::UserRole).toInt())))
                items->item(i)->setEnabled(comparable);
    if (!comparable && comparesOriginal(mode()))
        setMode(PreviewMode::Relit);
    modeBox_->setToolTip(comparable ? tr("Compare with the captured image nearest to the selected "
                                         "light")
                                    : tr("A bundle has no original images to compare with"));
    updateColorInfo();
    updateNearest();
    refresh();
}

int PreviewPanel::nearestSampleToSelectedLight() const {
    if (lights_->rowCount() == 0)
        return -1;
    const int row = std::clamp(currentLight_, 0, lights_->rowCount() - 1);
    const Eigen::Vector3d d = lights_->lights()[size_t(row)].dir;
    const auto& dirs = capturedDirections();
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
    if (lights_->rowCount() == 0)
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
    s.whiteBalance = whiteBalanceGains();
    s.mode = mode();
    s.specular.exponent = specExponent_->value();
    s.specular.strength = specStrength_->value();
    if (s.mode == PreviewMode::Raking && !s.lights.empty()) {
        // The selected light's azimuth, intensity and colour, low over the surface.
        const int row = std::clamp(currentLight_, 0, int(s.lights.size()) - 1);
        const relume::Light& sel = s.lights[size_t(row)];
        const double azimuth = std::atan2(sel.dir.y(), sel.dir.x()) * 180.0 / std::numbers::pi;
        relume::Light l = relume::rakingLight(elevation_->value(), azimuth, sel.intensity);
        l.color = sel.color;
        s.lights = {l};
    }
    if (needsNormals(s.mode)) {
        ensureNormals();
        s.normals = normals();
    }
    if (comparesOriginal(s.mode) && snap_ && originals_.contains(nearest_)) {
        s.original = originals_.value(nearest_);
        const int row = std::clamp(currentLight_, 0, std::max(0, lights_->rowCount() - 1));
        if (row < lights_->rowCount()) {
            const auto& l = lights_->lights()[size_t(row)];
            s.originalScale = (l.color * l.intensity).cast<float>();
        }
    }
    s.view = view_;
    s.split = split_;
    surface_->setState(s);
    updateOverlay(s);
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
    if (const TileStatus ts = surface_ ? surface_->tileStatus() : TileStatus{}; ts.tiled)
        parts << (ts.wanted ? tr("tiles %1/%2 at full resolution").arg(ts.shown).arg(ts.wanted)
                            : tr("tiled bundle: the overview"));
    if (comparesOriginal(mode()) && !session_->info().hasImages && snap_)
        parts << tr("no original images in a bundle");
    if (needsNormals(mode()) && snap_) {
        if (normalsPending_)
            parts << tr("estimating normals…");
        else if (!normalsError_.isEmpty())
            parts << tr("no normals: %1").arg(normalsError_);
        else if (const auto n = normals())
            parts << tr("normals from %1 lights").arg(n->lightsUsed);
    }
    info_->setText(parts.join(QStringLiteral("  ·  ")));
}

} // namespace relume::ui
