#include "main_window.h"

#include "import/sphere_import_dialog.h"
#include "models/history_model.h"
#include "models/lights_model.h"
#include "models/plane_model.h"
#include "models/stats_model.h"
#include "models/sweep_model.h"
#include "models/tile_model.h"
#include "panels/eigen/eigen_panel.h"
#include "panels/lights/lights_panel.h"
#include "panels/plots/plots_panel.h"
#include "panels/preview/preview_panel.h"
#include "panels/settings/settings_panel.h"
#include "panels/start/start_page.h"
#include "panels/stats/stats_panel.h"
#include "panels/tiles/tile_panel.h"
#include "session/studio_session.h"
#include "util/app_icon.h"
#include "util/app_settings.h"
#include "util/format.h"
#include "util/help.h"
#include "widgets/image_view.h"
#include "widgets/input_warnings_bar.h"

#include <QApplication>
#include <QCloseEvent>
#include <QDockWidget>
#include <QLabel>
#include <QMessageBox>
#include <QProgressBar>
#include <QPushButton>
#include <QRegularExpression>
#include <QScreen>
#include <QScrollArea>
#include <QScrollBar>
#include <QStackedWidget>
#include <QStatusBar>
#include <QTimer>

#include <cstdio>
#include <functional>
#include <utility>

