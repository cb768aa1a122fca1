#include "panels/eigen/eigen_panel.h"

#include "models/plane_model.h"
#include "session/model_planes.h"
#include "session/studio_session.h"
#include "util/color_maps.h"
#include "util/format.h"
#include "widgets/adaptive_splitter.h"
#include "widgets/image_view.h"
#include "widgets/plot_widget.h"

#include <QComboBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QItemSelectionModel>
#include <QLabel>
#include <QScrollBar>
#include <QSplitter>
#include <QTableView>
#include <QToolButton>
#include <QVBoxLayout>

#include <algorithm>
#include <cmath>
#include <vector>

namespace relume::ui {

namespace {
constexpr int kTableWidth = 400; // every column of the plane table at its content's width
} // namespace

EigenPanel::EigenPanel(StudioSession* session, PlaneModel* planes, QWidget* parent)
    : QWidget(parent), session_(session), planes_(planes) {
    table_ = new QTableView(this);
    table_->setModel(planes_);
    table_->setSelectionBehavior(QAbstractItemView::SelectRows);
    table_->setSelectionMode(QAbstractItemView::SingleSelection);
    table_->verticalHeader()->hide();
    table_->verticalHeader()->setDefaultSectionSize(table_->fontMetrics().height() + 4);
    // The figures keep their width; the plane's name takes what is left (and elides), so that
    // every column is on screen in a narrow dock.
    table_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
    table_->horizontalHeader()->setSectionResizeMode(PlaneModel::Name, QHeaderView::Stretch);
    table_->horizontalHeader()->setStretchLastSection(false);
    table_->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
    table_->setTextElideMode(Qt::ElideRight);
    energy_ = new PlotWidget(this);
    energy_->setTitle(tr("Energy per component"));
    energy_->setAxisLabels(tr("component"), tr("energy (Σ s_j over tiles)"));
    energy_->setLogY(true);
    energy_->setIntegerX(true);

    compare_ = new QComboBox(this);
    compare_->addItem(tr("After quantisation"), int(Compare::After));
    compare_->addItem(tr("Before quantisation"), int(Compare::Before));
    compare_->addItem(tr("Before | after"), int(Compare::SideBySide));
    compare_->addItem(tr("Difference"), int(Compare::Difference));
    compare_->setToolTip(tr("Compare the selected eigenimage before and after quantisation"));
    compare_->setSizeAdjustPolicy(QComboBox::AdjustToMinimumContentsLengthWithIcon);
    compare_->setMinimumContentsLength(12);
    auto* zoomIn = new QToolButton(this);
    zoomIn->setText(QStringLiteral("+"));
    zoomIn->setToolTip(tr("Zoom in (wheel, Ctrl++)"));
    zoomIn->setShortcut(QKeySequence::ZoomIn);
    auto* zoomOut = new QToolButton(this);
    zoomOut->setText(QStringLiteral("−"));
    zoomOut->setToolTip(tr("Zoom out (wheel, Ctrl+-)"));
    zoomOut->setShortcut(QKeySequence::ZoomOut);
    auto* fit = new QToolButton(this);
    fit->setText(tr("Fit"));
    fit->setToolTip(tr("Fit to the window (double-click, Ctrl+0)"));
    fit->setShortcut(QKeySequence(tr("Ctrl+0")));
    gridButton_ = new QToolButton(this);
    gridButton_->setObjectName(QStringLiteral("eigenGridButton"));
    gridButton_->setText(tr("Grid"));
    gridButton_->setCheckable(true);
    gridButton_->setChecked(true);
    gridButton_->setToolTip(tr("Show the tile grid over the eigenimages (View → Tile Grid)"));
    viewA_ = new ImageView(this);
    viewB_ = new ImageView(this);
    viewA_->linkTo(viewB_);
    viewB_->hide();
    viewA_->setPlaceholder(tr("Open a data set to see its eigenimages"));
    legend_ = new QLabel(this);
    legend_->setFixedHeight(12);
    legend_->setScaledContents(true);
    legend_->setPixmap(QPixmap::fromImage(legendImage(true, 256, 1)));
    legend_->hide();
    scaleLabel_ = new QLabel(this);
    status_ = new QLabel(this);
    status_->setWordWrap(true);

    auto* bar = new QHBoxLayout;
    bar->addWidget(compare_, 1);
    bar->addWidget(zoomOut);
    bar->addWidget(zoomIn);
    bar->addWidget(fit);
    bar->addWidget(gridButton_);
    auto* views = new QHBoxLayout;
    views->addWidget(viewA_, 1);
    views->addWidget(viewB_, 1);
    auto* right = new QWidget(this);
    auto* rl = new QVBoxLayout(right);
    rl->setContentsMargins(0, 0, 0, 0);
    rl->addLayout(bar);
    rl->addLayout(views, 1);
    rl->addWidget(legend_);
    rl->addWidget(scaleLabel_);
    rl->addWidget(status_);
    auto* info = new QSplitter(Qt::Vertical, this);
    info->addWidget(table_);
    info->addWidget(energy_);
    info->setStretchFactor(0, 3);
    info->setStretchFactor(1, 2);
    auto* split = new AdaptiveSplitter(this);
    split->addWidget(right);
    split->addWidget(info);
    split->setInner(info);
    split->setStretchFactor(0, 3);
    split->setStretchFactor(1, 2);
    // The table shows every column: a short, wide panel stacks the image over the table rather
    // than squeezing the table beside it, and the energy plot goes under the table when the
    // panel is too narrow for both side by side.
    split->setRatio(2.0);
    split->setInnerMinWidth(kTableWidth + 240, kTableWidth);
    auto* top = new QVBoxLayout(this);
    top->setContentsMargins(4, 4, 4, 4);
    top->addWidget(split);

    connect(zoomIn, &QToolButton::clicked, this, [this] { viewA_->zoomBy(1.25); });
    connect(zoomOut, &QToolButton::clicked, this, [this] { viewA_->zoomBy(0.8); });
    connect(fit, &QToolButton::clicked, this, [this] { viewA_->fitToWindow(); });
    connect(gridButton_, &QToolButton::toggled, this, &EigenPanel::setGridShown);
    connect(compare_, &QComboBox::currentIndexChanged, this, [this] {
        if (compare() != Compare::After && !reference_)
            session_->requestEigenReference();
        showPlane();
    });
    connect(table_->selectionModel(), &QItemSelectionModel::currentRowChanged, this,
            [this](const QModelIndex& cur) {
                row_ = cur.row();
                showPlane();
            });
    connect(planes_, &QAbstractItemModel::modelReset, this,
            [this] { onSnapshot(planes_->snapshot()); });
    // While the first encode of a data set runs there is nothing to show yet: say so.
    connect(session_, &StudioSession::opened, this, [this](const DataInfo& opened) {
        viewA_->setPlaceholder(opened.hasImages ? tr("Encoding… the eigenimages appear when the "
                                                     "first encode is done")
                                                : tr("Open a data set to see its eigenimages"));
    });
    connect(session_, &StudioSession::eigenReferenceReady, this,
            [this](const EigenReferencePtr& ref) {
                if (snap_ && ref->key == pcaKey(snap_->settings)) {
                    reference_ = ref;
                    showPlane();
                }
            });
    for (auto* v : {viewA_, viewB_})
        connect(v, &ImageView::hovered, this, [this](QPoint p) {
            const float* d = planeData(row_, false);
            if (!d || p.x() < 0 || !snap_)
                return;
            const int pw = snap_->model->layout.paddedWidth;
            status_->setText(tr("pixel %1, %2: %3")
                                 .arg(p.x())
                                 .arg(p.y())
                                 .arg(d[size_t(p.y()) * pw + p.x()], 0, 'g', 4));
        });
}

void EigenPanel::onSnapshot(const SnapshotPtr& snap) {
    const int prevRow = row_;
    snap_ = snap;
    cacheModel_ = nullptr; // (a new model may sit where the last one was)
    if (reference_ && snap && reference_->key != pcaKey(snap->settings))
        reference_.reset();
    // Keep the selected row when it still exists.
    const int row = prevRow >= 0 && prevRow < planes_->rowCount() ? prevRow : planes_->rowOf(0, 0);
    table_->selectRow(std::max(0, row));
    row_ = std::max(0, row);
    if (compare() != Compare::After && !reference_)
        session_->requestEigenReference();
    updateEnergyPlot();
    showPlane();
}

void EigenPanel::selectPlane(int row) {
    table_->selectRow(row);
    row_ = row;
    showPlane();
}

void EigenPanel::setGridShown(bool shown) {
    viewA_->setGridShown(shown);
    viewB_->setGridShown(shown);
    if (gridButton_->isChecked() != shown)
        gridButton_->setChecked(shown);
}

bool EigenPanel::gridShown() const {
    return viewA_->gridShown();
}

void EigenPanel::setCompare(Compare c) {
    compare_->setCurrentIndex(compare_->findData(int(c)));
}
EigenPanel::Compare EigenPanel::compare() const {
    return Compare(compare_->currentData().toInt());
}

const float* EigenPanel::planeData(int row, bool before) const {
    const PlaneSummary* p = planes_->plane(row);
    if (!p || !snap_)
        return nullptr;
    const auto& m = *snap_->model;
    const size_t plane = m.planeSize();
    if (p->mean)
        return before ? nullptr : m.meanYcc.data() + size_t(p->channel) * plane;
    const size_t idx = size_t(p->comp) * 3 + p->channel;
    if (!before) { // a packed model's plane is built from its tiles, kept for the next call
        if (cacheModel_ != &m || cacheIndex_ != idx) {
            cachePlane_ = eigenPlaneYcc(m, p->comp, p->channel, planeCache_);
            cacheModel_ = &m;
            cacheIndex_ = idx;
        }
        return cachePlane_;
    }
    if (!reference_ || reference_->components != m.components() ||
        reference_->eigenYcc.size() < (idx + 1) * plane)
        return nullptr;
    return reference_->eigenYcc.data() + idx * plane;
}

QImage EigenPanel::planeImage(int row) const {
    const PlaneSummary* p = planes_->plane(row);
    const float* d = planeData(row, false);
    if (!p || !d)
        return {};
    const auto& m = *snap_->model;
    const auto& L = m.layout;
    if (p->mean && p->channel == 0) { // the mean's luminance as the source files would show it
        std::vector<float> scratch;
        bool curve = false;
        const float* shown = meanForDisplay(m, d, size_t(L.paddedWidth) * L.height, scratch, curve);
        return greyPlaneImage(shown, L.paddedWidth, L.width, L.height, curve);
    }
    return signedPlaneImage(d, L.paddedWidth, L.width, L.height, p->maxAbs);
}

void EigenPanel::showPlane() {
    comparePsnr_ = 0;
    const PlaneSummary* p = planes_->plane(row_);
    if (!p || !snap_) {
        viewA_->setImage({});
        viewB_->hide();
        legend_->hide();
        scaleLabel_->clear();
        status_->clear();
        return;
    }
    const auto& L = snap_->model->layout;
    const QString name =
        p->mean ? tr("Mean %1").arg(channelName(p->channel))
                : tr("Eigenimage %1, %2").arg(p->order + 1).arg(channelName(p->channel));
    const Compare mode = p->mean ? Compare::After : compare();
    const float* after = planeData(row_, false);
    const float* before = planeData(row_, true);
    const bool signedMap = !(p->mean && p->channel == 0);
    legend_->setVisible(signedMap);
    const size_t plane = snap_->model->planeSize();
    viewA_->setGrid(L.block);
    viewB_->setGrid(L.block);
    if (mode != Compare::After && !before) {
        viewA_->setImage(planeImage(row_));
        viewA_->setCaption(name + tr(" — after"));
        viewB_->hide();
        status_->setText(session_->info().hasImages
                             ? tr("Computing the unquantised eigenimages…")
                             : tr("A bundle has no source images to compute them from."));
        scaleLabel_->setText(tr("±%1").arg(p->maxAbs, 0, 'g', 3));
        return;
    }
    if (before) {
        double se = 0, lo = 1e30, hi = -1e30;
        for (size_t i = 0; i < plane; ++i) {
            const double d = double(after[i]) - before[i];
            se += d * d;
            lo = std::min(lo, double(before[i]));
            hi = std::max(hi, double(before[i]));
        }
        const double mse = se / double(plane), peak = std::max(hi - lo, 1e-12);
        comparePsnr_ = mse > 0 ? std::min(99.0, 10.0 * std::log10(peak * peak / mse)) : 99.0;
    }
    const float scale = std::max(p->maxAbs, 1e-12f);
    switch (mode) {
    case Compare::After:
        viewA_->setImage(planeImage(row_));
        viewA_->setCaption(p->mean ? name : name + tr(" — after"));
        viewB_->hide();
        break;
    case Compare::Before:
        viewA_->setImage(signedPlaneImage(before, L.paddedWidth, L.width, L.height, scale));
        viewA_->setCaption(name + tr(" — before"));
        viewB_->hide();
        break;
    case Compare::SideBySide:
        viewA_->setImage(signedPlaneImage(before, L.paddedWidth, L.width, L.height, scale));
        viewA_->setCaption(tr("before"));
        viewB_->setImage(planeImage(row_));
        viewB_->setCaption(tr("after"));
        viewB_->show();
        break;
    case Compare::Difference: {
        std::vector<float> diff(plane);
        float mx = 0;
        for (size_t i = 0; i < plane; ++i) {
            diff[i] = after[i] - before[i];
            mx = std::max(mx, std::abs(diff[i]));
        }
        viewA_->setImage(
            signedPlaneImage(diff.data(), L.paddedWidth, L.width, L.height, std::max(mx, 1e-12f)));
        viewA_->setCaption(name + tr(" — after − before"));
        viewB_->hide();
        scaleLabel_->setText(tr("colour scale ±%1 (difference)").arg(mx, 0, 'g', 3));
        break;
    }
    }
    if (mode != Compare::Difference)
        scaleLabel_->setText(signedMap ? tr("colour scale ±%1").arg(scale, 0, 'g', 3)
                                       : tr("luminance, sRGB view"));
    QString s = tr("%1: energy %2").arg(name).arg(p->energy, 0, 'g', 4);
    if (p->rate > 0)
        s += tr(", coded at %1 bits/pixel").arg(p->rate, 0, 'f', 2);
    if (before)
        s += tr(", quantisation PSNR %1 (peak = range before)").arg(formatDb(comparePsnr_));
    status_->setText(s);
}

void EigenPanel::updateEnergyPlot() {
    std::vector<PlotSeries> series;
    if (snap_) {
        const QColor colors[3] = {QColor(60, 60, 60), QColor(200, 50, 50), QColor(50, 90, 200)};
        for (int c = 0; c < 3; ++c) {
            PlotSeries s;
            s.name = channelName(c);
            s.color = colors[c];
            for (const auto& p : snap_->planes())
                if (!p.mean && p.channel == c && p.energy > 0) {
                    const int order = p.order;
                    s.points.push_back({double(order + 1), p.energy,
                                        tr("component %1, %2: energy %3")
                                            .arg(order + 1)
                                            .arg(channelName(c))
                                            .arg(p.energy, 0, 'g', 4)});
                }
            if (!s.points.empty())
                series.push_back(std::move(s));
        }
    }
    energy_->setSeries(std::move(series));
}

} // namespace relume::ui
