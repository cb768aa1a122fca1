#include "panels/tiles/tile_panel.h"

#include "models/tile_model.h"
#include "util/color_maps.h"
#include "util/format.h"
#include "widgets/adaptive_splitter.h"
#include "widgets/coefficient_map.h"
#include "widgets/image_view.h"
#include "widgets/plot_widget.h"

#include "relume/light_grid.h"

#include <QComboBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QItemSelectionModel>
#include <QLabel>
#include <QPainter>
#include <QSignalBlocker>
#include <QSortFilterProxyModel>
#include <QSplitter>
#include <QTableView>
#include <QToolButton>
#include <QVBoxLayout>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace relume::ui {

TilePanel::TilePanel(TileModel* tiles, QWidget* parent) : QWidget(parent), tiles_(tiles) {
    view_ = new ImageView(this);
    view_->setPlaceholder(tr("Open a data set, then click a tile"));
    overlay_ = new QComboBox(this);
    overlay_->addItem(tr("No overlay"), int(Overlay::None));
    overlay_->addItem(tr("Error per tile (PSNR)"), int(Overlay::Error));
    overlay_->addItem(tr("Bytes per tile"), int(Overlay::Bytes));
    overlay_->addItem(tr("Rank map (components kept)"), int(Overlay::Rank));
    overlay_->setObjectName(QStringLiteral("tileOverlayBox"));
    overlay_->setCurrentIndex(1);
    // The longest entry does not set the panel's minimum width (the Grid button shares the row).
    overlay_->setSizeAdjustPolicy(QComboBox::AdjustToMinimumContentsLengthWithIcon);
    overlay_->setMinimumContentsLength(12);
    gridButton_ = new QToolButton(this);
    gridButton_->setObjectName(QStringLiteral("tileGridButton"));
    gridButton_->setText(tr("Grid"));
    gridButton_->setCheckable(true);
    gridButton_->setChecked(true);
    gridButton_->setToolTip(tr("Show the tile grid over the image (View → Tile Grid)"));
    legend_ = new QLabel(this);
    legend_->setFixedHeight(16);
    legend_->setScaledContents(true);
    // Scaled to the panel's width: its pixmap's 480 px must not set the dock's minimum width.
    legend_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Fixed);
    legend_->setMinimumWidth(64);
    legend_->setPixmap(QPixmap::fromImage(::relume::ui::legendImage(false, 256, 1)));
    legendText_ = new QLabel(this);
    legendText_->setWordWrap(true);
    hover_ = new QLabel(this);
    hover_->setObjectName(QStringLiteral("tileHoverLabel"));
    hover_->setTextInteractionFlags(Qt::TextSelectableByMouse);
    detail_ = new QLabel(this);
    detail_->setWordWrap(true);
    detail_->setTextInteractionFlags(Qt::TextSelectableByMouse);
    detail_->setAlignment(Qt::AlignTop | Qt::AlignLeft);
    spectrum_ = new PlotWidget(this);
    spectrum_->setTitle(tr("Singular values"));
    spectrum_->setAxisLabels(tr("order j"), tr("s_j"));
    spectrum_->setLogY(true);
    spectrum_->setIntegerX(true);
    spectrum_->setEmptyText(tr("Click a tile"));
    coefMap_ = new CoefficientMap(this);
    coefMap_->setObjectName(QStringLiteral("tileCoefficientMap"));
    coefMap_->setEmptyText(tr("Click a tile"));
    component_ = new QComboBox(this);
    component_->setObjectName(QStringLiteral("tileComponentBox"));
    component_->setToolTip(tr("The component whose coefficients the map shows"));
    proxy_ = new QSortFilterProxyModel(this);
    proxy_->setSourceModel(tiles_);
    proxy_->setSortRole(TileModel::SortRole);
    table_ = new QTableView(this);
    table_->setModel(proxy_);
    table_->setSortingEnabled(true);
    table_->setSelectionBehavior(QAbstractItemView::SelectRows);
    table_->setSelectionMode(QAbstractItemView::SingleSelection);
    table_->verticalHeader()->hide();
    table_->verticalHeader()->setDefaultSectionSize(table_->fontMetrics().height() + 4);
    table_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
    table_->sortByColumn(TileModel::Psnr, Qt::AscendingOrder);

    auto* left = new QWidget(this);
    auto* ll = new QVBoxLayout(left);
    ll->setContentsMargins(0, 0, 0, 0);
    auto* bar = new QHBoxLayout; // the Grid button first: on screen in the narrowest dock
    bar->addWidget(gridButton_);
    bar->addWidget(overlay_, 1);
    ll->addLayout(bar);
    ll->addWidget(view_, 1);
    ll->addWidget(legend_);
    ll->addWidget(legendText_);
    ll->addWidget(hover_);
    // Details: the text over the table on one side, the two plots on the other.
    auto* textAndTable = new QWidget(this);
    auto* tl = new QVBoxLayout(textAndTable);
    tl->setContentsMargins(0, 0, 0, 0);
    tl->addWidget(detail_);
    tl->addWidget(table_, 1);
    auto* mapBox = new QWidget(this);
    auto* ml = new QVBoxLayout(mapBox);
    ml->setContentsMargins(0, 0, 0, 0);
    auto* mapBar = new QHBoxLayout;
    mapBar->addWidget(new QLabel(tr("Coefficients over the light dome:"), mapBox), 1);
    mapBar->addWidget(component_);
    ml->addLayout(mapBar);
    ml->addWidget(coefMap_, 1);
    auto* plotsBox = new QSplitter(Qt::Vertical, this);
    plotsBox->addWidget(spectrum_);
    plotsBox->addWidget(mapBox);
    auto* info = new QSplitter(Qt::Vertical, this);
    info->addWidget(plotsBox);
    info->addWidget(textAndTable);
    auto* split = new AdaptiveSplitter(this);
    split->addWidget(left);
    split->addWidget(info);
    split->setInner(info);
    split->setStretchFactor(0, 3);
    split->setStretchFactor(1, 2);
    auto* top = new QVBoxLayout(this);
    top->setContentsMargins(4, 4, 4, 4);
    top->addWidget(split);

    connect(overlay_, &QComboBox::currentIndexChanged, this, [this] { updateOverlay(); });
    connect(gridButton_, &QToolButton::toggled, this, &TilePanel::setGridShown);
    connect(component_, &QComboBox::currentIndexChanged, this, [this] { updateDetail(); });
    connect(view_, &ImageView::clicked, this, [this](QPoint p) {
        if (!snap_)
            return;
        selectTile(snap_->model->layout.blockOf(p.x(), p.y()));
    });
    connect(table_->selectionModel(), &QItemSelectionModel::currentRowChanged, this,
            [this](const QModelIndex& cur) {
                if (!cur.isValid())
                    return;
                const int t = proxy_->mapToSource(cur).row();
                if (t != tile_)
                    selectTile(t);
            });
    connect(view_, &ImageView::hovered, this, &TilePanel::hoverPixel);
    connect(tiles_, &QAbstractItemModel::modelReset, this, &TilePanel::onSnapshot);
}

