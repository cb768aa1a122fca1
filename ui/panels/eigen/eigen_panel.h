// Eigenimage inspection: the tiled eigenimages of each channel (Y, Cr, Cb) and the mean image
// in a signed colour map with zoom and pan, their energies, and a comparison of an eigenimage
// before and after quantisation (side by side or as a difference).
#pragma once

#include "session/session_types.h"

#include <QWidget>

#include <vector>

class QComboBox;
class QLabel;
class QTableView;
class QToolButton;

namespace relume::ui {

class ImageView;
class PlaneModel;
class PlotWidget;
class StudioSession;

class EigenPanel : public QWidget {
    Q_OBJECT
public:
    enum class Compare { After = 0, Before = 1, SideBySide = 2, Difference = 3 };

    EigenPanel(StudioSession* session, PlaneModel* planes, QWidget* parent = nullptr);

    void selectPlane(int row);
    int selectedPlane() const { return row_; }
    void setCompare(Compare c);
    Compare compare() const;
    // The image of a plane as shown (signed colour map), for export.
    QImage planeImage(int row) const;
    PlotWidget* energyPlot() const { return energy_; }
    // Quantisation PSNR of the selected eigenimage (0 until the reference is known).
    double comparePsnr() const { return comparePsnr_; }
    // The tile grid over the eigenimages (the Grid button; the View menu's Tile Grid drives it).
    void setGridShown(bool shown);
    bool gridShown() const;
    QToolButton* gridButton() const { return gridButton_; }
    // The first (or only) image view; the second follows it.
    ImageView* imageView() const { return viewA_; }

private:
    void onSnapshot(const SnapshotPtr& snap);
    void showPlane();
    void updateEnergyPlot();
    const float* planeData(int row, bool before) const;
    // The plane planeData last gave (a packed model's, built in planeCache_).
    mutable std::vector<float> planeCache_;
    mutable const void* cacheModel_ = nullptr;
    mutable size_t cacheIndex_ = size_t(-1);
    mutable const float* cachePlane_ = nullptr;

    StudioSession* session_;
    PlaneModel* planes_;
    SnapshotPtr snap_;
    EigenReferencePtr reference_;
    int row_ = -1;
    double comparePsnr_ = 0;

    QTableView* table_;
    QComboBox* compare_;
    QToolButton* gridButton_;
    ImageView* viewA_;
    ImageView* viewB_;
    QLabel* legend_;
    QLabel* scaleLabel_;
    QLabel* status_;
    PlotWidget* energy_;
};

} // namespace relume::ui
