#include "export/web_export_dialog.h"

#include "util/app_settings.h"
#include "util/format.h"

#include <QCheckBox>
#include <QCloseEvent>
#include <QComboBox>
#include <QCoreApplication>
#include <QDir>
#include <QElapsedTimer>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineEdit>
#include <QPointer>
#include <QProgressBar>
#include <QPushButton>
#include <QRandomGenerator>
#include <QSpinBox>
#include <QThreadPool>
#include <QVBoxLayout>

#include <filesystem>

namespace fs = std::filesystem;

namespace relume::ui {

// One export run's state, shared by the dialog and the pool thread (the dialog may go first).
struct WebExportDialog::Run {
    std::atomic<bool> cancel{false};
    QPointer<WebExportDialog> dialog;
    // Inputs.
    std::shared_ptr<const relume::Model> model;
    std::string tiled; // a tiled bundle's file: exported from it, tile by tile
    bool deblock = true;
    Format format = Format::OpenLime;
    std::string output;
    relume::WebExportOptions options;
    // Outputs.
    bool cancelled = false;
    QString error;
    std::optional<relume::WebExportReport> olReport;
    std::optional<relume::PtmReport> ptmReport;
    double seconds = 0;

    template <class F> void toDialog(F&& fn) {
        QPointer<WebExportDialog> d = dialog; // checked on the GUI thread
        QMetaObject::invokeMethod(
            QCoreApplication::instance(),
            [d, fn = std::forward<F>(fn)]() mutable {
                if (d)
                    fn(d.data());
            },
            Qt::QueuedConnection);
    }
};

namespace {

QString scratchName() {
    return QStringLiteral(".relume-export-%1")
        .arg(QRandomGenerator::global()->generate64(), 16, 16, QLatin1Char('0'));
}

// The run itself (pool thread): the reference, the export into a scratch place, the move.
void runExport(WebExportDialog::Run& run, const std::function<void(int, QString)>& stage) {
    QElapsedTimer t;
    t.start();
    auto done = [&] { run.seconds = double(t.nsecsElapsed()) * 1e-9; };
    if (!run.tiled.empty()) {
        // A tiled bundle: a PTM, tile by tile, from the file (written to a temporary file and
        // renamed by the export itself: a stopped or failed run leaves nothing).
        int shown = 0;
        auto r = relume::exportPtmTiled(
            run.tiled, run.output, run.deblock, run.options.threads,
            [&](std::string_view what, double) {
                const int step = what == "write" ? 2 : 1;
                if (step != shown) {
                    shown = step;
                    stage(step,
                          step == 1
                              ? QCoreApplication::translate(
                                    "WebExportDialog", "fitting the PTM tile by tile (the ranges)")
                              : QCoreApplication::translate(
                                    "WebExportDialog", "fitting the tiles again and writing them"));
                }
                return !run.cancel.load();
            });
        if (r)
            run.ptmReport = *r;
        else if (r.status().code() == relume::ErrorCode::Cancelled)
            run.cancelled = true;
        else
            run.error = QString::fromStdString(r.status().message());
        return done();
    }
    stage(1, QCoreApplication::translate("WebExportDialog",
                                         "relighting the bundle at its %1 captured lights")
                 .arg(run.model->directions.size()));
    std::shared_ptr<const relume::Model> model = run.model;
    if (model->deblock != run.deblock) { // relume-cli export --no-deblock
        auto copy = std::make_shared<relume::Model>(*model);
        copy->deblock = run.deblock;
        model = copy;
    }
    const relume::WebReference ref = relume::webReference(*model, run.options.threads);
    model.reset();
    if (run.cancel.load()) {
        run.cancelled = true;
        return done();
    }
    std::error_code ec;
    const fs::path target = fs::absolute(fs::path(run.output), ec).lexically_normal();
    if (run.format == WebExportDialog::Format::Ptm) {
        stage(2, QCoreApplication::translate("WebExportDialog",
                                             "fitting the PTM, writing it and reading it back"));
        const fs::path scratch = target.parent_path() / (scratchName().toStdString() + ".ptm");
        auto r = relume::exportPtm(ref, scratch.string());
        if (!r) {
            fs::remove(scratch, ec);
            run.error = QString::fromStdString(r.status().message());
            return done();
        }
        if (run.cancel.load()) {
            fs::remove(scratch, ec);
            run.cancelled = true;
            return done();
        }
        fs::rename(scratch, target, ec);
        if (ec) {
            fs::remove(scratch, ec);
            run.error = QString::fromStdString(target.string() + ": cannot write: " + ec.message());
            return done();
        }
        run.ptmReport = *r;
        return done();
    }
    stage(2, QCoreApplication::translate(
                 "WebExportDialog", "fitting the model, writing the planes and reading them back"));
    const bool existed = fs::exists(target, ec);
    fs::create_directories(target, ec);
    if (!fs::is_directory(target, ec)) {
        run.error = QString::fromStdString(target.string() + ": cannot create the folder");
        return done();
    }
    const fs::path scratch = target / scratchName().toStdString();
    auto cleanUp = [&] {
        fs::remove_all(scratch, ec);
        if (!existed && fs::is_empty(target, ec))
            fs::remove(target, ec);
    };
    auto r = relume::exportOpenLime(ref, scratch.string(), run.options);
    if (!r) {
        cleanUp();
        run.error = QString::fromStdString(r.status().message());
        return done();
    }
    if (run.cancel.load()) {
        cleanUp();
        run.cancelled = true;
        return done();
    }
    // info.json last: a folder with an info.json has the planes it names.
    std::vector<std::string> order;
    for (const std::string& f : r->files)
        if (f != "info.json")
            order.push_back(f);
    order.push_back("info.json");
    for (const std::string& f : order) {
        const fs::path to = target / f;
        fs::create_directories(to.parent_path(), ec);
        fs::rename(scratch / f, to, ec);
        if (ec) {
            run.error = QString::fromStdString(to.string() + ": cannot write: " + ec.message());
            cleanUp();
            return done();
        }
    }
    fs::remove_all(scratch, ec);
    run.olReport = *r;
    done();
}

} // namespace

WebExportDialog::WebExportDialog(std::shared_ptr<const relume::Model> model, const QString& stem,
                                 const QString& folder, QWidget* parent, const QString& tiledPath)
    : QDialog(parent), model_(std::move(model)), folder_(folder), stem_(stem),
      tiledPath_(tiledPath) {
    setWindowTitle(tr("Export for Web Viewers"));
    setObjectName(QStringLiteral("WebExportDialog"));
    buildUi();
    setFormat(tiledPath_.isEmpty() ? Format::OpenLime : Format::Ptm);
}

WebExportDialog::~WebExportDialog() {
    if (run_)
        run_->cancel.store(true);
}

void WebExportDialog::buildUi() {
    auto* top = new QVBoxLayout(this);
    auto* intro = new QLabel(
        tr("The bundle's block bases are not a model the RTI viewers know: a global model is "
           "fitted to the bundle's relighting at its %1 captured lights and written in the "
           "viewer's layout, then read back and evaluated with the format's arithmetic.")
            .arg(model_ ? int(model_->directions.size()) : 0),
        this);
    intro->setWordWrap(true);
    top->addWidget(intro);
    if (!tiledPath_.isEmpty()) {
        auto* tiled = new QLabel(
            tr("This is a tiled bundle: it exports as a PTM, written tile by tile from the file at "
               "full resolution (the whole image's relighting is never held). The OpenLIME models "
               "are fitted to the whole image at once and need an untiled bundle."),
            this);
        tiled->setObjectName(QStringLiteral("TiledNote"));
        tiled->setWordWrap(true);
        top->addWidget(tiled);
    }

    auto* form = new QFormLayout;
    format_ = new QComboBox(this);
    format_->addItem(tr("OpenLIME / Relight web viewer (folder: info.json + JPEG planes)"));
    format_->addItem(tr("PTM 1.2 LRGB for RTIViewer (.ptm file)"));
    form->addRow(tr("Format"), format_);
    auto* outRow = new QHBoxLayout;
    output_ = new QLineEdit(this);
    auto* browse = new QPushButton(tr("Browse…"), this);
    outRow->addWidget(output_, 1);
    outRow->addWidget(browse);
    form->addRow(tr("Output"), outRow);
    deblock_ = new QCheckBox(tr("Deblock the bundle's relighting (as the preview)"), this);
    deblock_->setChecked(model_ ? model_->deblock : true);
    deblock_->setToolTip(tr("Off: relume-cli export --no-deblock"));
    form->addRow(QString(), deblock_);
    top->addLayout(form);

    modelBox_ = new QGroupBox(tr("OpenLIME model"), this);
    auto* mf = new QFormLayout(modelBox_);
    webModel_ = new QComboBox(modelBox_);
    webModel_->addItem(tr("Bilinear PCA (type bilinear, colorspace mrgb)"));
    webModel_->addItem(tr("Hemispherical harmonics (type hsh, 27 planes)"));
    mf->addRow(tr("Model"), webModel_);
    planes_ = new QSpinBox(modelBox_);
    planes_->setRange(3, 96);
    planes_->setSingleStep(3);
    planes_->setValue(18);
    planes_->setToolTip(tr("PCA components, a multiple of 3 (--planes)"));
    mf->addRow(tr("Planes"), planes_);
    refine_ = new QSpinBox(modelBox_);
    refine_->setRange(0, 96);
    refine_->setSingleStep(3);
    refine_->setValue(3);
    refine_->setToolTip(tr("Refinement planes that carry the strongest planes' JPEG error, a "
                           "multiple of 3 (--refine)"));
    mf->addRow(tr("Refinement planes"), refine_);
    resolution_ = new QSpinBox(modelBox_);
    resolution_->setRange(1, 64);
    resolution_->setSpecialValueText(tr("automatic (8–32)"));
    resolution_->setValue(1);
    resolution_->setToolTip(tr("Nodes a side of the light grid the viewers interpolate "
                               "(--resolution)"));
    mf->addRow(tr("Light grid"), resolution_);
    quality_ = new QSpinBox(modelBox_);
    quality_->setRange(0, 100);
    quality_->setSpecialValueText(tr("automatic (95, 98 or 100)"));
    quality_->setValue(0);
    quality_->setToolTip(tr("JPEG quality of the planes; automatic: the lowest that keeps the "
                            "files within 1 dB of the fit (--quality)"));
    mf->addRow(tr("JPEG quality"), quality_);
    auto* dzRow = new QHBoxLayout;
    deepZoom_ = new QCheckBox(tr("Deep Zoom pyramids"), modelBox_);
    deepZoom_->setToolTip(tr("plane_J.dzi + plane_J_files/ for OpenLIME's deepzoom layout "
                             "(--tiles deepzoom)"));
    tileSize_ = new QSpinBox(modelBox_);
    tileSize_->setRange(16, 8192);
    tileSize_->setValue(254);
    tileSize_->setSuffix(tr(" px tiles"));
    dzRow->addWidget(deepZoom_);
    dzRow->addWidget(tileSize_);
    dzRow->addStretch(1);
    mf->addRow(tr("Tiles"), dzRow);
    top->addWidget(modelBox_);

    stage_ = new QLabel(this);
    stage_->setWordWrap(true);
    progress_ = new QProgressBar(this);
    progress_->setRange(0, 0);
    progress_->hide();
    top->addWidget(stage_);
    top->addWidget(progress_);
    result_ = new QLabel(this);
    result_->setWordWrap(true);
    result_->setObjectName(QStringLiteral("webExportResult"));
    result_->setTextInteractionFlags(Qt::TextSelectableByMouse);
    top->addWidget(result_);
    top->addStretch(1);

    auto* buttons = new QHBoxLayout;
    buttons->addStretch(1);
    export_ = new QPushButton(tr("Export"), this);
    export_->setDefault(true);
    stop_ = new QPushButton(tr("Stop"), this);
    stop_->setToolTip(tr("Stops when the step running now ends; nothing is written"));
    close_ = new QPushButton(tr("Close"), this);
    buttons->addWidget(export_);
    buttons->addWidget(stop_);
    buttons->addWidget(close_);
    top->addLayout(buttons);

    connect(format_, &QComboBox::currentIndexChanged, this, [this] {
        // The default name follows the format while the user has not typed their own.
        const QString dir = folder_.isEmpty() ? QDir::currentPath() : folder_;
        const QString ol = QDir(dir).filePath(stem_ + QStringLiteral("_openlime"));
        const QString ptm = QDir(dir).filePath(stem_ + QStringLiteral(".ptm"));
        if (output_->text().isEmpty() || output_->text() == ol || output_->text() == ptm)
            output_->setText(format() == Format::Ptm ? ptm : ol);
        updateEnabled();
    });
    connect(webModel_, &QComboBox::currentIndexChanged, this, &WebExportDialog::updateEnabled);
    connect(deepZoom_, &QCheckBox::toggled, this, &WebExportDialog::updateEnabled);
    connect(browse, &QPushButton::clicked, this, &WebExportDialog::browse);
    connect(export_, &QPushButton::clicked, this, &WebExportDialog::start);
    connect(stop_, &QPushButton::clicked, this, &WebExportDialog::stop);
    connect(close_, &QPushButton::clicked, this, &WebExportDialog::reject);
    resize(620, 520);
}

void WebExportDialog::updateEnabled() {
    const bool ol = format() == Format::OpenLime;
    const bool bilinear = webModel_->currentIndex() == 0;
    modelBox_->setEnabled(ol && !running_);
    planes_->setEnabled(bilinear);
    refine_->setEnabled(bilinear);
    resolution_->setEnabled(bilinear);
    tileSize_->setEnabled(deepZoom_->isChecked());
    format_->setEnabled(!running_ && tiledPath_.isEmpty()); // a tiled bundle: PTM only
    output_->setEnabled(!running_);
    deblock_->setEnabled(!running_);
    export_->setEnabled(!running_ && model_);
    stop_->setVisible(running_);
    progress_->setVisible(running_);
}

void WebExportDialog::setFormat(Format f) {
    if (format_->currentIndex() == int(f)) {
        emit format_->currentIndexChanged(int(f)); // the default name
        return;
    }
    format_->setCurrentIndex(int(f));
}

WebExportDialog::Format WebExportDialog::format() const {
    return format_->currentIndex() == 1 ? Format::Ptm : Format::OpenLime;
}

void WebExportDialog::setOutput(const QString& path) {
    output_->setText(path);
}

QString WebExportDialog::output() const {
    return output_->text().trimmed();
}

void WebExportDialog::setWebModel(relume::WebModel m) {
    webModel_->setCurrentIndex(m == relume::WebModel::Hsh ? 1 : 0);
}
void WebExportDialog::setPlanes(int planes) {
    planes_->setValue(planes);
}
void WebExportDialog::setRefine(int refine) {
    refine_->setValue(refine);
}
void WebExportDialog::setResolution(int resolution) {
    resolution_->setValue(resolution <= 0 ? 1 : resolution);
}
void WebExportDialog::setQuality(int quality) {
    quality_->setValue(quality);
}
void WebExportDialog::setDeepZoom(bool on, int tileSize) {
    deepZoom_->setChecked(on);
    tileSize_->setValue(tileSize);
}
void WebExportDialog::setDeblock(bool on) {
    deblock_->setChecked(on);
}

QString WebExportDialog::validate(relume::WebExportOptions* options) const {
    relume::WebExportOptions o;
    o.model = webModel_->currentIndex() == 1 ? relume::WebModel::Hsh : relume::WebModel::Bilinear;
    o.planes = planes_->value();
    o.refine = refine_->value();
    o.resolution = resolution_->value() <= 1 ? 0 : resolution_->value();
    o.quality = quality_->value();
    o.deepZoom = deepZoom_->isChecked();
    o.tileSize = tileSize_->value();
    if (!model_)
        return tr("Nothing has been encoded yet.");
    if (!tiledPath_.isEmpty() && format() != Format::Ptm)
        return tr("A tiled bundle exports as PTM, tile by tile: the OpenLIME models are fitted "
                  "to the whole image at once.");
    if (output().isEmpty())
        return tr("Give the output %1.").arg(format() == Format::Ptm ? tr("file") : tr("folder"));
    if (format() == Format::OpenLime && o.model == relume::WebModel::Bilinear &&
        (o.planes % 3 != 0 || o.refine % 3 != 0 || o.refine > o.planes))
        return tr("The planes and the refinement planes must be multiples of 3, the refinement "
                  "planes at most the planes.");
    if (format() == Format::Ptm && QFileInfo(output()).isDir())
        return tr("%1 is a folder: a PTM is one file.").arg(output());
    if (options)
        *options = o;
    return {};
}

void WebExportDialog::browse() {
    QString p;
    if (format() == Format::Ptm)
        p = QFileDialog::getSaveFileName(this, tr("PTM file"), output(), tr("PTM (*.ptm)"));
    else
        p = QFileDialog::getExistingDirectory(this, tr("Folder for the OpenLIME files"),
                                              QFileInfo(output()).absolutePath());
    if (!p.isEmpty())
        output_->setText(p);
}

void WebExportDialog::start() {
    if (running_)
        return;
    relume::WebExportOptions o;
    const QString bad = validate(&o);
    succeeded_ = false;
    error_.clear();
    olReport_.reset();
    ptmReport_.reset();
    if (!bad.isEmpty()) {
        error_ = bad;
        result_->setText(
            QStringLiteral("<span style='color:#b00020'>%1</span>").arg(bad.toHtmlEscaped()));
        emit finished(false);
        return;
    }
    auto run = std::make_shared<Run>();
    run->dialog = this;
    run->model = model_;
    run->tiled = tiledPath_.toStdString();
    run->deblock = deblock_->isChecked();
    run->format = format();
    run->output = output().toStdString();
    run->options = o;
    run_ = run;
    running_ = true;
    result_->clear();
    updateEnabled();
    QThreadPool::globalInstance()->start([run] {
        runExport(*run, [run](int step, const QString& stage) {
            run->toDialog([run, step, stage](WebExportDialog* d) {
                if (d->run_ == run)
                    d->onStage(step, stage);
            });
        });
        run->toDialog([run](WebExportDialog* d) {
            if (d->run_ == run)
                d->onDone(run);
        });
    });
}

void WebExportDialog::onStage(int step, const QString& stage) {
    stage_->setText(run_ && run_->cancel.load() ? tr("Stopping when the step running now ends…")
                                                : tr("Step %1 of 2: %2…").arg(step).arg(stage));
}

void WebExportDialog::stop() {
    if (!run_)
        return;
    run_->cancel.store(true);
    stage_->setText(tr("Stopping when the step running now ends (nothing will be written)…"));
}

void WebExportDialog::onDone(const std::shared_ptr<Run>& run) {
    run_.reset();
    running_ = false;
    seconds_ = run->seconds;
    stage_->clear();
    writtenTo_ = QString::fromStdString(run->output);
    if (run->cancelled) {
        error_ = tr("Stopped: nothing was written.");
        result_->setText(error_);
    } else if (!run->error.isEmpty()) {
        error_ = run->error;
        result_->setText(QStringLiteral("<span style='color:#b00020'>%1</span>")
                             .arg(run->error.toHtmlEscaped()));
    } else {
        succeeded_ = true;
        olReport_ = run->olReport;
        ptmReport_ = run->ptmReport;
        result_->setText(
            resultText().toHtmlEscaped().replace(QLatin1Char('\n'), QStringLiteral("<br>")));
    }
    updateEnabled();
    emit finished(succeeded_);
}

QString WebExportDialog::resultText() const {
    const int lights = model_ ? int(model_->directions.size()) : 0;
    if (olReport_) {
        const auto& r = *olReport_;
        QString what =
            tr("Wrote %1: OpenLIME/Relight %2, colorspace %3, %4 planes")
                .arg(QDir::toNativeSeparators(writtenTo_), QString::fromStdString(r.type),
                     QString::fromStdString(r.colorspace))
                .arg(r.planes);
        if (r.resolution > 0)
            what += tr(", light grid %1x%1").arg(r.resolution);
        what += tr(", %1x%2, JPEG quality %3; %4 files, %5 (%6).")
                    .arg(r.width)
                    .arg(r.height)
                    .arg(r.quality)
                    .arg(r.files.size())
                    .arg(formatBytes(r.bytes), formatSeconds(seconds_));
        return what + QLatin1Char('\n') +
               tr("PSNR against the bundle's relighting at the %1 captured lights: fitted model "
                  "%2, files as written %3.")
                   .arg(r.lights)
                   .arg(formatDb(r.modelPsnr), formatDb(r.exportPsnr));
    }
    if (ptmReport_) {
        const auto& r = *ptmReport_;
        return tr("Wrote %1: PTM 1.2 LRGB, %2x%3, %4 (%5).")
                   .arg(QDir::toNativeSeparators(writtenTo_))
                   .arg(r.width)
                   .arg(r.height)
                   .arg(formatBytes(r.bytes), formatSeconds(seconds_)) +
               QLatin1Char('\n') +
               tr("PSNR against the bundle's relighting at the %1 captured lights: fitted model "
                  "%2, file as written %3.")
                   .arg(lights)
                   .arg(formatDb(r.modelPsnr), formatDb(r.exportPsnr));
    }
    return {};
}

void WebExportDialog::closeEvent(QCloseEvent* e) {
    if (run_)
        run_->cancel.store(true);
    QDialog::closeEvent(e);
}

void WebExportDialog::reject() {
    if (run_)
        run_->cancel.store(true);
    QDialog::reject();
}

bool openWebExportDialog(QWidget* parent, std::shared_ptr<const relume::Model> model,
                         const QString& stem, const QString& tiledPath) {
    if (!model)
        return false;
    auto* d =
        new WebExportDialog(std::move(model), stem, AppSettings::lastFolder(), parent, tiledPath);
    d->setAttribute(Qt::WA_DeleteOnClose);
    d->open();
    return true;
}

} // namespace relume::ui
