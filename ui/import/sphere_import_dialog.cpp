#include "import/sphere_import_dialog.h"

#include "import/sphere_view.h"
#include "util/app_settings.h"

#include "relume/color.h"
#include "relume/image_io.h"
#include "relume/light_file.h"
#include "relume/parallel.h"

#include <QCheckBox>
#include <QCoreApplication>
#include <QDialogButtonBox>
#include <QDir>
#include <QDoubleSpinBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QMouseEvent>
#include <QPainter>
#include <QPointer>
#include <QProgressBar>
#include <QPushButton>
#include <QSplitter>
#include <QStackedWidget>
#include <QTableWidget>
#include <QThreadPool>
#include <QVBoxLayout>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <mutex>

namespace relume::ui {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kOverviewSide = 1024; // the overview image's longest side at most
constexpr int kCropSide = 360;      // a crop's longest side at most
constexpr double kLowConfidence = 0.3;
constexpr double kKeepBytes = 384.0 * 1024 * 1024; // frames kept for the crops up to this

// One stored value as 8-bit sRGB for display.
uint8_t display8(const relume::RawImage& raw, size_t i) {
    switch (raw.info.format) {
    case relume::SampleFormat::UInt8:
        return i < raw.u8.size() ? raw.u8[i] : 0;
    case relume::SampleFormat::UInt16:
        return i < raw.u16.size() ? uint8_t((raw.u16[i] + 128) / 257) : 0;
    case relume::SampleFormat::Float: {
        const float v = i < raw.f32.size() ? raw.f32[i] : 0.0f;
        return relume::linearToSrgb8(std::isfinite(v) ? v : 0.0f);
    }
    }
    return 0;
}

// The region (x0, y0, w, h) of an image, box-averaged over s x s blocks, as 8-bit RGB.
QImage displayRegion(const relume::RawImage& raw, int x0, int y0, int w, int h, int s) {
    const int ch = raw.info.channels, W = raw.info.width;
    const int ow = std::max(1, w / s), oh = std::max(1, h / s);
    QImage img(ow, oh, QImage::Format_RGB888);
    for (int oy = 0; oy < oh; ++oy) {
        uchar* line = img.scanLine(oy);
        for (int ox = 0; ox < ow; ++ox) {
            int sum[3] = {0, 0, 0}, n = 0;
            for (int dy = 0; dy < s; ++dy)
                for (int dx = 0; dx < s; ++dx) {
                    const int x = x0 + ox * s + dx, y = y0 + oy * s + dy;
                    if (x >= x0 + w || y >= y0 + h)
                        continue;
                    const size_t base = (size_t(y) * size_t(W) + size_t(x)) * size_t(ch);
                    for (int c = 0; c < 3; ++c)
                        sum[c] += display8(raw, base + size_t(ch >= 3 ? c : 0));
                    ++n;
                }
            for (int c = 0; c < 3; ++c)
                line[ox * 3 + c] = uchar(n > 0 ? (sum[c] + n / 2) / n : 0);
        }
    }
    return img;
}

// The crop of an image around a circle (1.3 radii each way, inside the image).
SphereImportDialog::Crop cropAround(const relume::RawImage& raw, const relume::SphereCircle& c) {
    const int W = raw.info.width, H = raw.info.height;
    const double half = 1.3 * c.radius + 2.0;
    const int x0 = std::clamp(int(std::floor(c.cx - half)), 0, W - 1);
    const int y0 = std::clamp(int(std::floor(c.cy - half)), 0, H - 1);
    const int x1 = std::clamp(int(std::ceil(c.cx + half)), x0, W - 1);
    const int y1 = std::clamp(int(std::ceil(c.cy + half)), y0, H - 1);
    const int w = x1 - x0 + 1, h = y1 - y0 + 1;
    const int s = std::max(1, (std::max(w, h) + kCropSide - 1) / kCropSide);
    SphereImportDialog::Crop crop;
    crop.image = displayRegion(raw, x0, y0, w, h, s);
    crop.origin = QPointF(x0, y0);
    crop.scale = s;
    return crop;
}

QString fileNameOf(const QString& path) {
    return QFileInfo(path).fileName();
}

double azimuthDeg(const Eigen::Vector3d& d) {
    double a = std::atan2(d.y(), d.x()) * 180.0 / kPi;
    return a < 0 ? a + 360.0 : a;
}

bool sameCircle(const relume::SphereCircle& a, const relume::SphereCircle& b) {
    return std::abs(a.cx - b.cx) < 1e-6 && std::abs(a.cy - b.cy) < 1e-6 &&
           std::abs(a.radius - b.radius) < 1e-6;
}

} // namespace

