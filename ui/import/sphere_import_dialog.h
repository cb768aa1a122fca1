// Lights from a reflective sphere (highlight RTI) as an import step of the studio. For a capture
// without a light file: the dialog finds the sphere (relume::lightsFromSphere with autoDetect,
// the core call `relume-cli lights --sphere auto` makes) and shows it on the brightest-of-all
// image, where the user moves or resizes the circle or confirms it; then it lists each image's
// highlight, its light direction and confidence, shows the highlight on a crop of the sphere and
// the directions on a dome, and lets the user correct an outlier (a click on the highlight sets
// it by hand) or leave an image out. Images without a highlight are listed with the core's
// reason and left out unless the user places their highlight. Accepting writes the .lp
// (relume::writeSphereLightFile, as the CLI does; names relative to the .lp) and emits
// lightFileWritten, which the studio opens like any .lp.
#pragma once

#include "relume/sphere_lights.h"

#include <Eigen/Core>
#include <QDialog>
#include <QImage>
#include <QPointF>
#include <QSize>
#include <QStringList>

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

class QLabel;
class QLineEdit;
class QDoubleSpinBox;
class QProgressBar;
class QPushButton;
class QStackedWidget;
class QTableWidget;

namespace relume::ui {

class SphereView;
class DirectionPlot;

class SphereImportDialog : public QDialog {
    Q_OBJECT
public:
    // A crop of one image around the sphere, 8-bit for display.
    struct Crop {
        QImage image;
        QPointF origin; // the full-resolution pixel its top-left pixel starts at
        double scale = 1.0;
    };
    struct Entry {
        QString path;
        relume::Highlight detected; // what the core found (found == false: none, with reason)
        bool manual = false;        // the user clicked the highlight
        double manualX = 0, manualY = 0;
        bool excluded = false;
        Crop crop;
    };
    // The table's columns.
    enum Column { ColImage = 0, ColStatus, ColElevation, ColAzimuth, ColConfidence, ColDirection };

    // `note` is shown above the steps (why the dialog opened), may be empty.
    explicit SphereImportDialog(const QStringList& images, const QString& note = {},
                                QWidget* parent = nullptr);
    ~SphereImportDialog() override;

    // State, for the studio and the tests.
    bool busy() const { return busy_; }
    bool scanned() const { return scanned_; }        // the images were read (successfully or not)
    QString scanError() const { return scanError_; } // reading the images failed
    int page() const;                                // 0: the sphere, 1: the highlights
    QSize frameSize() const { return frame_; }
    const relume::SphereCircle& circle() const { return circle_; }
    bool detected() const { return detected_; }              // the circle shown is detectSphere's
    QString detectionText() const { return detectionText_; } // its evidence, or why none
    const std::vector<Entry>& entries() const { return entries_; }
    // Image i's light as it will be written, and whether it will be (highlight found or set by
    // hand, and not excluded).
    Eigen::Vector3d direction(int i) const;
    bool usable(int i) const;
    int usableCount() const;
    QString summaryText() const;
    QString lightFilePath() const;
    QTableWidget* table() const { return table_; }
    SphereView* circleView() const { return circleView_; }
    SphereView* cropView() const { return cropView_; }
    int currentRow() const;

    // What the controls do.
    void setCircle(const relume::SphereCircle& circle); // as the spin boxes and the drag do
    void findHighlights(); // "Find the highlights": page 2 (a job when the circle moved)
    void backToSphere();   // page 1
    void selectRow(int row);
    void setManualHighlight(int row, double x, double y); // a click on the crop
    void clearManualHighlight(int row);
    void setExcluded(int row, bool excluded);
    void setLightFilePath(const QString& path);
    // Writes the .lp; false with the message shown (and in *error) when it cannot.
    bool writeLightFile(QString* error = nullptr);
    void cancelJob();

signals:
    void scanFinished();    // the images were read and the sphere searched
    void highlightsReady(); // page 2 shows the highlights of the current circle
    void lightFileWritten(const QString& path);

public slots:
    void accept() override; // writes the .lp, then closes
    void reject() override; // stops a running job, then closes

private:
    struct Job;
    struct ScanResult;
    using Frames = std::shared_ptr<const std::vector<QImage>>;
    static bool cropAll(Job& job, const std::vector<std::string>& paths,
                        const relume::SphereCircle& circle, const Frames& frames, double base,
                        double share, ScanResult& r);
    void buildUi(const QString& note);
    void startScan();
    void startHighlights();
    void runJob(std::function<void(Job&, ScanResult&)> work, bool scan);
    void onJobDone(const std::shared_ptr<ScanResult>& r, bool scan);
    void setBusy(bool busy, const QString& stage = {});
    void refreshCircleControls();
    void refreshTable();
    void refreshRow(int row);
    void refreshCrop();
    void refreshSummary();

    QStringList paths_;
    std::vector<Entry> entries_;
    QSize frame_;
    QImage overview_; // the brightest of all images, downscaled
    double overviewScale_ = 1.0;
    Frames frames_; // the images, 8-bit, kept for the crops when small (else read again)
    relume::SphereCircle circle_;
    relume::SphereCircle highlightsCircle_; // the circle entries_' highlights belong to
    bool haveHighlights_ = false;
    bool detected_ = false;
    QString detectionText_;
    bool scanned_ = false;
    QString scanError_;
    bool busy_ = false;
    bool goToHighlights_ = false;
    bool updating_ = false;
    std::shared_ptr<Job> job_;

    QStackedWidget* pages_ = nullptr;
    SphereView* circleView_ = nullptr;
    QDoubleSpinBox* cx_ = nullptr;
    QDoubleSpinBox* cy_ = nullptr;
    QDoubleSpinBox* radius_ = nullptr;
    QLabel* detection_ = nullptr;
    QPushButton* next_ = nullptr;
    QTableWidget* table_ = nullptr;
    SphereView* cropView_ = nullptr;
    DirectionPlot* plot_ = nullptr;
    QLabel* rowInfo_ = nullptr;
    QPushButton* exclude_ = nullptr;
    QPushButton* useDetected_ = nullptr;
    QLabel* summary_ = nullptr;
    QLineEdit* lpPath_ = nullptr;
    QLabel* message_ = nullptr;
    QPushButton* back_ = nullptr;
    QPushButton* open_ = nullptr;
    QProgressBar* progress_ = nullptr;
    QPushButton* stop_ = nullptr;
};

// Studio hooks (one call each in the main window).
// Opens the dialog on these images (non-modal, deleted when closed); `open` gets the .lp written.
SphereImportDialog* startSphereImport(QWidget* parent, const QStringList& images,
                                      const QString& note,
                                      std::function<void(const QString&)> open);
// File → Lights from Sphere…: asks for the images, then startSphereImport.
void sphereImportFromFileDialog(QWidget* parent, std::function<void(const QString&)> open);
// A folder that holds images but no light file: starts the import and returns true; false
// (nothing done) for anything else.
bool offerSphereImport(QWidget* parent, const QString& path,
                       std::function<void(const QString&)> open);

} // namespace relume::ui