namespace relume::ui {

namespace {
// Calls `fn` once the watched widget's layout changed (its contents grew or shrank).
class LayoutWatcher : public QObject {
public:
    LayoutWatcher(QWidget* watched, std::function<void()> fn)
        : QObject(watched), fn_(std::move(fn)) {
        watched->installEventFilter(this);
    }

protected:
    bool eventFilter(QObject*, QEvent* e) override {
        if (e->type() == QEvent::LayoutRequest)
            QTimer::singleShot(0, this, fn_);
        return false;
    }

private:
    std::function<void()> fn_;
};
} // namespace

MainWindow::MainWindow(QWidget* parent) : QMainWindow(parent) {
    setWindowTitle(tr("Relume Studio"));
    setWindowIcon(appIcon());
    setAcceptDrops(true);
    setDockOptions(AnimatedDocks | AllowTabbedDocks | AllowNestedDocks);
    setObjectName(QStringLiteral("RelumeMainWindow"));

    session_ = new StudioSession(this);
    statsModel_ = new StatsModel(this);
    tileModel_ = new TileModel(this);
    planeModel_ = new PlaneModel(this);
    lightsModel_ = new LightsModel(this);
    sweepModel_ = new SweepModel(this);
    historyModel_ = new HistoryModel(this);
    relume::Light light;
    light.dir = Eigen::Vector3d(0.35, 0.3, 0.89).normalized();
    lightsModel_->setLights({light});

    start_ = new StartPage(this);
    preview_ = new PreviewPanel(session_, lightsModel_, this);
    central_ = new QStackedWidget(this);
    central_->addWidget(start_);
    central_->addWidget(preview_);
    setCentralWidget(central_);

    settings_ = new SettingsPanel(this);
    lightsPanel_ = new LightsPanel(lightsModel_, this);
    eigen_ = new EigenPanel(session_, planeModel_, this);
    tiles_ = new TilePanel(tileModel_, this);
    plots_ = new PlotsPanel(sweepModel_, historyModel_, this);
    stats_ = new StatsPanel(statsModel_, historyModel_, this);
    // The settings panel scrolls rather than squeezes its sliders on a small screen.
    auto* settingsScroll = new QScrollArea(this);
    settingsScroll->setWidget(settings_);
    settingsScroll->setWidgetResizable(true);
    settingsScroll->setFrameShape(QFrame::NoFrame);
    settingsScroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
    settingsScroll->setMinimumWidth(settings_->minimumSizeHint().width() +
                                    settingsScroll->verticalScrollBar()->sizeHint().width() + 4);
    // The inspectors scroll when a short window gives them less than their minimum height (the
    // Lights dock then shares their column), rather than growing the window off the screen; and
    // sideways when a narrow one (1024 wide) gives them less than their minimum width, so that
    // the window keeps the size asked for.
    auto scrolling = [this](QWidget* panel, int minHeight = 120) {
        auto* scroll = new QScrollArea(this);
        scroll->setWidget(panel);
        scroll->setWidgetResizable(true);
        scroll->setFrameShape(QFrame::NoFrame);
        scroll->setHorizontalScrollBarPolicy(Qt::ScrollBarAsNeeded);
        scroll->setMinimumHeight(minHeight);
        scroll->setWhatsThis(panel->whatsThis());
        return scroll;
    };
    addPanel(QStringLiteral("settings"), tr("Compression"), settingsScroll, Qt::LeftDockWidgetArea);
    addPanel(QStringLiteral("lights"), tr("Lights"),
             scrolling(lightsPanel_, lightsPanel_->minimumSizeHint().height()),
             Qt::LeftDockWidgetArea);
    addPanel(QStringLiteral("eigen"), tr("Eigenimages"), scrolling(eigen_),
             Qt::RightDockWidgetArea);
    addPanel(QStringLiteral("tiles"), tr("Tiles"), scrolling(tiles_), Qt::RightDockWidgetArea);
    addPanel(QStringLiteral("plots"), tr("Error plots"), scrolling(plots_),
             Qt::RightDockWidgetArea);
    addPanel(QStringLiteral("stats"), tr("Statistics"), scrolling(stats_), Qt::RightDockWidgetArea);

    summary_ = new QLabel(this);
    summary_->setObjectName(QStringLiteral("summaryLabel"));
    sweepLabel_ = new QLabel(this);
    progress_ = new QProgressBar(this);
    progress_->setRange(0, 1000);
    progress_->setMaximumWidth(220);
    progress_->setTextVisible(true);
    progress_->hide();
    cancel_ = new QPushButton(tr("Cancel"), this);
    cancel_->setToolTip(tr("Stop the running job (Esc)"));
    cancel_->hide();
    statusBar()->addPermanentWidget(sweepLabel_);
    statusBar()->addPermanentWidget(progress_);
    statusBar()->addPermanentWidget(cancel_);
    statusBar()->addPermanentWidget(summary_);
    connect(cancel_, &QPushButton::clicked, session_, &StudioSession::cancel);

    // The figures (a rate control note) may grow the panel: the dock follows.
    new LayoutWatcher(settings_, [this] { fitSettingsDock(); });
    createActions();
    // The window's size first: the default layout depends on it.
    if (!restoreGeometry(AppSettings::windowGeometry())) {
        const QRect avail = screen() ? screen()->availableGeometry() : QRect(0, 0, 1366, 768);
        resize(std::min(avail.width(), std::max(1024, avail.width() * 9 / 10)),
               std::min(avail.height(), std::max(700, avail.height() * 9 / 10)));
    }
    defaultLayout();
    connectSession();

    session_->setSweepsEnabled(AppSettings::sweepsEnabled());
    const auto saved = AppSettings::encodeSettings();
    session_->setRequestedSettings(saved);
    settings_->setSettings(saved);
    const RateGoal goal = AppSettings::rateGoal();
    session_->setRequestedGoal(goal);
    settings_->setRateGoal(goal);
    settings_->setEditable(false, tr("Open a data set to encode it."));
    preview_->setExposure(AppSettings::exposure());
    plots_->setCurrentSettings(saved);
    start_->setRecentFiles(AppSettings::recentFiles());
    updateSummary();

    restoreState(AppSettings::windowState());
    installInputWarnings(this, session_); // after restoreState: hidden until an input warns
}

MainWindow::~MainWindow() = default;

QDockWidget* MainWindow::addPanel(const QString& name, const QString& title, QWidget* panel,
                                  Qt::DockWidgetArea area) {
    auto* dock = new QDockWidget(title, this);
    dock->setObjectName(QStringLiteral("dock_") + name);
    dock->setWidget(panel);
    panel->setWhatsThis(panelWhatsThis(name));
    if (auto* scroll = qobject_cast<QScrollArea*>(panel); scroll && scroll->widget())
        scroll->widget()->setWhatsThis(panel->whatsThis());
    dock->setFeatures(QDockWidget::DockWidgetMovable | QDockWidget::DockWidgetFloatable |
                      QDockWidget::DockWidgetClosable);
    addDockWidget(area, dock);
    docks_.insert(name, dock);
    return dock;
}

void MainWindow::defaultLayout() {
    for (auto* d : docks_)
        d->setFloating(false);
    // The compression controls get their full height. When the lights then keep too little
    // for a usable dome (a short window), they go to the top of the right column instead.
    const int h = std::max(height(), 600);
    const int want = settings_->sizeHint().height() + 30;
    const bool lightsRight = h - want < kLightsDockHeight + 80;
    QDockWidget* lights = docks_[QStringLiteral("lights")];
    addDockWidget(Qt::LeftDockWidgetArea, docks_[QStringLiteral("settings")]);
    QDockWidget* first = docks_[QStringLiteral("eigen")];
    if (lightsRight) {
        addDockWidget(Qt::RightDockWidgetArea, lights);
        splitDockWidget(lights, first, Qt::Vertical);
    } else {
        addDockWidget(Qt::RightDockWidgetArea, first);
        splitDockWidget(docks_[QStringLiteral("settings")], lights, Qt::Vertical);
    }
    for (const char* n : {"tiles", "plots", "stats"})
        tabifyDockWidget(first, docks_[QString::fromLatin1(n)]);
    for (auto* d : docks_)
        d->show();
    first->raise();
    const int w = std::max(width(), 1024);
    resizeDocks({docks_[QStringLiteral("settings")]}, {std::clamp(w / 4, 300, 380)},
                Qt::Horizontal);
    resizeDocks({first}, {std::clamp(w * 9 / 25, 380, 900)}, Qt::Horizontal);
    if (lightsRight)
        resizeDocks({lights, first}, {kLightsDockHeight, std::max(200, h - kLightsDockHeight)},
                    Qt::Vertical);
    else
        resizeDocks({docks_[QStringLiteral("settings")], lights},
                    {std::min(want, h * 3 / 5), std::max(200, h - want)}, Qt::Vertical);
}

void MainWindow::fitSettingsDock() {
    QDockWidget* sd = docks_.value(QStringLiteral("settings"));
    QDockWidget* ld = docks_.value(QStringLiteral("lights"));
    if (!sd || !ld || sd->isFloating() || ld->isFloating() || !sd->isVisible() ||
        !ld->isVisible() || dockWidgetArea(sd) != dockWidgetArea(ld))
        return;
    // The dock's title and the scroll area's frame come on top of the panel's height.
    auto* scroll = qobject_cast<QScrollArea*>(sd->widget());
    if (scroll) // the profile's controls side by side need this width (no horizontal scroll)
        scroll->setMinimumWidth(std::max(scroll->minimumWidth(),
                                         settings_->minimumSizeHint().width() +
                                             scroll->verticalScrollBar()->sizeHint().width() + 4));
    const int overhead = scroll ? sd->height() - scroll->viewport()->height() : 30;
    int need = std::max(settings_->sizeHint().height(), settings_->minimumSizeHint().height());
    if (scroll && settings_->hasHeightForWidth()) // wrapped labels: the height at this width
        need = std::max(need, settings_->heightForWidth(scroll->viewport()->width()));
    const int want = need + std::max(overhead, 0);
    const int spare = ld->height() - ld->minimumSizeHint().height();
    if (qEnvironmentVariableIsSet("RELUME_DEBUG_LAYOUT"))
        std::fprintf(stderr,
                     "layout: compression dock %d, wants %d (panel %d + %d); lights %d, %d spare\n",
                     sd->height(), want, need, overhead, ld->height(), spare);
    if (sd->height() >= want)
        return;
    if (spare <= 0)
        return;
    const int grow = std::min(spare, want - sd->height());
    resizeDocks({sd, ld}, {sd->height() + grow, ld->height() - grow}, Qt::Vertical);
}

bool MainWindow::showView(const QString& name) {
    if (name == QLatin1String("start")) {
        central_->setCurrentWidget(start_);
        return true;
    }
    if (name == QLatin1String("preview")) {
        central_->setCurrentWidget(preview_);
        return true;
    }
    auto it = docks_.find(name);
    if (it == docks_.end())
        return false;
    (*it)->show();
    (*it)->raise();
    return true;
}

void MainWindow::connectSession() {
    connect(settings_, &SettingsPanel::settingsChanged, this, &MainWindow::onSettingsChanged);
    connect(stats_, &StatsPanel::applySettings, this, [this](const relume::EncodeSettings& s) {
        // Exactly these settings: the sliders, not a target.
        RateGoal manual = settings_->rateGoal();
        manual.mode = RateMode::Manual;
        settings_->setRateGoal(manual);
        settings_->setSettings(s);
        onSettingsChanged(s);
    });
    connect(lightsPanel_, &LightsPanel::currentLightChanged, preview_,
            &PreviewPanel::setCurrentLight);
    connect(preview_, &PreviewPanel::exposureChanged, this, &AppSettings::setExposure);
    connect(preview_, &PreviewPanel::viewChanged, this, &MainWindow::followPreviewView);
    connect(start_, &StartPage::openFileRequested, this, &MainWindow::openDialog);
    connect(start_, &StartPage::openFolderRequested, this, &MainWindow::openFolderDialog);
    connect(start_, &StartPage::openSampleRequested, this, &MainWindow::openSample);
    connect(start_, &StartPage::openPathRequested, this, &MainWindow::openPath);
    connect(start_, &StartPage::helpRequested, this, &MainWindow::showGettingStarted);
    connect(lightsModel_, &LightsModel::inputRejected, this,
            [this](const QString& message) { statusBar()->showMessage(message, 10000); });

    // What was open stays on show until the new source has loaded (onOpened): a source that
    // fails to open leaves the window as it was.
    connect(session_, &StudioSession::opening, this, [this](const QString& source) {
        statusBar()->showMessage(tr("Opening %1…").arg(source));
        lastError_.clear();
        updateSummary();
    });
    connect(session_, &StudioSession::opened, this, &MainWindow::onOpened);
    connect(session_, &StudioSession::encodeStarted, this,
            [this] { settings_->setEncoding(true); });
    connect(session_, &StudioSession::encoded, this, &MainWindow::onEncoded);
    connect(session_, &StudioSession::historyAdded, historyModel_, &HistoryModel::add);
    connect(session_, &StudioSession::sweepPointReady, sweepModel_, &SweepModel::addPoint);
    connect(session_, &StudioSession::sweepProgress, this, [this](int done, int total) {
        plots_->setSweepProgress(done, total);
        sweepLabel_->setText(
            done < total ? tr("Error plots: %1 of %2 background encodes").arg(done).arg(total)
                         : QString());
    });
    connect(session_, &StudioSession::failed, this, &MainWindow::showError);
    connect(session_, &StudioSession::progressed, this, [this](const QString& stage, double f) {
        progress_->setValue(int(f * 1000));
        progress_->setFormat(QStringLiteral("%1 %p%").arg(stage));
    });
    connect(session_, &StudioSession::busyChanged, this, [this](bool busy) {
        progress_->setVisible(busy);
        cancel_->setVisible(busy);
        if (!busy)
            progress_->setValue(0);
    });
}

void MainWindow::onOpened(const DataInfo& info) {
    panelsPending_.reset(); // a snapshot of what was open before
    statsModel_->clear();
    sweepModel_->clear();
    historyModel_->clear();
    tileModel_->setSnapshot(nullptr);
    planeModel_->setSnapshot(nullptr);
    settings_->clearFigures();
    settings_->setInputFileBytes(info.fileBytes);
    plots_->setHasImages(info.hasImages);
    setWindowTitle(tr("%1 — Relume Studio").arg(info.title));
    central_->setCurrentWidget(preview_);
    lightsPanel_->setSamples(info.directions);
    settings_->setMaxK(session_->maxK());
    settings_->setEditable(info.hasImages, info.hasImages
                                               ? QString()
                                               : tr("A bundle holds no source images: it can be "
                                                    "inspected and relit but not re-encoded."));
    if (info.hasImages) {
        settings_->setSettings(session_->requestedSettings());
        plots_->setCurrentSettings(session_->requestedSettings());
    }
    fitSettingsDock();
    updateSummary();
    // The recent files (written to the settings file) and the message: about 4 ms of the GUI
    // thread. An opened bundle's come with its panels, after its first frame (the frame waited
    // for them); a data set's after this event.
    auto note = [this, info] {
        if (!info.source.isEmpty() && info.source != QLatin1String("sample")) {
            AppSettings::addRecentFile(info.source);
            updateRecentMenu();
            start_->setRecentFiles(AppSettings::recentFiles());
        }
        statusBar()->showMessage(tr("Opened %1: %2 × %3, %4 images (%5)")
                                     .arg(info.title)
                                     .arg(info.width)
                                     .arg(info.height)
                                     .arg(info.count)
                                     .arg(formatSeconds(info.loadSeconds)),
                                 8000);
    };
    if (info.fromBundle)
        openedNote_ = note;
    else
        QTimer::singleShot(0, this, note);
}

void MainWindow::onEncoded(const SnapshotPtr& snap) {
    if (snap && snap->fromBundle && !preview_->upToDate()) {
        // An opened bundle: its first relit frame is being made; the panels follow it.
        panelsPending_ = snap;
        // After the frame's paint: a zero timer runs once the posted paint events are done.
        if (!panelsAfterFrame_)
            panelsAfterFrame_ = connect(preview_, &PreviewPanel::frameReady, this, [this] {
                QTimer::singleShot(0, this, &MainWindow::showPendingInPanels);
            });
        QTimer::singleShot(kPanelsFallbackMs, this, [this, serial = ++panelsSerial_] {
            if (serial == panelsSerial_) // not a later snapshot's wait
                showPendingInPanels();
        });
        return;
    }
    panelsPending_.reset();
    showInPanels(snap);
}

void MainWindow::showPendingInPanels() {
    if (panelsAfterFrame_) {
        disconnect(panelsAfterFrame_);
        panelsAfterFrame_ = {};
    }
    if (!panelsPending_)
        return;
    const SnapshotPtr snap = std::exchange(panelsPending_, nullptr);
    if (snap == session_->current()) // not replaced or closed meanwhile
        showInPanels(snap);
}

void MainWindow::showInPanels(const SnapshotPtr& snap) {
    if (openedNote_)
        std::exchange(openedNote_, nullptr)();
    statsModel_->setData(session_->info(), snap);
    tileModel_->setSnapshot(snap);
    planeModel_->setSnapshot(snap);
    settings_->showSnapshot(snap);
    if (snap->fromBundle) {
        settings_->setMaxK(snap->settings.k);
        settings_->setSettings(snap->settings);
        fitSettingsDock();
    }
    // Rate control chose the quality or the rates: the disabled sliders show them (unless the
    // user has asked for something newer meanwhile).
    if (snap->rateControl.used && !session_->encodePending()) {
        settings_->setSettings(snap->settings);
        plots_->setCurrentSettings(snap->settings);
    }
    followPreviewView(); // the views got new images: back to the preview's view
    updateSummary();
    emit panelsShown();
}

void MainWindow::followPreviewView() {
    const bool fit = preview_->view().fit();
    const QRectF shown = preview_->visibleImageRect();
    for (ImageView* v : {eigen_->imageView(), tiles_->imageView()}) {
        if (v->image().isNull())
            continue;
        if (!fit && !shown.isEmpty())
            v->showImageRect(shown);
        else if (v->following()) // back to fit with the preview (a view zoomed by hand stays)
            v->fitToWindow();
    }
}

void MainWindow::onSettingsChanged(const relume::EncodeSettings& s) {
    const RateGoal goal = settings_->rateGoal();
    AppSettings::setEncodeSettings(s);
    AppSettings::setRateGoal(goal);
    plots_->setCurrentSettings(s);
    fitSettingsDock();
    session_->requestEncode(s, goal);
}

void MainWindow::updateSummary() {
    const auto snap = session_->current();
    if (!snap) {
        summary_->setText(session_->isOpen() ? tr("encoding…") : tr("nothing open"));
        return;
    }
    const auto& st = snap->stats();
    summary_->setText(tr("<b>%1</b> · <b>%2</b> · PSNR <b>%3</b>")
                          .arg(formatBytes(st.bundleBytes), formatRatio(st.ratio),
                               snap->evaluated() ? formatDb(snap->psnr()) : tr("n/a")));
}

void MainWindow::showError(const QString& what, const QString& message) {
    lastError_ = QStringLiteral("%1: %2").arg(what, message);
    statusBar()->showMessage(lastError_, 15000);
    emit errorOccurred(lastError_);
    if (quiet_)
        return;
    auto* box = new QMessageBox(QMessageBox::Warning, what, message, QMessageBox::Ok, this);
    box->setAttribute(Qt::WA_DeleteOnClose);
    box->open(); // not exec(): the event loop (and the worker's results) keep running
}

bool MainWindow::ready() const {
    return session_->isOpen() && !session_->loading() && !session_->encodePending() &&
           session_->current() != nullptr && preview_->upToDate() && !panelsPending_;
}

void MainWindow::openPath(const QString& path) {
    if (path == QLatin1String("sample")) {
        openSample(128, 128, 10, 12);
        return;
    }
    // sample:WxH:PxQ, e.g. sample:512x512:30x40 (the paper's first set).
    static const QRegularExpression spec(QStringLiteral("^sample:(\\d+)x(\\d+):(\\d+)x(\\d+)$"));
    const auto m = spec.match(path);
    if (m.hasMatch()) {
        const int w = m.captured(1).toInt(), h = m.captured(2).toInt();
        const int p = m.captured(3).toInt(), q = m.captured(4).toInt();
        if (w >= 16 && h >= 16 && w <= 4096 && h <= 4096 && p >= 2 && q >= 2 && p * q <= 4096) {
            openSample(w, h, p, q);
            return;
        }
        showError(tr("Opening"), tr("%1: the sample scene takes 16..4096 pixels a side and at "
                                    "most 4096 lights")
                                     .arg(path));
        return;
    }
    if (!quiet_ && offerSphereImport(this, path, [this](const QString& lp) { openPath(lp); }))
        return; // a folder of images without a light file: lights from a sphere
    session_->openPath(path);
}

void MainWindow::openSample(int width, int height, int thetas, int phis) {
    session_->openSample(width, height, thetas, phis);
}

void MainWindow::closeEvent(QCloseEvent* e) {
    AppSettings::setWindow(saveGeometry(), saveState());
    session_->cancel();
    e->accept();
}

} // namespace relume::ui