// The light directions on the hemisphere seen from above (x right, y up, the zenith in the
// centre): the usable ones as dots, the selected one ringed. A click selects the nearest.
class DirectionPlot : public QWidget {
public:
    explicit DirectionPlot(QWidget* parent = nullptr) : QWidget(parent) {
        setToolTip(tr("The light directions seen from above (zenith in the centre, horizon on "
                      "the rim). An outlier stands out of the pattern: click it to select it"));
    }
    std::function<void(int)> onSelect;
    void setPoints(std::vector<std::pair<int, Eigen::Vector3d>> points, int selected) {
        points_ = std::move(points);
        selected_ = selected;
        update();
    }
    QSize sizeHint() const override { return {200, 200}; }
    QSize minimumSizeHint() const override { return {120, 120}; }

protected:
    QPointF centre() const { return QPointF(width() / 2.0, height() / 2.0); }
    double radius() const { return std::max(10.0, std::min(width(), height()) / 2.0 - 8); }
    QPointF pointOf(const Eigen::Vector3d& d) const {
        return centre() + QPointF(d.x(), -d.y()) * radius();
    }
    void paintEvent(QPaintEvent*) override {
        QPainter p(this);
        p.setRenderHint(QPainter::Antialiasing);
        p.setPen(palette().color(QPalette::Mid));
        p.setBrush(palette().color(QPalette::Base));
        p.drawEllipse(centre(), radius(), radius());
        p.setBrush(Qt::NoBrush);
        for (double e : {30.0, 60.0}) {
            const double r = std::cos(e * kPi / 180.0) * radius();
            p.drawEllipse(centre(), r, r);
        }
        for (const auto& [row, d] : points_) {
            const bool sel = row == selected_;
            p.setPen(Qt::NoPen);
            p.setBrush(sel ? QColor(255, 140, 0) : QColor(40, 110, 220));
            p.drawEllipse(pointOf(d), sel ? 5.0 : 3.0, sel ? 5.0 : 3.0);
            if (sel) {
                p.setBrush(Qt::NoBrush);
                p.setPen(QPen(QColor(255, 140, 0), 1.5));
                p.drawEllipse(pointOf(d), 9.0, 9.0);
            }
        }
    }
    void mousePressEvent(QMouseEvent* e) override {
        int best = -1;
        double bestD = 10.0;
        for (const auto& [row, d] : points_) {
            const QPointF q = pointOf(d) - e->position();
            const double dist = std::hypot(q.x(), q.y());
            if (dist < bestD) {
                bestD = dist;
                best = row;
            }
        }
        if (best >= 0 && onSelect)
            onSelect(best);
    }

private:
    std::vector<std::pair<int, Eigen::Vector3d>> points_;
    int selected_ = -1;
};

// A background job's shared state (the dialog may go before the job ends).
struct SphereImportDialog::Job {
    std::atomic<bool> cancel{false};
    QPointer<SphereImportDialog> dialog;
    double lastReported = -1;
    // Reports progress to the dialog (queued); false once cancelled.
    bool progress(const QString& stage, double f) {
        if (cancel.load())
            return false;
        if (f - lastReported >= 0.01 || f >= 1.0 || f < lastReported) {
            lastReported = f;
            QPointer<SphereImportDialog> d = dialog; // checked on the GUI thread
            QMetaObject::invokeMethod(
                QCoreApplication::instance(),
                [d, stage, f] {
                    if (d && d->progress_) {
                        d->progress_->setValue(int(f * 1000));
                        d->progress_->setFormat(QStringLiteral("%1 %p%").arg(stage));
                    }
                },
                Qt::QueuedConnection);
        }
        return true;
    }
};

struct SphereImportDialog::ScanResult {
    QString error;
    bool cancelled = false;
    // Scan only:
    QSize frame;
    QImage overview;
    double overviewScale = 1;
    bool detected = false;
    QString detectionText;
    // Both: the circle and, when there is one, every image's highlight and crop.
    relume::SphereCircle circle;
    bool haveHighlights = false;
    std::vector<relume::Highlight> highlights;
    std::vector<Crop> crops;
    Frames frames; // scan: the images at full resolution, 8-bit, when they are small
};

SphereImportDialog::SphereImportDialog(const QStringList& images, const QString& note,
                                       QWidget* parent)
    : QDialog(parent), paths_(images) {
    setWindowTitle(tr("Lights from a Reflective Sphere"));
    setObjectName(QStringLiteral("SphereImportDialog"));
    entries_.resize(size_t(paths_.size()));
    for (int i = 0; i < paths_.size(); ++i)
        entries_[size_t(i)].path = paths_[i];
    buildUi(note);
    QString folder = paths_.isEmpty() ? QDir::currentPath() : QFileInfo(paths_[0]).absolutePath();
    QString lp = QDir(folder).filePath(QStringLiteral("lights.lp"));
    if (QFileInfo::exists(lp))
        lp = QDir(folder).filePath(QStringLiteral("lights_sphere.lp"));
    lpPath_->setText(lp);
    startScan();
}

SphereImportDialog::~SphereImportDialog() {
    if (job_)
        job_->cancel.store(true);
}