void TilePanel::onSnapshot() {
    snap_ = tiles_->snapshot();
    base_ = baseImage();
    view_->setImage(base_);
    view_->setGrid(snap_ ? snap_->model->layout.block : 0);
    if (snap_ && (tile_ < 0 || tile_ >= tiles_->tileCount())) {
        const auto& st = snap_->stats();
        tile_ = st.evaluated ? std::clamp(st.metrics.worstTile, 0, tiles_->tileCount() - 1) : 0;
    }
    if (!snap_)
        tile_ = -1;
    hover_->clear();
    view_->setToolTip(QString());
    // One entry per component, the selection kept when it still exists.
    {
        const int keep = std::max(0, component_->currentIndex());
        const QSignalBlocker block(component_);
        component_->clear();
        const int n = snap_ ? snap_->model->components() : 0;
        const int k = snap_ ? snap_->model->k : 0;
        for (int j = 0; j < n; ++j)
            component_->addItem(snap_->model->groups() == 3
                                    ? tr("a%1 (%2)").arg(j % k + 1).arg(channelName(j / k))
                                    : tr("a%1").arg(j + 1),
                                j);
        component_->setCurrentIndex(n > 0 ? std::min(keep, n - 1) : -1);
    }
    updateOverlay();
    selectTile(tile_);
}

void TilePanel::setGridShown(bool shown) {
    view_->setGridShown(shown);
    if (gridButton_->isChecked() != shown)
        gridButton_->setChecked(shown);
}

bool TilePanel::gridShown() const {
    return view_->gridShown();
}

