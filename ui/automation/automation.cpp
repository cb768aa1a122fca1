#include "automation/automation.h"

#include "export/exporter.h"
#include "main_window.h"
#include "models/lights_model.h"
#include "panels/eigen/eigen_panel.h"
#include "panels/preview/preview_panel.h"
#include "panels/settings/settings_panel.h"
#include "panels/tiles/tile_panel.h"
#include "session/studio_session.h"
#include "util/format.h"
#include "util/light_text.h"

#include "relume/color.h"

#include <QDateTime>
#include <QDockWidget>
#include <QTextStream>

#include <cstdio>

namespace relume::ui {

AutomationRunner::AutomationRunner(MainWindow* window, AutomationOptions options, QObject* parent)
    : QObject(parent), window_(window), options_(std::move(options)) {
    poll_.setInterval(100);
    connect(&poll_, &QTimer::timeout, this, &AutomationRunner::poll);
    connect(window_, &MainWindow::errorOccurred, this, [this](const QString& message) {
        std::fprintf(stderr, "relume: %s\n", qPrintable(message));
        if (!window_->session()->isOpen()) { // opening failed: nothing will become ready
            poll_.stop();
            if (!options_.screenshot.isEmpty())
                capture(options_.screenshot);
            if (options_.quit)
                emit finished(1);
        }
    });
}

QString parseSettingsOption(const QString& text, relume::EncodeSettings& s) {
    const QStringList parts = text.split(QLatin1Char(','), Qt::SkipEmptyParts);
    // The profile first, wherever it is written: profile=paper brings k 9 and a fixed rank (as
    // relume-cli's --profile paper does) unless the list sets them too.
    for (const QString& part : parts) {
        if (part.section(QLatin1Char('='), 0, 0).trimmed() != QLatin1String("profile"))
            continue;
        relume::Profile p;
        if (!relume::parseProfile(part.section(QLatin1Char('='), 1).trimmed().toStdString(), p))
            return QStringLiteral("--settings: cannot read '%1' (profile=rd or profile=paper)")
                .arg(part);
        if (p != s.profile) {
            s.profile = p;
            if (p == relume::Profile::Paper) {
                s.k = 9;
                s.rank = relume::RankMode::Fixed;
                s.split.reset();
            } else {
                s.k = relume::EncodeSettings{}.k;
                s.rank = relume::RankMode::Adaptive;
                s.color = relume::ColorMode::Mixed;
            }
        }
    }
    for (const QString& part : parts) {
        const QString key = part.section(QLatin1Char('='), 0, 0).trimmed();
        const QString value = part.section(QLatin1Char('='), 1).trimmed();
        bool ok = true;
        if (key == QLatin1String("profile"))
            continue; // read above
        if (key == QLatin1String("quality"))
            s.quality = value.toDouble(&ok);
        else if (key == QLatin1String("domain") && value == QLatin1String("auto"))
            s.domain.reset();
        else if (key == QLatin1String("domain")) {
            relume::CodedDomain d;
            ok = relume::parseCodedDomain(value.toLatin1().constData(), d);
            if (ok)
                s.domain = d;
        } else if (key == QLatin1String("k"))
            s.k = value.toInt(&ok);
        else if (key == QLatin1String("rb"))
            s.rates.eigen = value.toDouble(&ok);
        else if (key == QLatin1String("ra"))
            s.rates.coeff = value.toDouble(&ok);
        else if (key == QLatin1String("mean"))
            s.rates.mean = value.toDouble(&ok);
        else if (key == QLatin1String("block"))
            s.block = value.toInt(&ok);
        else if (key == QLatin1String("color") && value == QLatin1String("mixed"))
            s.color = relume::ColorMode::Mixed;
        else if (key == QLatin1String("color") && value == QLatin1String("separated"))
            s.color = relume::ColorMode::Separated;
        else if (key == QLatin1String("rank"))
            ok = relume::parseRankMode(value.toStdString(), s.rank);
        else if (key == QLatin1String("split")) {
            relume::RateSplit split;
            ok = relume::parseRateSplit(value.toStdString(), split);
            if (ok)
                s.split = split;
        } else
            ok = false;
        if (!ok)
            return QStringLiteral("--settings: cannot read '%1'").arg(part);
    }
    const auto st = relume::validateSettings(s);
    return st ? QString() : QStringLiteral("--settings: ") + QString::fromStdString(st.message());
}

QString parseTargetOption(const QString& text, RateGoal& goal) {
    const QString key = text.section(QLatin1Char('='), 0, 0).trimmed();
    QString value = text.section(QLatin1Char('='), 1).trimmed();
    bool ok = false;
    if (key == QLatin1String("manual")) {
        goal.mode = RateMode::Manual;
        return {};
    }
    if (key == QLatin1String("psnr")) {
        const double db = value.toDouble(&ok);
        if (ok && db >= 15 && db <= 70) {
            goal.mode = RateMode::TargetPsnr;
            goal.psnr = db;
            return {};
        }
    } else if (key == QLatin1String("size")) {
        double unit = 1;
        if (value.endsWith(QLatin1Char('K'), Qt::CaseInsensitive))
            unit = 1e3;
        else if (value.endsWith(QLatin1Char('M'), Qt::CaseInsensitive))
            unit = 1e6;
        if (unit > 1)
            value.chop(1);
        const double bytes = value.toDouble(&ok) * unit;
        if (ok && bytes >= 100) {
            goal.mode = RateMode::TargetSize;
            goal.bytes = bytes;
            return {};
        }
    }
    return QStringLiteral("--target: cannot read '%1' (psnr=DB with 15..70 dB, size=BYTES[K|M], "
                          "or manual)")
        .arg(text);
}

void AutomationRunner::start() {
    connect(window_->session(), &StudioSession::progressed, this,
            [this](const QString& stage, double f) {
                stage_ = stage;
                fraction_ = f;
            });
    startedMs_ = QDateTime::currentMSecsSinceEpoch();
    window_->setQuiet(true);
    if (!options_.settings.isEmpty()) {
        relume::EncodeSettings s = window_->session()->requestedSettings();
        const QString err = parseSettingsOption(options_.settings, s);
        if (!err.isEmpty()) {
            std::fprintf(stderr, "relume: %s\n", qPrintable(err));
            emit finished(64);
            return;
        }
        window_->session()->setRequestedSettings(s);
        window_->settingsPanel()->setSettings(s);
    }
    if (!options_.target.isEmpty()) {
        RateGoal g = window_->session()->requestedGoal();
        const QString err = parseTargetOption(options_.target, g);
        if (!err.isEmpty()) {
            std::fprintf(stderr, "relume: %s\n", qPrintable(err));
            emit finished(64);
            return;
        }
        window_->session()->setRequestedGoal(g);
        window_->settingsPanel()->setRateGoal(g);
    }
    if (!options_.open.isEmpty())
        window_->openPath(options_.open);
    poll_.start();
}

void AutomationRunner::applyViewOptions() {
    if (!options_.lights.isEmpty()) {
        std::vector<relume::Light> lights;
        for (const QString& text : options_.lights.split(QLatin1Char(';'), Qt::SkipEmptyParts)) {
            relume::Light l;
            QString error;
            if (parseStudioLight(text, l, error))
                lights.push_back(l);
            else
                std::fprintf(stderr, "relume: --lights: %s\n", qPrintable(error));
        }
        if (!lights.empty())
            window_->lightsModel()->setLights(lights);
    }
    if (!options_.view.isEmpty() && !window_->showView(options_.view))
        std::fprintf(stderr, "relume: unknown view '%s'\n", qPrintable(options_.view));
    auto* preview = window_->previewPanel();
    if (options_.previewMode == QLatin1String("side"))
        preview->setMode(PreviewMode::SideBySide);
    else if (options_.previewMode == QLatin1String("split"))
        preview->setMode(PreviewMode::Split);
    else if (options_.previewMode == QLatin1String("diff"))
        preview->setMode(PreviewMode::Difference);
    else if (options_.previewMode == QLatin1String("normals"))
        preview->setMode(PreviewMode::Normals);
    else if (options_.previewMode == QLatin1String("specular"))
        preview->setMode(PreviewMode::Specular);
    else if (options_.previewMode == QLatin1String("raking"))
        preview->setMode(PreviewMode::Raking);
    auto* eigen = window_->eigenPanel();
    if (options_.plane >= 0)
        eigen->selectPlane(options_.plane);
    if (options_.compare == QLatin1String("before"))
        eigen->setCompare(EigenPanel::Compare::Before);
    else if (options_.compare == QLatin1String("side"))
        eigen->setCompare(EigenPanel::Compare::SideBySide);
    else if (options_.compare == QLatin1String("diff"))
        eigen->setCompare(EigenPanel::Compare::Difference);
    auto* tiles = window_->tilePanel();
    if (options_.overlay == QLatin1String("none"))
        tiles->setOverlay(TilePanel::Overlay::None);
    else if (options_.overlay == QLatin1String("bytes"))
        tiles->setOverlay(TilePanel::Overlay::Bytes);
    else if (options_.overlay == QLatin1String("rank"))
        tiles->setOverlay(TilePanel::Overlay::Rank);
    if (options_.tile >= 0)
        tiles->selectTile(options_.tile);
}

bool AutomationRunner::conditionsMet() const {
    if (!window_->ready())
        return false;
    auto* session = window_->session();
    if (options_.waitSweeps && !session->sweepsComplete())
        return false;
    // A tiled bundle: the screenshot shows the tiles the view wants, not the overview alone.
    if (const PreviewSurface* surface = window_->previewPanel()->surface();
        surface && !surface->tileStatus().complete())
        return false;
    if (!options_.compare.isEmpty() && options_.compare != QLatin1String("after") &&
        session->info().hasImages && window_->eigenPanel()->comparePsnr() <= 0)
        return false;
    return true;
}

void AutomationRunner::poll() {
    const qint64 elapsed = QDateTime::currentMSecsSinceEpoch() - startedMs_;
    if (elapsed > qint64(options_.timeoutSeconds) * 1000) {
        poll_.stop();
        std::fprintf(stderr, "relume: timed out after %d s waiting for the encode and preview\n",
                     options_.timeoutSeconds);
        if (!options_.screenshot.isEmpty())
            capture(options_.screenshot);
        if (options_.quit)
            emit finished(2);
        return;
    }
    if (options_.open.isEmpty()) {
        // Nothing to open: the start page, once it has been painted.
        if (++stableTicks_ < 4)
            return;
        poll_.stop();
        if (!options_.view.isEmpty())
            window_->showView(options_.view);
        if (!options_.screenshot.isEmpty())
            capture(options_.screenshot);
        if (options_.quit)
            emit finished(0);
        return;
    }
    if (!busyTaken_ && !options_.busyShot.isEmpty() && window_->session()->encodePending() &&
        stage_ != QLatin1String("open") && stage_ != QLatin1String("render sample") &&
        fraction_ > 0.2 && fraction_ < 0.9) {
        busyTaken_ = true;
        capture(options_.busyShot);
    }
    if (!window_->ready()) {
        stableTicks_ = 0;
        return;
    }
    if (!viewApplied_) {
        viewApplied_ = true;
        applyViewOptions();
        stableTicks_ = 0;
        return;
    }
    // Ready for a few ticks in a row: the panels have repainted.
    if (!conditionsMet()) {
        stableTicks_ = 0;
        return;
    }
    if (++stableTicks_ < 4)
        return;
    poll_.stop();
    const auto snap = window_->session()->current();
    std::printf(
        "relume: %s: %s, bundle %s, ratio %s, PSNR %s, preview %s\n",
        qPrintable(window_->session()->info().title),
        qPrintable(describeSettings(snap->settings, snap->model ? snap->model->layout.block : 0)),
        qPrintable(formatBytes(snap->stats().bundleBytes)),
        qPrintable(formatRatio(snap->stats().ratio)),
        qPrintable(snap->evaluated() ? formatDb(snap->psnr()) : QStringLiteral("n/a")),
        qPrintable(window_->previewPanel()->usingGl() ? QStringLiteral("OpenGL")
                                                      : QStringLiteral("CPU")));
    if (!options_.screenshot.isEmpty())
        capture(options_.screenshot);
    std::fflush(stdout);
    if (options_.quit)
        emit finished(0);
}

void AutomationRunner::capture(const QString& path) {
    if (qEnvironmentVariableIsSet("RELUME_DEBUG_LAYOUT")) {
        // Which panel keeps the window from fitting the screen.
        const QSize m = window_->minimumSizeHint();
        std::fprintf(stderr, "layout: window %dx%d, minimum %dx%d\n", window_->width(),
                     window_->height(), m.width(), m.height());
        const QSize cm = window_->centralWidget()->minimumSizeHint();
        std::fprintf(stderr, "layout: central minimum %dx%d\n", cm.width(), cm.height());
        for (auto* d : window_->findChildren<QDockWidget*>()) {
            const QSize dm = d->minimumSizeHint();
            std::fprintf(stderr, "layout: %s %dx%d, minimum %dx%d\n", qPrintable(d->objectName()),
                         d->width(), d->height(), dm.width(), dm.height());
        }
    }
    const QImage shot = window_->grab().toImage();
    const QString err = saveImageAtomic(shot, path);
    if (err.isEmpty())
        std::printf("relume: screenshot %s (%dx%d)\n", qPrintable(path), shot.width(),
                    shot.height());
    else
        std::fprintf(stderr, "relume: %s\n", qPrintable(err));
}

} // namespace relume::ui