void SphereImportDialog::buildUi(const QString& note) {
    auto* top = new QVBoxLayout(this);
    if (!note.isEmpty()) {
        auto* n = new QLabel(note, this);
        n->setWordWrap(true);
        n->setObjectName(QStringLiteral("sphereNote"));
        top->addWidget(n);
    }
    pages_ = new QStackedWidget(this);
    top->addWidget(pages_, 1);

    // Page 1: the sphere.
    auto* p1 = new QWidget(this);
    auto* l1 = new QVBoxLayout(p1);
    l1->setContentsMargins(0, 0, 0, 0);
    auto* h1 = new QLabel(
        tr("<b>1. The sphere.</b> The circle should sit on the reflective sphere's edge. Drag it "
           "inside to move it, near its rim to resize it, or type its centre and radius (pixels, "
           "x right, y down). The image is the brightest of all images, so every highlight "
           "shows."),
        p1);
    h1->setWordWrap(true);
    l1->addWidget(h1);
    circleView_ = new SphereView(SphereView::Mode::CircleEdit, p1);
    circleView_->setPlaceholder(tr("Reading the images…"));
    l1->addWidget(circleView_, 1);
    auto* row = new QHBoxLayout;
    auto spin = [&](const QString& label) {
        auto* s = new QDoubleSpinBox(p1);
        s->setDecimals(2);
        s->setRange(0, 100000);
        s->setSingleStep(0.5);
        s->setKeyboardTracking(false);
        row->addWidget(new QLabel(label, p1));
        row->addWidget(s);
        return s;
    };
    cx_ = spin(tr("Centre x"));
    cy_ = spin(tr("y"));
    radius_ = spin(tr("Radius"));
    radius_->setMinimum(3);
    row->addStretch(1);
    next_ = new QPushButton(tr("Find the Highlights →"), p1);
    next_->setDefault(true);
    row->addWidget(next_);
    l1->addLayout(row);
    detection_ = new QLabel(p1);
    detection_->setWordWrap(true);
    detection_->setObjectName(QStringLiteral("sphereDetection"));
    detection_->setTextInteractionFlags(Qt::TextSelectableByMouse);
    l1->addWidget(detection_);
    pages_->addWidget(p1);

    // Page 2: the highlights.
    auto* p2 = new QWidget(this);
    auto* l2 = new QVBoxLayout(p2);
    l2->setContentsMargins(0, 0, 0, 0);
    auto* h2 = new QLabel(
        tr("<b>2. The highlights.</b> Each image's light comes from its highlight on the sphere "
           "(mirror reflection, camera looking straight down). Check the ones with a low "
           "confidence or out of the pattern: click the highlight on the crop to set it by hand, "
           "or untick the image to leave it out. Images without a highlight are left out."),
        p2);
    h2->setWordWrap(true);
    l2->addWidget(h2);
    auto* split = new QSplitter(Qt::Horizontal, p2);
    table_ = new QTableWidget(0, 6, split);
    table_->setHorizontalHeaderLabels({tr("Image"), tr("Status"), tr("Elevation"), tr("Azimuth"),
                                       tr("Confidence"), tr("Direction (x, y, z)")});
    table_->verticalHeader()->hide();
    table_->verticalHeader()->setDefaultSectionSize(table_->fontMetrics().height() + 6);
    table_->setSelectionBehavior(QAbstractItemView::SelectRows);
    table_->setSelectionMode(QAbstractItemView::SingleSelection);
    table_->setEditTriggers(QAbstractItemView::NoEditTriggers);
    table_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
    // A missing highlight's reason is long: the column elides it (the tooltip holds it all).
    table_->horizontalHeader()->setSectionResizeMode(ColStatus, QHeaderView::Interactive);
    table_->setColumnWidth(ColStatus, table_->fontMetrics().horizontalAdvance(
                                          QStringLiteral("found (low confidence)MM")));
    table_->horizontalHeader()->setStretchLastSection(true);
    auto* side = new QWidget(split);
    auto* sl = new QVBoxLayout(side);
    sl->setContentsMargins(0, 0, 0, 0);
    cropView_ = new SphereView(SphereView::Mode::PointPick, side);
    cropView_->setPlaceholder(tr("Select an image"));
    sl->addWidget(cropView_, 3);
    rowInfo_ = new QLabel(side);
    rowInfo_->setWordWrap(true);
    rowInfo_->setMinimumHeight(2 * rowInfo_->fontMetrics().height() + 4);
    sl->addWidget(rowInfo_);
    auto* buttons = new QHBoxLayout;
    exclude_ = new QPushButton(tr("Leave Out"), side);
    exclude_->setCheckable(true);
    exclude_->setToolTip(tr("Leave this image out of the light file"));
    useDetected_ = new QPushButton(tr("Use the Detected Highlight"), side);
    useDetected_->setToolTip(tr("Forget the point set by hand"));
    buttons->addWidget(exclude_);
    buttons->addWidget(useDetected_);
    buttons->addStretch(1);
    sl->addLayout(buttons);
    plot_ = new DirectionPlot(side);
    sl->addWidget(plot_, 2);
    split->addWidget(table_);
    split->addWidget(side);
    split->setStretchFactor(0, 3);
    split->setStretchFactor(1, 2);
    split->setSizes({700, 400});
    l2->addWidget(split, 1);
    summary_ = new QLabel(p2);
    summary_->setWordWrap(true);
    summary_->setObjectName(QStringLiteral("sphereSummary"));
    l2->addWidget(summary_);
    auto* lpRow = new QHBoxLayout;
    lpRow->addWidget(new QLabel(tr("Light file:"), p2));
    lpPath_ = new QLineEdit(p2);
    lpPath_->setToolTip(tr("The .lp written on Open (image names relative to it); the studio "
                           "opens it, and it opens again later like any light file"));
    lpRow->addWidget(lpPath_, 1);
    auto* browse = new QPushButton(tr("Browse…"), p2);
    lpRow->addWidget(browse);
    l2->addLayout(lpRow);
    pages_->addWidget(p2);

    message_ = new QLabel(this);
    message_->setWordWrap(true);
    message_->setObjectName(QStringLiteral("sphereMessage"));
    message_->setStyleSheet(QStringLiteral("color: #b00020;"));
    message_->hide();
    top->addWidget(message_);

    auto* bottom = new QHBoxLayout;
    progress_ = new QProgressBar(this);
    progress_->setRange(0, 1000);
    progress_->setTextVisible(true);
    stop_ = new QPushButton(tr("Stop"), this);
    bottom->addWidget(progress_, 1);
    bottom->addWidget(stop_);
    bottom->addStretch(0);
    back_ = new QPushButton(tr("← Sphere"), this);
    open_ = new QPushButton(tr("Write and Open"), this);
    open_->setToolTip(tr("Write the light file and open the data set"));
    auto* cancel = new QPushButton(tr("Cancel"), this);
    bottom->addWidget(back_);
    bottom->addWidget(open_);
    bottom->addWidget(cancel);
    top->addLayout(bottom);

    connect(circleView_, &SphereView::circleEdited, this,
            [this](const relume::SphereCircle& c) { setCircle(c); });
    for (QDoubleSpinBox* s : {cx_, cy_, radius_})
        connect(s, &QDoubleSpinBox::valueChanged, this, [this] {
            if (!updating_)
                setCircle({cx_->value(), cy_->value(), radius_->value()});
        });
    connect(next_, &QPushButton::clicked, this, &SphereImportDialog::findHighlights);
    connect(back_, &QPushButton::clicked, this, &SphereImportDialog::backToSphere);
    connect(open_, &QPushButton::clicked, this, &SphereImportDialog::accept);
    connect(cancel, &QPushButton::clicked, this, &SphereImportDialog::reject);
    connect(stop_, &QPushButton::clicked, this, &SphereImportDialog::cancelJob);
    connect(table_, &QTableWidget::currentCellChanged, this, [this] { refreshCrop(); });
    connect(table_, &QTableWidget::itemChanged, this, [this](QTableWidgetItem* item) {
        if (updating_ || item->column() != ColImage)
            return;
        setExcluded(item->row(), item->checkState() != Qt::Checked);
    });
    connect(cropView_, &SphereView::pointPicked, this,
            [this](double x, double y) { setManualHighlight(currentRow(), x, y); });
    connect(exclude_, &QPushButton::toggled, this, [this](bool on) {
        if (!updating_)
            setExcluded(currentRow(), on);
    });
    connect(useDetected_, &QPushButton::clicked, this,
            [this] { clearManualHighlight(currentRow()); });
    plot_->onSelect = [this](int r) { selectRow(r); };
    connect(browse, &QPushButton::clicked, this, [this] {
        const QString p = QFileDialog::getSaveFileName(this, tr("Save the light file"),
                                                       lpPath_->text(), tr("Light files (*.lp)"));
        if (!p.isEmpty())
            lpPath_->setText(p);
    });

    pages_->setCurrentIndex(0);
    back_->hide();
    open_->hide();
    resize(1160, 720);
}