void TilePanel::setComponent(int comp) {
    const int i = component_->findData(comp);
    if (i >= 0)
        component_->setCurrentIndex(i);
}

std::vector<int> TilePanel::rankMapValues() const {
    return tiles_->rankMap();
}

int TilePanel::rankScaleTop() const {
    const std::vector<int> ranks = tiles_->rankMap();
    return ranks.empty() ? std::max(1, tiles_->maxRank())
                         : std::max(1, *std::max_element(ranks.begin(), ranks.end()));
}

QRgb TilePanel::rankColor(int rank) const {
    const int top = rankScaleTop();
    return heatColor(float(std::clamp(rank, 0, top)) / float(top));
}

QString TilePanel::tileTip(int tile) const {
    if (!snap_ || tile < 0 || tile >= tiles_->tileCount())
        return {};
    const auto& m = *snap_->model;
    const auto& L = m.layout;
    QString rank = tr("rank %1 of %2").arg(tiles_->tileRank(tile)).arg(tiles_->maxRank());
    if (m.groups() == 3)
        rank += tr(" (Y %1, Cr %2, Cb %3)")
                    .arg(tiles_->tileRank(0, tile))
                    .arg(tiles_->tileRank(1, tile))
                    .arg(tiles_->tileRank(2, tile));
    QString text = tr("Tile %1: %2").arg(tileName(tile, L.blocksX, L.block)).arg(rank);
    if (snap_->evaluated())
        text += tr(" · PSNR %1").arg(formatDb(tiles_->tilePsnr(tile)));
    if (size_t(tile) < snap_->stats().tiles.size())
        text += tr(" · %1 bytes").arg(tiles_->tileBytes(tile), 0, 'f', 0);
    return text;
}

QString TilePanel::hoverText() const {
    return hover_->text();
}

QString TilePanel::legendText() const {
    return legendText_->text();
}

void TilePanel::hoverPixel(QPoint p) {
    QString text;
    if (snap_ && p.x() >= 0 && p.y() >= 0 && p.x() < snap_->model->layout.width &&
        p.y() < snap_->model->layout.height)
        text = tileTip(snap_->model->layout.blockOf(p.x(), p.y()));
    hover_->setText(text);
    view_->setToolTip(text);
}

QImage TilePanel::legendImage() const {
    return legend_->pixmap().toImage();
}

// The rank map's legend: one cell per rank 0..maxRank, numbered.
static QImage rankLegend(const TilePanel& panel, int maxRank) {
    const int cells = maxRank + 1;
    const int w = 480, h = 16;
    QImage img(w, h, QImage::Format_RGB32);
    img.fill(Qt::white);
    QPainter p(&img);
    QFont f = p.font();
    f.setPixelSize(11);
    p.setFont(f);
    const int every = std::max(1, (cells + 23) / 24); // at most ~24 numbers
    for (int r = 0; r <= maxRank; ++r) {
        const int x0 = r * w / cells, x1 = (r + 1) * w / cells;
        const QColor c = QColor::fromRgb(panel.rankColor(r));
        p.fillRect(QRect(x0, 0, x1 - x0, h), c);
        if (r % every == 0 || r == maxRank) {
            p.setPen(c.lightness() > 140 ? Qt::black : Qt::white);
            p.drawText(QRect(x0, 0, x1 - x0, h), Qt::AlignCenter, QString::number(r));
        }
    }
    return img;
}

QImage TilePanel::baseImage() const {
    if (!snap_)
        return {};
    const auto& m = *snap_->model;
    if (m.meanRgb.size() < m.planeSize() * 3)
        return {};
    // As the source files would show it (stored values are display values already).
    std::vector<float> scratch;
    bool curve = false;
    const float* shown = meanForDisplay(m, m.meanRgb.data(), m.planeSize() * 3, scratch, curve);
    return rgbImage(shown, m.layout.paddedWidth, m.layout.width, m.layout.height,
                    curve ? relume::Transfer::SRGB : relume::Transfer::Linear);
}

std::vector<double> TilePanel::overlayValues(Overlay o) const {
    std::vector<double> v;
    const int n = tiles_->tileCount();
    if (o == Overlay::None || n == 0)
        return v;
    v.resize(size_t(n));
    for (int t = 0; t < n; ++t)
        v[size_t(t)] = o == Overlay::Error   ? tiles_->tilePsnr(t)
                       : o == Overlay::Bytes ? tiles_->tileBytes(t)
                                             : double(tiles_->tileRank(t));
    return v;
}

