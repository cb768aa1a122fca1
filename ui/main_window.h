// The studio window: the preview in the middle (the start page until something is open), the
// panels in dock widgets that can be moved, tabbed and floated, and the status bar with the
// figures that are always visible plus the progress of the running job and its Cancel button.
#pragma once

#include "session/session_types.h"

#include <QHash>
#include <QMainWindow>

#include <functional>

class QAction;
class QDockWidget;
class QLabel;
class QMenu;
class QProgressBar;
class QPushButton;
class QStackedWidget;

namespace relume::ui {

class EigenPanel;
class HistoryModel;
class LightsModel;
class LightsPanel;
class PlaneModel;
class PlotsPanel;
class PreviewPanel;
class SettingsPanel;
class StartPage;
class StatsModel;
class StatsPanel;
class StudioSession;
class SweepModel;
class TileModel;
class TilePanel;

class MainWindow : public QMainWindow {
    Q_OBJECT
public:
    explicit MainWindow(QWidget* parent = nullptr);
    ~MainWindow() override;

    void openPath(const QString& path);
    void openSample(int width, int height, int thetas, int phis);
    // Raises a panel: preview, settings, lights, eigen, tiles, plots, stats, start.
    bool showView(const QString& name);
    // Errors go to the status bar only (no dialog): automation and tests.
    void setQuiet(bool quiet) { quiet_ = quiet; }
    // Docks back to their default places and sizes for the current window size.
    void resetLayout() { defaultLayout(); }
    // Something is open, its encode is done and the preview shows it.
    bool ready() const;
    QString lastError() const { return lastError_; }

    StudioSession* session() const { return session_; }
    SettingsPanel* settingsPanel() const { return settings_; }
    PreviewPanel* previewPanel() const { return preview_; }
    EigenPanel* eigenPanel() const { return eigen_; }
    TilePanel* tilePanel() const { return tiles_; }
    PlotsPanel* plotsPanel() const { return plots_; }
    LightsPanel* lightsPanel() const { return lightsPanel_; }
    StatsModel* statsModel() const { return statsModel_; }
    TileModel* tileModel() const { return tileModel_; }
    PlaneModel* planeModel() const { return planeModel_; }
    LightsModel* lightsModel() const { return lightsModel_; }
    SweepModel* sweepModel() const { return sweepModel_; }
    HistoryModel* historyModel() const { return historyModel_; }
    // View → Tile Grid (checkable).
    QAction* tileGridAction() const { return tileGridAction_; }

signals:
    void errorOccurred(const QString& message);
    // Every panel shows the current snapshot (after the preview's first frame of an opened
    // bundle).
    void panelsShown();

protected:
    void closeEvent(QCloseEvent*) override;
    void dragEnterEvent(QDragEnterEvent*) override;
    void dropEvent(QDropEvent*) override;

private:
    // main_window.cpp: construction and the session's results.
    QDockWidget* addPanel(const QString& name, const QString& title, QWidget* panel,
                          Qt::DockWidgetArea area);
    // The docks' default places for the window's size: the Lights dock under the compression
    // controls, or at the top of the right column when the window is too short for both.
    void defaultLayout();
    static constexpr int kLightsDockHeight = 420; // a dome of at least 200 px
    static constexpr int kPanelsFallbackMs = 250; // the panels of an opened bundle at the latest
    // Grows the compression dock (from the lights below it) when the profile's controls need
    // more height than it has and the window can give it.
    void fitSettingsDock();
    void connectSession();
    void onOpened(const DataInfo& info);
    void onEncoded(const SnapshotPtr& snap);
    // The panels other than the preview (statistics, tiles, planes, settings) for a snapshot.
    void showInPanels(const SnapshotPtr& snap);
    // An opened bundle's snapshot waits here until the preview has put its first frame on
    // screen (or a short fallback time has passed): the panels' updates (tens of ms on the GUI
    // thread) come after the frame instead of before it.
    void showPendingInPanels();
    void onSettingsChanged(const relume::EncodeSettings& s);
    void showError(const QString& what, const QString& message);
    void updateSummary();
    // The eigenimage and tile views show what the zoomed preview shows (the same image pixels).
    void followPreviewView();
    // main_window_actions.cpp: menus, dialogs, export.
    void createActions();
    void updateRecentMenu();
    void openDialog();
    void openFolderDialog();
    void saveBundleDialog();
    void exportEigenimagesDialog();
    void exportErrorMapsDialog();
    void exportPlotsDialog();
    void exportReportDialog();
    void exportPreviewDialog();
    void about();
    void showGettingStarted();
    QString askSavePath(const QString& title, const QString& name, const QString& filter);
    QString askFolder(const QString& title);
    void reportWrite(const QString& what, const QStringList& errors, const QString& where);

    StudioSession* session_;
    SnapshotPtr panelsPending_;
    std::function<void()> openedNote_; // an opened bundle's recent files and message (onOpened)
    QMetaObject::Connection panelsAfterFrame_;
    int panelsSerial_ = 0; // which wait the fallback timer belongs to
    StatsModel* statsModel_;
    TileModel* tileModel_;
    PlaneModel* planeModel_;
    LightsModel* lightsModel_;
    SweepModel* sweepModel_;
    HistoryModel* historyModel_;

    QStackedWidget* central_;
    StartPage* start_;
    PreviewPanel* preview_;
    SettingsPanel* settings_;
    LightsPanel* lightsPanel_;
    EigenPanel* eigen_;
    TilePanel* tiles_;
    PlotsPanel* plots_;
    StatsPanel* stats_;
    QHash<QString, QDockWidget*> docks_;
    QMenu* recentMenu_ = nullptr;
    QMenu* viewMenu_ = nullptr;
    QAction* tileGridAction_ = nullptr;

    QLabel* summary_;
    QLabel* sweepLabel_;
    QProgressBar* progress_;
    QPushButton* cancel_;
    bool quiet_ = false;
    QString lastError_;
};

} // namespace relume::ui