int SphereImportDialog::page() const {
    return pages_->currentIndex();
}

int SphereImportDialog::currentRow() const {
    return table_->currentRow();
}

QString SphereImportDialog::lightFilePath() const {
    return lpPath_->text();
}

void SphereImportDialog::setLightFilePath(const QString& path) {
    lpPath_->setText(path);
}

Eigen::Vector3d SphereImportDialog::direction(int i) const {
    if (i < 0 || size_t(i) >= entries_.size())
        return Eigen::Vector3d::UnitZ();
    const Entry& e = entries_[size_t(i)];
    if (e.manual)
        return relume::mirrorLight(relume::sphereNormalAt(circle_, e.manualX, e.manualY));
    return e.detected.direction;
}

bool SphereImportDialog::usable(int i) const {
    if (i < 0 || size_t(i) >= entries_.size() || !haveHighlights_)
        return false;
    const Entry& e = entries_[size_t(i)];
    return !e.excluded && (e.manual || e.detected.found);
}

int SphereImportDialog::usableCount() const {
    int n = 0;
    for (int i = 0; i < int(entries_.size()); ++i)
        n += usable(i) ? 1 : 0;
    return n;
}

void SphereImportDialog::setBusy(bool busy, const QString& stage) {
    busy_ = busy;
    progress_->setVisible(busy);
    stop_->setVisible(busy);
    if (busy) {
        progress_->setValue(0);
        progress_->setFormat(QStringLiteral("%1 %p%").arg(stage));
    }
    const bool haveFrame = !frame_.isEmpty();
    next_->setEnabled(!busy && haveFrame);
    for (QWidget* w : {static_cast<QWidget*>(cx_), static_cast<QWidget*>(cy_),
                       static_cast<QWidget*>(radius_), static_cast<QWidget*>(circleView_)})
        w->setEnabled(!busy && haveFrame);
    open_->setEnabled(!busy && usableCount() > 0);
    back_->setEnabled(!busy);
}

void SphereImportDialog::cancelJob() {
    if (job_)
        job_->cancel.store(true);
}

void SphereImportDialog::runJob(std::function<void(Job&, ScanResult&)> work, bool scan) {
    if (job_)
        job_->cancel.store(true);
    auto job = std::make_shared<Job>();
    job->dialog = this;
    job_ = job;
    QThreadPool::globalInstance()->start([job, work = std::move(work), scan] {
        auto result = std::make_shared<ScanResult>();
        work(*job, *result);
        QPointer<SphereImportDialog> d = job->dialog; // checked on the GUI thread
        QMetaObject::invokeMethod(
            QCoreApplication::instance(),
            [d, job, result, scan] {
                if (d && d->job_ == job)
                    d->onJobDone(result, scan);
            },
            Qt::QueuedConnection);
    });
}