QImage TilePanel::heatMapImage(Overlay o) const {
    const auto v = overlayValues(o);
    if (v.empty() || !snap_)
        return {};
    const auto& L = snap_->model->layout;
    QImage img(L.blocksX, L.blocksY, QImage::Format_ARGB32);
    if (o == Overlay::Rank) {
        // The scale runs from 0 to the highest rank here, not to the cap k: under profile rd
        // the cap (32) is far above what blocks keep (3 to 14 on a real capture), and ranks 4
        // and 5 would read as one colour.
        for (int t = 0; t < int(v.size()); ++t)
            img.setPixel(t % L.blocksX, t / L.blocksX, rankColor(int(v[size_t(t)])));
        return img;
    }
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    const double range = std::max(*hi - *lo, 1e-12);
    for (int t = 0; t < int(v.size()); ++t) {
        // Error: the worst (lowest PSNR) tile is the hottest.
        double u = (v[size_t(t)] - *lo) / range;
        if (o == Overlay::Error)
            u = 1.0 - u;
        img.setPixel(t % L.blocksX, t / L.blocksX, heatColor(float(u)));
    }
    return img;
}

void TilePanel::setOverlay(Overlay o) {
    overlay_->setCurrentIndex(overlay_->findData(int(o)));
}
TilePanel::Overlay TilePanel::overlay() const {
    return Overlay(overlay_->currentData().toInt());
}

void TilePanel::updateOverlay() {
    const Overlay o = overlay();
    const auto v = overlayValues(o);
    const bool noError = o == Overlay::Error && snap_ && !snap_->evaluated();
    if (v.empty() || noError) {
        view_->setOverlay({});
        legend_->setVisible(false);
        legendText_->setText(noError ? tr("No per-tile error: a bundle has no source images")
                                     : QString());
        return;
    }
    const auto& L = snap_->model->layout;
    view_->setOverlay(heatMapImage(o), o == Overlay::Rank ? 0.65 : 0.55,
                      QSize(L.blocksX * L.block, L.blocksY * L.block));
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    legend_->setVisible(true);
    if (o == Overlay::Rank) {
        const int top = rankScaleTop();
        legend_->setPixmap(QPixmap::fromImage(rankLegend(*this, top)));
        legendText_->setText(
            tr("Components kept per block: 0 (the block is its mean) … %1, the most kept here "
               "(of at most %2, %3) · here %4 … %5 · mean rank %6")
                .arg(top)
                .arg(tiles_->maxRank())
                .arg(snap_->model->groups() == 3 ? tr("3k, channels summed") : tr("k"))
                .arg(*lo, 0, 'f', 0)
                .arg(*hi, 0, 'f', 0)
                .arg(meanRankOf(*snap_->model) * snap_->model->groups(), 0, 'f', 2));
        return;
    }
    legend_->setPixmap(QPixmap::fromImage(::relume::ui::legendImage(false, 256, 1)));
    legendText_->setText(
        o == Overlay::Error
            ? tr("dark: best %1   ·   bright: worst %2").arg(formatDb(*hi), formatDb(*lo))
            : tr("dark: %1 bytes   ·   bright: %2 bytes").arg(*lo, 0, 'f', 0).arg(*hi, 0, 'f', 0));
}

void TilePanel::selectTile(int tile) {
    if (!snap_ || tile < 0 || tile >= tiles_->tileCount()) {
        tile_ = -1;
        view_->setHighlight({});
        updateDetail();
        return;
    }
    tile_ = tile;
    const auto& L = snap_->model->layout;
    view_->setHighlight(
        QRect((tile % L.blocksX) * L.block, (tile / L.blocksX) * L.block, L.block, L.block));
    const QModelIndex src = tiles_->index(tile, 0);
    const QModelIndex idx = proxy_->mapFromSource(src);
    if (idx.isValid() && table_->currentIndex().row() != idx.row()) {
        table_->selectRow(idx.row());
        table_->scrollTo(idx);
    }
    updateDetail();
    emit tileSelected(tile);
}

QString TilePanel::detailText() const {
    return detail_->text();
}

