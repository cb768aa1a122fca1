// Tile inspection: the image with a heat map of error (or bytes) per tile; a click selects a
// tile and shows its singular-value spectrum, its k, bytes and error, and its coefficient curves
// over the light grid. The table of all tiles sorts by any column (worst tiles first).
#pragma once

#include "session/session_types.h"

#include <QWidget>

class QComboBox;
class QLabel;
class QSortFilterProxyModel;
class QTableView;

namespace relume::ui {

class ImageView;
class PlotWidget;
class TileModel;

class TilePanel : public QWidget {
    Q_OBJECT
public:
    enum class Overlay { None = 0, Error = 1, Bytes = 2 };

    explicit TilePanel(TileModel* tiles, QWidget* parent = nullptr);

    void selectTile(int tile);
    int selectedTile() const { return tile_; }
    void setOverlay(Overlay o);
    Overlay overlay() const;
    // Heat map of error or bytes per tile over the image, as shown (for export).
    QImage heatMapImage(Overlay o) const;
    PlotWidget* spectrumPlot() const { return spectrum_; }
    PlotWidget* curvesPlot() const { return curves_; }
    QString detailText() const;

signals:
    void tileSelected(int tile);

private:
    void onSnapshot();
    void updateOverlay();
    void updateDetail();
    QImage baseImage() const;
    std::vector<double> overlayValues(Overlay o) const;

    TileModel* tiles_;
    SnapshotPtr snap_;
    int tile_ = -1;
    QImage base_;

    ImageView* view_;
    QComboBox* overlay_;
    QLabel* legend_;
    QLabel* legendText_;
    QLabel* detail_;
    PlotWidget* spectrum_;
    PlotWidget* curves_;
    QTableView* table_;
    QSortFilterProxyModel* proxy_;
};

} // namespace relume::ui