namespace {

// The crop of a kept full-resolution frame around a circle: the region cropAround takes.
SphereImportDialog::Crop cropFrame(const QImage& frame, const relume::SphereCircle& c) {
    const int W = frame.width(), H = frame.height();
    const double half = 1.3 * c.radius + 2.0;
    const int x0 = std::clamp(int(std::floor(c.cx - half)), 0, W - 1);
    const int y0 = std::clamp(int(std::floor(c.cy - half)), 0, H - 1);
    const int x1 = std::clamp(int(std::ceil(c.cx + half)), x0, W - 1);
    const int y1 = std::clamp(int(std::ceil(c.cy + half)), y0, H - 1);
    const int w = x1 - x0 + 1, h = y1 - y0 + 1;
    const int s = std::max(1, (std::max(w, h) + kCropSide - 1) / kCropSide);
    const int ow = std::max(1, w / s), oh = std::max(1, h / s);
    SphereImportDialog::Crop crop;
    crop.image = frame.copy(x0, y0, ow * s, oh * s);
    if (s > 1)
        crop.image = crop.image.scaled(ow, oh, Qt::IgnoreAspectRatio, Qt::SmoothTransformation);
    crop.origin = QPointF(x0, y0);
    crop.scale = s;
    return crop;
}

} // namespace

// Every image's crop around the circle (from the kept frames, else read again), in parallel.
// False when cancelled (r.cancelled) or an image cannot be read (r.error).
bool SphereImportDialog::cropAll(Job& job, const std::vector<std::string>& paths,
                                 const relume::SphereCircle& circle, const Frames& frames,
                                 double base, double share, ScanResult& r) {
    const int n = int(paths.size());
    r.crops.assign(size_t(n), Crop{});
    std::vector<QString> errors(static_cast<size_t>(n));
    std::mutex mutex;
    int done = 0;
    relume::parallelFor(n, 0, [&](int i, int) {
        if (job.cancel.load())
            return;
        Crop crop;
        if (frames && size_t(i) < frames->size()) {
            crop = cropFrame((*frames)[size_t(i)], circle);
        } else {
            auto raw = relume::readImage(paths[size_t(i)]);
            if (!raw) {
                errors[size_t(i)] = QString::fromStdString(raw.status().message());
                job.cancel.store(true);
                return;
            }
            crop = cropAround(*raw, circle);
        }
        std::lock_guard<std::mutex> lock(mutex);
        r.crops[size_t(i)] = std::move(crop);
        job.progress(tr("crop"), base + share * double(++done) / n);
    });
    for (const QString& e : errors)
        if (!e.isEmpty()) {
            r.error = e;
            return false;
        }
    if (job.cancel.load()) {
        r.cancelled = true;
        return false;
    }
    return true;
}

// Reads every image (the overview: the brightest of all, downscaled; the frames themselves kept
// when they are small), finds the sphere and the highlights (relume::lightsFromSphere,
// autoDetect) and crops each image around it.
void SphereImportDialog::startScan() {
    setBusy(true, tr("read"));
    std::vector<std::string> paths;
    for (const QString& p : paths_)
        paths.push_back(p.toStdString());
    runJob(
        [paths](Job& job, ScanResult& r) {
            const int n = int(paths.size());
            if (n == 0) {
                r.error = tr("No images were given.");
                return;
            }
            // 1. The overview (and every image's size checked on the way).
            auto first = relume::readImageInfo(paths[0]);
            if (!first) {
                r.error = QString::fromStdString(first.status().message());
                return;
            }
            const int W = first->width, H = first->height;
            const int s = std::max(1, (std::max(W, H) + kOverviewSide - 1) / kOverviewSide);
            const bool keep = s == 1 && double(W) * H * 3 * n <= kKeepBytes;
            auto frames = std::make_shared<std::vector<QImage>>(keep ? size_t(n) : 0);
            QImage over;
            std::vector<QString> errors(static_cast<size_t>(n));
            std::mutex mutex;
            int done = 0;
            relume::parallelFor(n, 0, [&](int i, int) {
                if (job.cancel.load())
                    return;
                auto raw = relume::readImage(paths[size_t(i)]);
                if (raw && (raw->info.width != W || raw->info.height != H)) {
                    errors[size_t(i)] = tr("%1: the image is %2x%3, the others are %4x%5 (as %6)")
                                            .arg(QString::fromStdString(paths[size_t(i)]))
                                            .arg(raw->info.width)
                                            .arg(raw->info.height)
                                            .arg(W)
                                            .arg(H)
                                            .arg(QString::fromStdString(paths[0]));
                } else if (!raw) {
                    errors[size_t(i)] = QString::fromStdString(raw.status().message());
                }
                if (!errors[size_t(i)].isEmpty()) {
                    job.cancel.store(true);
                    return;
                }
                QImage img = displayRegion(*raw, 0, 0, W, H, s);
                std::lock_guard<std::mutex> lock(mutex);
                if (over.isNull()) {
                    over = img.copy();
                } else {
                    for (int y = 0; y < img.height(); ++y) {
                        uchar* o = over.scanLine(y);
                        const uchar* v = img.constScanLine(y);
                        for (int x = 0; x < img.width() * 3; ++x)
                            o[x] = std::max(o[x], v[x]);
                    }
                }
                if (keep)
                    (*frames)[size_t(i)] = std::move(img);
                job.progress(tr("read"), 0.3 * double(++done) / n);
            });
            for (const QString& e : errors)
                if (!e.isEmpty()) {
                    r.error = e;
                    return;
                }
            if (job.cancel.load()) {
                r.cancelled = true;
                return;
            }
            r.frame = QSize(W, H);
            r.overview = over;
            r.overviewScale = s;
            if (keep)
                r.frames = frames;
            // 2. The sphere and the highlights: the core's call, as relume-cli lights makes it.
            relume::SphereLightsOptions o;
            o.autoDetect = true;
            auto found =
                relume::lightsFromSphere(paths, o, [&job](std::string_view stage, double f) {
                    return job.progress(QString::fromUtf8(stage.data(), int(stage.size())),
                                        0.3 + 0.6 * f);
                });
            if (!found) {
                if (found.status().code() == relume::ErrorCode::Cancelled || job.cancel.load()) {
                    r.cancelled = true;
                    return;
                }
                // No convincing circle: the user places it.
                r.detected = false;
                r.detectionText = QString::fromStdString(found.status().message());
                r.circle = {W / 2.0 - 0.5, H / 2.0 - 0.5, std::max(3.0, std::min(W, H) / 8.0)};
                return;
            }
            r.detected = true;
            r.detectionText = QString::fromStdString(found->detection.describe());
            r.circle = found->circle;
            r.highlights = found->highlights;
            // 3. The crops around the sphere.
            r.haveHighlights = cropAll(job, paths, r.circle, r.frames, 0.9, 0.1, r);
        },
        true);
}

