// Menus, shortcuts, file dialogs, drag and drop and the export commands of the main window.
#include "main_window.h"

#include "export/exporter.h"
#include "export/web_export_dialog.h"
#include "import/sphere_import_dialog.h"
#include "models/history_model.h"
#include "models/plane_model.h"
#include "models/sweep_model.h"
#include "models/tile_model.h"
#include "panels/eigen/eigen_panel.h"
#include "panels/plots/plots_panel.h"
#include "panels/preview/gl_preview.h"
#include "panels/preview/preview_panel.h"
#include "panels/tiles/tile_panel.h"
#include "render/gl_probe.h"
#include "session/studio_session.h"
#include "session/tile_streamer.h"
#include "util/app_settings.h"
#include "util/format.h"
#include "util/help.h"
#include "widgets/coefficient_map.h"
#include "widgets/plot_widget.h"

#include <QAction>
#include <QApplication>
#include <QDir>
#include <QDockWidget>
#include <QDragEnterEvent>
#include <QDropEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QMenuBar>
#include <QMessageBox>
#include <QMimeData>
#include <QPointer>
#include <QStatusBar>
#include <QThreadPool>
#include <QToolButton>
#include <QWhatsThis>

namespace relume::ui {

static QString stemOf(const DataInfo& info);

void MainWindow::createActions() {
    QMenu* file = menuBar()->addMenu(tr("&File"));
    QAction* open = file->addAction(tr("&Open…"), this, &MainWindow::openDialog);
    open->setShortcut(QKeySequence::Open);
    file->addAction(tr("Open &Folder…"), QKeySequence(tr("Ctrl+Shift+O")), this,
                    &MainWindow::openFolderDialog);
    file->addAction(tr("Open &Sample Scene"), this, [this] { openSample(128, 128, 10, 12); });
    file->addAction(tr("&Lights from Sphere…"), this, [this] {
        sphereImportFromFileDialog(this, [this](const QString& lp) { openPath(lp); });
    });
    recentMenu_ = file->addMenu(tr("Open &Recent"));
    updateRecentMenu();
    file->addSeparator();
    QAction* save = file->addAction(tr("&Save Bundle…"), this, &MainWindow::saveBundleDialog);
    save->setShortcut(QKeySequence::Save);
    QMenu* exp = file->addMenu(tr("&Export"));
    exp->addAction(tr("&Eigenimages…"), this, &MainWindow::exportEigenimagesDialog);
    exp->addAction(tr("Error &Maps…"), this, &MainWindow::exportErrorMapsDialog);
    exp->addAction(tr("&Plots…"), this, &MainWindow::exportPlotsDialog);
    exp->addAction(tr("P&review Image…"), this, &MainWindow::exportPreviewDialog);
    exp->addAction(tr("&Report (JSON)…"), QKeySequence(tr("Ctrl+E")), this,
                   &MainWindow::exportReportDialog);
    file->addAction(tr("Export for &Web Viewers…"), this, [this] {
        const auto snap = session_->current();
        const QString tiled =
            snap && snap->tiled ? QString::fromStdString(snap->tiled->path()) : QString();
        if (!openWebExportDialog(this, snap ? snap->model : nullptr, stemOf(session_->info()),
                                 tiled))
            showError(tr("Export"), tr("Nothing has been encoded yet."));
    });
    file->addSeparator();
    QAction* quit = file->addAction(tr("&Quit"), this, &QWidget::close);
    quit->setShortcut(QKeySequence::Quit);

    QMenu* encode = menuBar()->addMenu(tr("&Encode"));
    QAction* cancel =
        encode->addAction(tr("&Cancel Running Job"), session_, &StudioSession::cancel);
    cancel->setShortcut(QKeySequence(Qt::Key_Escape));
    QAction* sweeps = encode->addAction(tr("&Background Sweeps for the Plots"));
    sweeps->setCheckable(true);
    sweeps->setChecked(AppSettings::sweepsEnabled());
    connect(sweeps, &QAction::toggled, this, [this](bool on) {
        AppSettings::setSweepsEnabled(on);
        session_->setSweepsEnabled(on);
    });

    viewMenu_ = menuBar()->addMenu(tr("&View"));
    const std::pair<const char*, const char*> order[] = {
        {"settings", "Ctrl+1"}, {"lights", "Ctrl+2"}, {"eigen", "Ctrl+3"},
        {"tiles", "Ctrl+4"},    {"plots", "Ctrl+5"},  {"stats", "Ctrl+6"}};
    for (auto [name, key] : order) {
        QAction* a = docks_[QString::fromLatin1(name)]->toggleViewAction();
        a->setShortcut(QKeySequence(QString::fromLatin1(key)));
        viewMenu_->addAction(a);
    }
    viewMenu_->addSeparator();
    // The tile grid over the eigenimage and tile views: remembered (in the scratch scope of an
    // automation run, for that run only); each panel's Grid button toggles it too.
    tileGridAction_ = viewMenu_->addAction(tr("Tile &Grid"));
    tileGridAction_->setObjectName(QStringLiteral("tileGridAction"));
    tileGridAction_->setCheckable(true);
    tileGridAction_->setShortcut(QKeySequence(tr("Ctrl+G")));
    tileGridAction_->setToolTip(tr("Draw the tile grid over the eigenimages and the tiles"));
    connect(tileGridAction_, &QAction::toggled, this, [this](bool on) {
        tiles_->setGridShown(on);
        eigen_->setGridShown(on);
        AppSettings::setTileGridShown(on);
    });
    for (QToolButton* b : {tiles_->gridButton(), eigen_->gridButton()})
        connect(b, &QToolButton::toggled, tileGridAction_, &QAction::setChecked);
    const bool grid = AppSettings::tileGridShown();
    tileGridAction_->setChecked(grid);
    tiles_->setGridShown(grid);
    eigen_->setGridShown(grid);
    viewMenu_->addSeparator();
    viewMenu_->addAction(tr("&Start Page"), this, [this] { showView(QStringLiteral("start")); });
    viewMenu_->addAction(tr("&Preview"), this, [this] { showView(QStringLiteral("preview")); });
    viewMenu_->addAction(tr("&Reset Layout"), this, &MainWindow::defaultLayout);
    QAction* full = viewMenu_->addAction(tr("&Full Screen"));
    full->setShortcut(QKeySequence::FullScreen);
    full->setCheckable(true);
    connect(full, &QAction::toggled, this,
            [this](bool on) { on ? showFullScreen() : showNormal(); });

    QMenu* help = menuBar()->addMenu(tr("&Help"));
    help->addAction(tr("&Getting started"), this, &MainWindow::showGettingStarted);
    help->addAction(QWhatsThis::createAction(this));
    help->addSeparator();
    help->addAction(tr("&About Relume Studio"), this, &MainWindow::about);
    help->addAction(tr("About &Qt"), qApp, &QApplication::aboutQt);
}

void MainWindow::updateRecentMenu() {
    if (!recentMenu_)
        return;
    recentMenu_->clear();
    const QStringList files = AppSettings::recentFiles();
    for (const QString& f : files)
        recentMenu_->addAction(QFileInfo(f).fileName() + QStringLiteral("  (") + f +
                                   QStringLiteral(")"),
                               this, [this, f] { openPath(f); });
    recentMenu_->setEnabled(!files.isEmpty());
}

void MainWindow::openDialog() {
    const QString path = QFileDialog::getOpenFileName(
        this, tr("Open a data set or bundle"), AppSettings::lastFolder(),
        tr("Relume inputs (*.lp *.relume);;Light files (*.lp);;Bundles (*.relume);;All files (*)"));
    if (path.isEmpty())
        return;
    AppSettings::setLastFolder(QFileInfo(path).absolutePath());
    openPath(path);
}

void MainWindow::openFolderDialog() {
    const QString dir = QFileDialog::getExistingDirectory(this, tr("Open a folder holding a .lp"),
                                                          AppSettings::lastFolder());
    if (dir.isEmpty())
        return;
    AppSettings::setLastFolder(dir);
    openPath(dir);
}

void MainWindow::dragEnterEvent(QDragEnterEvent* e) {
    if (e->mimeData()->hasUrls() && !e->mimeData()->urls().isEmpty() &&
        e->mimeData()->urls().first().isLocalFile())
        e->acceptProposedAction();
}

void MainWindow::dropEvent(QDropEvent* e) {
    const auto urls = e->mimeData()->urls();
    if (urls.isEmpty() || !urls.first().isLocalFile())
        return;
    e->acceptProposedAction();
    openPath(urls.first().toLocalFile());
}

QString MainWindow::askSavePath(const QString& title, const QString& name, const QString& filter) {
    const QString path = QFileDialog::getSaveFileName(
        this, title, QDir(AppSettings::lastFolder()).filePath(name), filter);
    if (!path.isEmpty())
        AppSettings::setLastFolder(QFileInfo(path).absolutePath());
    return path;
}

QString MainWindow::askFolder(const QString& title) {
    const QString dir = QFileDialog::getExistingDirectory(this, title, AppSettings::lastFolder());
    if (!dir.isEmpty())
        AppSettings::setLastFolder(dir);
    return dir;
}

void MainWindow::reportWrite(const QString& what, const QStringList& errors, const QString& where) {
    if (errors.isEmpty())
        statusBar()->showMessage(tr("%1 written to %2").arg(what, where), 8000);
    else
        showError(tr("Export"), errors.join(QLatin1Char('\n')));
}

static QString stemOf(const DataInfo& info) {
    const QString base = QFileInfo(info.source).completeBaseName();
    return base.isEmpty() || info.source == QLatin1String("sample") ? QStringLiteral("sample")
                                                                    : base;
}

void MainWindow::saveBundleDialog() {
    const auto snap = session_->current();
    if (!snap)
        return showError(tr("Save bundle"), tr("Nothing has been encoded yet."));
    const QString path = askSavePath(tr("Save the compressed bundle"),
                                     stemOf(session_->info()) + QStringLiteral(".relume"),
                                     tr("Relume bundles (*.relume)"));
    if (path.isEmpty())
        return;
    if (snap->tiled) { // a tiled bundle open from its file: a copy of it (on a pool thread)
        const uint64_t bytes = snap->tiled->index().fileBytes;
        statusBar()->showMessage(tr("Saving the tiled bundle to %1…").arg(path));
        QPointer<MainWindow> self(this);
        QThreadPool::globalInstance()->start([self, snap, path, bytes] {
            const QString err = saveBundle(*snap, path);
            QMetaObject::invokeMethod(
                qApp,
                [self, err, path, bytes] {
                    if (self)
                        self->reportWrite(tr("Tiled bundle (%1)").arg(formatBytes(bytes)),
                                          err.isEmpty() ? QStringList() : QStringList{err}, path);
                },
                Qt::QueuedConnection);
        });
        return;
    }
    const QString err = saveBundle(*snap, path);
    reportWrite(tr("Bundle (%1)").arg(formatBytes(snap->stats().bundleBytes)),
                err.isEmpty() ? QStringList() : QStringList{err}, path);
}

void MainWindow::exportEigenimagesDialog() {
    if (!session_->current())
        return showError(tr("Export"), tr("Nothing has been encoded yet."));
    const QString dir = askFolder(tr("Folder for the eigenimages"));
    if (dir.isEmpty())
        return;
    QStringList errors;
    for (int row = 0; row < planeModel_->rowCount(); ++row) {
        const PlaneSummary* p = planeModel_->plane(row);
        const QString name = p->mean ? QStringLiteral("mean_%1.png").arg(channelName(p->channel))
                                     : QStringLiteral("eigen_%1_%2.png")
                                           .arg(p->order + 1, 2, 10, QLatin1Char('0'))
                                           .arg(channelName(p->channel));
        const QString err = saveImageAtomic(eigen_->planeImage(row), QDir(dir).filePath(name));
        if (!err.isEmpty())
            errors << err;
    }
    reportWrite(tr("%1 eigenimage planes").arg(planeModel_->rowCount()), errors, dir);
}

void MainWindow::exportErrorMapsDialog() {
    const auto snap = session_->current();
    if (!snap)
        return showError(tr("Export"), tr("Nothing has been encoded yet."));
    const QString dir = askFolder(tr("Folder for the error maps"));
    if (dir.isEmpty())
        return;
    const auto& L = snap->model->layout;
    QStringList errors;
    for (auto [o, name] : {std::pair{TilePanel::Overlay::Error, "error_per_tile.png"},
                           std::pair{TilePanel::Overlay::Bytes, "bytes_per_tile.png"}}) {
        const QImage map = tileMapToImage(tiles_->heatMapImage(o), L.block, L.width, L.height);
        if (map.isNull())
            continue; // no per-tile error for a bundle
        const QString err = saveImageAtomic(map, QDir(dir).filePath(QString::fromLatin1(name)));
        if (!err.isEmpty())
            errors << err;
    }
    reportWrite(tr("Error maps"), errors, dir);
}

void MainWindow::exportPlotsDialog() {
    const QString dir = askFolder(tr("Folder for the plots"));
    if (dir.isEmpty())
        return;
    QStringList errors;
    auto all = plots_->plots();
    all.push_back({QStringLiteral("tile_spectrum"), tiles_->spectrumPlot()});
    all.push_back({QStringLiteral("eigen_energy"), eigen_->energyPlot()});
    for (const auto& [stem, plot] : all) {
        const QString err =
            saveImageAtomic(plot->renderImage(QSize(1200, 800)), QDir(dir).filePath(stem + ".png"));
        if (!err.isEmpty())
            errors << err;
    }
    // The selected tile's coefficients over the light dome (a map, not a plot).
    const QString err =
        saveImageAtomic(tiles_->coefficientMap()->renderImage(QSize(900, 960)),
                        QDir(dir).filePath(QStringLiteral("tile_coefficients.png")));
    if (!err.isEmpty())
        errors << err;
    reportWrite(tr("%1 plots").arg(all.size() + 1), errors, dir);
}

void MainWindow::exportPreviewDialog() {
    const QString path = askSavePath(tr("Save the preview image"),
                                     stemOf(session_->info()) + QStringLiteral("_relit.png"),
                                     tr("PNG images (*.png)"));
    if (path.isEmpty())
        return;
    QWidget* w = preview_->surface()->widget();
    QImage img;
    if (auto* gl = qobject_cast<GlPreview*>(w))
        img = gl->grabFramebuffer();
    else
        img = w->grab().toImage();
    const QString err = saveImageAtomic(img, path);
    reportWrite(tr("Preview"), err.isEmpty() ? QStringList() : QStringList{err}, path);
}

void MainWindow::exportReportDialog() {
    const QString path =
        askSavePath(tr("Save the JSON report"),
                    stemOf(session_->info()) + QStringLiteral("_report.json"), tr("JSON (*.json)"));
    if (path.isEmpty())
        return;
    const QString err = saveReport(
        buildReport(session_->info(), session_->current(), historyModel_, sweepModel_), path);
    reportWrite(tr("Report"), err.isEmpty() ? QStringList() : QStringList{err}, path);
}

void MainWindow::showGettingStarted() {
    auto* dialog = findChild<HelpDialog*>();
    if (!dialog) {
        dialog = new HelpDialog(this);
        dialog->setModal(false);
    }
    dialog->show();
    dialog->raise();
}

void MainWindow::about() {
    const GlProbe& gl = probeOpenGL();
    QString noGl;
    const bool usesGl = previewUsesGl(gl, previewChoice(), &noGl);
    QMessageBox::about(
        this, tr("About Relume Studio"),
        tr("<h3>Relume Studio %1</h3>"
           "<p>An authoring studio for compressed image-based relighting: block-wise PCA of a "
           "stack of images under many lights, eigenimages coded with an 8×8 DCT, Lloyd-Max "
           "quantisation and arithmetic coding, relighting coefficients quantised uniformly "
           "(after Ho, Wong and Leung, <i>Compression of illumination-adjustable images</i>).</p>"
           "<p>Preview: %2</p><p>Qt %3</p>")
            .arg(QStringLiteral(RELUME_VERSION),
                 usesGl ? gl.renderer : tr("CPU engine (%1)").arg(noGl),
                 QString::fromLatin1(qVersion())));
}

} // namespace relume::ui