void TilePanel::updateDetail() {
    if (!snap_ || tile_ < 0) {
        detail_->setText(tr("No tile selected."));
        spectrum_->setSeries({});
        coefMap_->clear();
        return;
    }
    const auto& m = *snap_->model;
    const auto& L = m.layout;
    const auto& tiles = snap_->stats().tiles;
    const TileStats* ts = size_t(tile_) < tiles.size() ? &tiles[size_t(tile_)] : nullptr;
    const int k = tiles_->tileK(tile_);
    detail_->setText(
        tr("<b>Tile %1</b>, %4×%4 px<br>k = %5 · rank %9 of %10 · %6 bytes · PSNR %7 "
           "· energy kept %8")
            .arg(tileName(tile_, L.blocksX, L.block))
            .arg(L.block)
            .arg(k)
            .arg(ts ? QString::number(ts->bytes, 'f', 0) : QStringLiteral("-"))
            .arg(formatDb(tiles_->tilePsnr(tile_)))
            .arg(ts ? QStringLiteral("%1 %").arg(tiles_->captured(tile_) * 100.0, 0, 'f', 3)
                    : QStringLiteral("-"))
            .arg(tiles_->tileRank(tile_))
            .arg(tiles_->maxRank()));
    // Spectrum: kept orders in colour, the rest in grey.
    std::vector<PlotSeries> spec;
    // Mixed: the orders this block kept (its rank); separated: the spectrum is of the Y PCA.
    const int keptOrders = m.groups() == 1 ? tiles_->tileRank(0, tile_) : snap_->settings.k;
    if (ts && !ts->singular.empty()) {
        PlotSeries kept{tr("kept"), QColor(220, 110, 30), {}, true, true, false, false};
        PlotSeries rest{tr("discarded"), QColor(150, 150, 150), {}, true, true, false, true};
        for (size_t i = 0; i < ts->singular.size(); ++i) {
            const double s = std::max(double(ts->singular[i]), 1e-12);
            PlotPoint pt{double(i + 1), s, tr("order %1: s = %2").arg(i + 1).arg(s, 0, 'g', 4)};
            (int(i) < keptOrders ? kept : rest).points.push_back(pt);
        }
        if (!rest.points.empty() && !kept.points.empty())
            rest.points.insert(rest.points.begin(), kept.points.back());
        spec.push_back(std::move(kept));
        if (rest.points.size() > 1)
            spec.push_back(std::move(rest));
    }
    spectrum_->setEmptyText(snap_->fromBundle ? tr("A bundle keeps no singular values")
                                              : tr("Click a tile"));
    spectrum_->setSeries(std::move(spec));
    PlotMarker kMark{double(snap_->settings.k) + 0.5, tr("k = %1").arg(snap_->settings.k)};
    kMark.labelAtBottom = true;
    spectrum_->setMarkers({kMark});
    // The selected component's coefficient at every captured light, over the light dome.
    const int j = component_->currentData().isValid() ? component_->currentData().toInt() : 0;
    constexpr double deg = 180.0 / std::numbers::pi;
    if (j >= 0 && j < m.components() && int(m.directions.size()) == m.count &&
        m.coeff.size() >= size_t(m.count) * m.components() * L.count()) {
        std::vector<double> values(size_t(m.count));
        std::vector<QString> tips(size_t(m.count));
        const QString name = component_->currentText();
        for (int i = 0; i < m.count; ++i) {
            double t = 0, ph = 0;
            relume::directionToAngles(m.directions[size_t(i)], t, ph);
            values[size_t(i)] = m.coefficient(i, j, tile_);
            tips[size_t(i)] =
                tr("light #%1%2 (θ %3°, φ %4°)\n%5 = %6")
                    .arg(i)
                    .arg(size_t(i) < m.names.size()
                             ? QStringLiteral(" ") + QString::fromStdString(m.names[size_t(i)])
                             : QString())
                    .arg(t * deg, 0, 'f', 1)
                    .arg(ph * deg, 0, 'f', 1)
                    .arg(name)
                    .arg(values[size_t(i)], 0, 'g', 4);
        }
        const int group = m.groups() == 3 ? j / m.k : 0;
        const int order = m.groups() == 3 ? j % m.k : j;
        QString title = tr("%1 of tile %2").arg(name, tileName(tile_, L.blocksX, L.block));
        if (order >= m.rankOf(group, tile_))
            title += tr(" (beyond its rank: 0)");
        coefMap_->setValues(m.directions, std::move(values), title, std::move(tips));
    } else {
        coefMap_->clear();
    }
}

} // namespace relume::ui