// The highlights of the circle as it is now (relume::lightsFromSphere with the circle given, as
// relume-cli lights --sphere X,Y,R), and the crops around it.
void SphereImportDialog::startHighlights() {
    setBusy(true, tr("highlights"));
    std::vector<std::string> paths;
    for (const QString& p : paths_)
        paths.push_back(p.toStdString());
    const relume::SphereCircle circle = circle_;
    runJob(
        [paths, circle, frames = frames_](Job& job, ScanResult& r) {
            relume::SphereLightsOptions o;
            o.autoDetect = false;
            o.circle = circle;
            auto found =
                relume::lightsFromSphere(paths, o, [&job](std::string_view stage, double f) {
                    return job.progress(QString::fromUtf8(stage.data(), int(stage.size())),
                                        0.8 * f);
                });
            if (!found) {
                if (found.status().code() == relume::ErrorCode::Cancelled || job.cancel.load())
                    r.cancelled = true;
                else
                    r.error = QString::fromStdString(found.status().message());
                return;
            }
            r.circle = circle;
            r.highlights = found->highlights;
            r.haveHighlights = cropAll(job, paths, circle, frames, 0.8, 0.2, r);
        },
        false);
}

void SphereImportDialog::onJobDone(const std::shared_ptr<ScanResult>& r, bool scan) {
    job_.reset();
    if (scan)
        scanned_ = true;
    message_->setVisible(!r->error.isEmpty());
    message_->setText(r->error);
    if (scan && !r->error.isEmpty())
        scanError_ = r->error;
    if (scan && !r->cancelled && r->error.isEmpty()) {
        frame_ = r->frame;
        overview_ = r->overview;
        overviewScale_ = r->overviewScale;
        frames_ = r->frames;
        circleView_->setFrameSize(frame_);
        circleView_->setImage(overview_, QPointF(0, 0), overviewScale_);
        detected_ = r->detected;
        detectionText_ = r->detectionText;
        detection_->setText(r->detected
                                ? tr("Sphere found at %1.").arg(r->detectionText)
                                : tr("No sphere found automatically: %1. Place the circle on "
                                     "the sphere by hand.")
                                      .arg(r->detectionText));
        circle_ = r->circle;
        refreshCircleControls();
    } else if (scan && r->cancelled) {
        circleView_->setPlaceholder(tr("Stopped before the images were read."));
    } else if (scan) {
        circleView_->setPlaceholder(tr("The images cannot be used: %1").arg(r->error));
    }
    if (!r->cancelled && r->error.isEmpty() && r->haveHighlights) {
        for (size_t i = 0; i < entries_.size(); ++i) {
            entries_[i].detected =
                i < r->highlights.size() ? r->highlights[i] : relume::Highlight{};
            entries_[i].crop = i < r->crops.size() ? r->crops[i] : Crop{};
        }
        highlightsCircle_ = r->circle;
        haveHighlights_ = true;
        refreshTable();
    }
    setBusy(false);
    if (scan)
        emit scanFinished();
    if (!scan && goToHighlights_) {
        goToHighlights_ = false;
        if (!r->cancelled && r->error.isEmpty()) {
            pages_->setCurrentIndex(1);
            back_->show();
            open_->show();
            next_->setDefault(false);
            open_->setDefault(true);
            if (table_->rowCount() > 0 && table_->currentRow() < 0)
                selectRow(0);
            refreshSummary();
            emit highlightsReady();
        }
    }
}

void SphereImportDialog::refreshCircleControls() {
    updating_ = true;
    cx_->setMaximum(std::max(1, frame_.width()));
    cy_->setMaximum(std::max(1, frame_.height()));
    radius_->setMaximum(std::max(3.0, std::min(frame_.width(), frame_.height()) / 2.0));
    cx_->setValue(circle_.cx);
    cy_->setValue(circle_.cy);
    radius_->setValue(circle_.radius);
    updating_ = false;
    circleView_->setCircle(circle_);
}

void SphereImportDialog::setCircle(const relume::SphereCircle& c) {
    if (sameCircle(c, circle_))
        return;
    circle_ = c;
    detected_ = false;
    refreshCircleControls();
}

void SphereImportDialog::findHighlights() {
    if (busy_ || frame_.isEmpty())
        return;
    message_->hide();
    if (haveHighlights_ && sameCircle(circle_, highlightsCircle_)) {
        pages_->setCurrentIndex(1);
        back_->show();
        open_->show();
        open_->setDefault(true);
        if (table_->rowCount() > 0 && table_->currentRow() < 0)
            selectRow(0);
        refreshTable();
        emit highlightsReady();
        return;
    }
    goToHighlights_ = true;
    startHighlights();
}

