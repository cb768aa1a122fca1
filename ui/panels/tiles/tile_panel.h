// Tile inspection: the image with a heat map of error (or bytes) per tile, or the rank map (the
// components each block kept, 0..k, with a discrete legend); the value under the mouse is shown
// below the map and as a tooltip. A click selects a tile and shows its singular-value spectrum,
// its k, rank, bytes and error, and a map of its coefficients of one component over the light
// dome (CoefficientMap: each captured light where the Lights dome draws it, in the coefficient's
// colour). The table of all tiles sorts by any column (worst tiles first).
#pragma once

#include "session/session_types.h"

#include <QWidget>

class QComboBox;
class QLabel;
class QSortFilterProxyModel;
class QTableView;
class QToolButton;

namespace relume::ui {

class CoefficientMap;
class ImageView;
class PlotWidget;
class TileModel;

class TilePanel : public QWidget {
    Q_OBJECT
public:
    enum class Overlay { None = 0, Error = 1, Bytes = 2, Rank = 3 };

    explicit TilePanel(TileModel* tiles, QWidget* parent = nullptr);

    void selectTile(int tile);
    int selectedTile() const { return tile_; }
    void setOverlay(Overlay o);
    Overlay overlay() const;
    // Heat map of error, bytes or rank per tile over the image, as shown (for export).
    QImage heatMapImage(Overlay o) const;
    // What the rank map shows: components kept per tile (TileModel::rankMap()).
    std::vector<int> rankMapValues() const;
    // The colour of a rank on the map and its legend: a heat scale from 0 to rankScaleTop(),
    // the highest rank of this encode (not the cap k, which rd blocks rarely reach).
    QRgb rankColor(int rank) const;
    int rankScaleTop() const;
    // One line about a tile: its rank of k, PSNR, bytes (the hover text and tooltip).
    QString tileTip(int tile) const;
    QString hoverText() const;
    QString legendText() const;
    QImage legendImage() const;
    // As the mouse does: the tile under this image pixel becomes the hover text.
    void hoverPixel(QPoint pixel);
    PlotWidget* spectrumPlot() const { return spectrum_; }
    // The selected tile's coefficients of the selected component over the light dome.
    CoefficientMap* coefficientMap() const { return coefMap_; }
    QComboBox* componentBox() const { return component_; }
    void setComponent(int comp); // 0-based: a1 is 0
    QString detailText() const;
    // The tile grid over the image (the Grid button; the View menu's Tile Grid drives it).
    void setGridShown(bool shown);
    bool gridShown() const;
    QToolButton* gridButton() const { return gridButton_; }
    ImageView* imageView() const { return view_; }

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
    QToolButton* gridButton_;
    QLabel* legend_;
    QLabel* legendText_;
    QLabel* hover_;
    QLabel* detail_;
    PlotWidget* spectrum_;
    CoefficientMap* coefMap_;
    QComboBox* component_;
    QTableView* table_;
    QSortFilterProxyModel* proxy_;
};

} // namespace relume::ui