void SphereImportDialog::backToSphere() {
    pages_->setCurrentIndex(0);
    back_->hide();
    open_->hide();
    next_->setDefault(true);
}

void SphereImportDialog::selectRow(int row) {
    if (row < 0 || row >= table_->rowCount())
        return;
    table_->setCurrentCell(row, ColImage);
    table_->scrollToItem(table_->item(row, ColImage));
    refreshCrop();
}

void SphereImportDialog::setManualHighlight(int row, double x, double y) {
    if (row < 0 || size_t(row) >= entries_.size())
        return;
    Entry& e = entries_[size_t(row)];
    e.manual = true;
    e.manualX = x;
    e.manualY = y;
    e.excluded = false;
    refreshRow(row);
    refreshCrop();
    refreshSummary();
}

void SphereImportDialog::clearManualHighlight(int row) {
    if (row < 0 || size_t(row) >= entries_.size())
        return;
    entries_[size_t(row)].manual = false;
    refreshRow(row);
    refreshCrop();
    refreshSummary();
}

void SphereImportDialog::setExcluded(int row, bool excluded) {
    if (row < 0 || size_t(row) >= entries_.size())
        return;
    entries_[size_t(row)].excluded = excluded;
    refreshRow(row);
    refreshCrop();
    refreshSummary();
}

void SphereImportDialog::refreshTable() {
    updating_ = true;
    table_->setRowCount(int(entries_.size()));
    updating_ = false;
    for (int i = 0; i < int(entries_.size()); ++i)
        refreshRow(i);
    refreshCrop();
    refreshSummary();
}

void SphereImportDialog::refreshRow(int i) {
    if (i < 0 || size_t(i) >= entries_.size())
        return;
    updating_ = true;
    const Entry& e = entries_[size_t(i)];
    const bool has = e.manual || e.detected.found;
    const Eigen::Vector3d d = direction(i);
    auto set = [&](int col, const QString& text) {
        QTableWidgetItem* it = table_->item(i, col);
        if (!it) {
            it = new QTableWidgetItem;
            table_->setItem(i, col, it);
        }
        it->setText(text);
        if (col != ColImage && col != ColStatus)
            it->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
        it->setForeground(QBrush());
        it->setBackground(QBrush());
        return it;
    };
    QTableWidgetItem* name = set(ColImage, fileNameOf(e.path));
    name->setFlags((has ? Qt::ItemIsUserCheckable : Qt::NoItemFlags) | Qt::ItemIsEnabled |
                   Qt::ItemIsSelectable);
    name->setCheckState(usable(i) ? Qt::Checked : Qt::Unchecked);
    name->setToolTip(e.path);
    if (has) {
        set(ColElevation, QStringLiteral("%1°").arg(relume::elevationDeg(d), 0, 'f', 1));
        set(ColAzimuth, QStringLiteral("%1°").arg(azimuthDeg(d), 0, 'f', 1));
        QTableWidgetItem* conf =
            set(ColConfidence,
                e.manual ? tr("by hand") : QString::number(e.detected.confidence, 'f', 2));
        if (!e.manual && e.detected.confidence < kLowConfidence)
            conf->setBackground(QColor(255, 200, 120));
        set(ColDirection, QStringLiteral("%1, %2, %3")
                              .arg(d.x(), 0, 'f', 3)
                              .arg(d.y(), 0, 'f', 3)
                              .arg(d.z(), 0, 'f', 3));
    } else {
        for (int c : {int(ColElevation), int(ColAzimuth), int(ColConfidence), int(ColDirection)})
            set(c, QStringLiteral("–"));
    }
    QString status;
    if (e.excluded && has)
        status = tr("left out");
    else if (e.manual)
        status = tr("set by hand");
    else if (e.detected.found)
        status =
            e.detected.confidence < kLowConfidence ? tr("found (low confidence)") : tr("found");
    else
        status = tr("no highlight: %1").arg(QString::fromStdString(e.detected.reason));
    QTableWidgetItem* st = set(ColStatus, status);
    st->setToolTip(status);
    if (!has)
        st->setForeground(QColor(176, 0, 32));
    else if (e.excluded)
        st->setForeground(palette().color(QPalette::PlaceholderText));
    updating_ = false;
}

void SphereImportDialog::refreshCrop() {
    const int row = currentRow();
    std::vector<std::pair<int, Eigen::Vector3d>> pts;
    for (int i = 0; i < int(entries_.size()); ++i)
        if (usable(i))
            pts.push_back({i, direction(i)});
    plot_->setPoints(std::move(pts), row);
    if (row < 0 || size_t(row) >= entries_.size()) {
        cropView_->setImage({});
        rowInfo_->clear();
        return;
    }
    const Entry& e = entries_[size_t(row)];
    cropView_->setImage(e.crop.image, e.crop.origin, e.crop.scale);
    cropView_->setCircle(circle_);
    std::vector<SphereView::Marker> marks;
    if (e.detected.found)
        marks.push_back({e.detected.x, e.detected.y,
                         e.manual ? QColor(170, 170, 170) : QColor(60, 230, 90), !e.manual});
    if (e.manual)
        marks.push_back({e.manualX, e.manualY, QColor(255, 140, 0), true});
    cropView_->setMarkers(std::move(marks));
    QString info = QStringLiteral("<b>%1</b>: ").arg(fileNameOf(e.path).toHtmlEscaped());
    if (e.manual)
        info += tr("highlight set by hand at %1, %2")
                    .arg(e.manualX, 0, 'f', 1)
                    .arg(e.manualY, 0, 'f', 1);
    else if (e.detected.found)
        info += tr("highlight at %1, %2: %3 px, spread %4°, peak %5, %6 blob(s)")
                    .arg(e.detected.x, 0, 'f', 1)
                    .arg(e.detected.y, 0, 'f', 1)
                    .arg(e.detected.pixels)
                    .arg(e.detected.spreadDeg, 0, 'f', 1)
                    .arg(e.detected.peak, 0, 'f', 2)
                    .arg(e.detected.blobs);
    else
        info += tr("no highlight found (%1). Click it on the sphere if it is there.")
                    .arg(QString::fromStdString(e.detected.reason).toHtmlEscaped());
    rowInfo_->setText(info);
    updating_ = true;
    exclude_->setChecked(e.excluded);
    exclude_->setEnabled(e.manual || e.detected.found);
    useDetected_->setEnabled(e.manual);
    updating_ = false;
}

QString SphereImportDialog::summaryText() const {
    int found = 0, manual = 0, excluded = 0;
    QStringList none;
    for (const Entry& e : entries_) {
        found += e.detected.found ? 1 : 0;
        manual += e.manual ? 1 : 0;
        excluded += e.excluded && (e.manual || e.detected.found) ? 1 : 0;
        if (!e.detected.found && !e.manual)
            none << fileNameOf(e.path);
    }
    QString s = tr("%1 of %2 images will be written: highlight found in %3, set by hand in %4, "
                   "%5 left out.")
                    .arg(usableCount())
                    .arg(entries_.size())
                    .arg(found)
                    .arg(manual)
                    .arg(excluded);
    if (!none.isEmpty())
        s += QLatin1Char(' ') +
             tr("No highlight in %1: %2.").arg(none.size()).arg(none.join(QStringLiteral(", ")));
    return s;
}

void SphereImportDialog::refreshSummary() {
    summary_->setText(summaryText());
    open_->setEnabled(!busy_ && usableCount() > 0);
}

bool SphereImportDialog::writeLightFile(QString* error) {
    auto fail = [&](const QString& m) {
        message_->setText(m);
        message_->show();
        if (error)
            *error = m;
        return false;
    };
    if (!haveHighlights_)
        return fail(tr("Find the highlights first."));
    const QString lp = lpPath_->text().trimmed();
    if (lp.isEmpty())
        return fail(tr("Give the light file's path."));
    // What the core writes: the images found, with the user's corrections.
    relume::SphereLightsResult r;
    r.circle = circle_;
    r.width = frame_.width();
    r.height = frame_.height();
    for (int i = 0; i < int(entries_.size()); ++i) {
        const Entry& e = entries_[size_t(i)];
        relume::Highlight h = e.detected;
        if (e.manual) {
            h.found = true;
            h.x = e.manualX;
            h.y = e.manualY;
            h.normal = relume::sphereNormalAt(circle_, e.manualX, e.manualY);
            h.direction = relume::mirrorLight(h.normal);
            h.confidence = 1.0;
        }
        if (!usable(i))
            h.found = false;
        r.paths.push_back(QFileInfo(e.path).absoluteFilePath().toStdString());
        r.highlights.push_back(h);
    }
    int written = 0;
    const relume::Status s = relume::writeSphereLightFile(lp.toStdString(), r, 0.0, &written);
    if (!s)
        return fail(QString::fromStdString(s.message()));
    message_->hide();
    emit lightFileWritten(lp);
    return true;
}

void SphereImportDialog::accept() {
    if (busy_)
        return;
    if (writeLightFile())
        QDialog::accept();
}

void SphereImportDialog::reject() {
    cancelJob();
    QDialog::reject();
}

SphereImportDialog* startSphereImport(QWidget* parent, const QStringList& images,
                                      const QString& note,
                                      std::function<void(const QString&)> open) {
    auto* d = new SphereImportDialog(images, note, parent);
    d->setAttribute(Qt::WA_DeleteOnClose);
    QObject::connect(d, &SphereImportDialog::lightFileWritten, d, [open](const QString& lp) {
        if (open)
            open(lp);
    });
    d->open();
    return d;
}

void sphereImportFromFileDialog(QWidget* parent, std::function<void(const QString&)> open) {
    const QStringList files = QFileDialog::getOpenFileNames(
        parent, QObject::tr("Images with a reflective sphere in the frame"),
        AppSettings::lastFolder(),
        QObject::tr("Images (*.png *.jpg *.jpeg *.tif *.tiff *.exr *.bmp *.tga *.hdr "
                    "*.PNG *.JPG *.JPEG *.TIF *.TIFF);;All files (*)"));
    if (files.isEmpty())
        return;
    AppSettings::setLastFolder(QFileInfo(files[0]).absolutePath());
    QStringList sorted = files;
    sorted.sort();
    startSphereImport(parent, sorted, {}, std::move(open));
}

bool offerSphereImport(QWidget* parent, const QString& path,
                       std::function<void(const QString&)> open) {
    if (!QFileInfo(path).isDir())
        return false;
    if (relume::findLightFile(path.toStdString()))
        return false; // it has a light file: opened as usual
    auto files = relume::listImageFiles(path.toStdString());
    if (!files || files->size() < 2)
        return false;
    QStringList images;
    for (const std::string& f : *files)
        images << QString::fromStdString(f);
    startSphereImport(parent, images,
                      QObject::tr("%1 holds %2 images but no light file. If a reflective sphere "
                                  "is in the frame, the lights can be read from its highlights.")
                          .arg(QDir::toNativeSeparators(path))
                          .arg(images.size()),
                      std::move(open));
    return true;
}

} // namespace relume::ui
