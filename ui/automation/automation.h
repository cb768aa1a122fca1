// `relume --open PATH [--screenshot OUT.png] [--quit]`: opens a data set or bundle, waits until
// the encode and the preview are done (and optionally the plot sweeps or the eigenimage
// comparison), saves a screenshot of the whole window and quits. Used to look at the app and to
// test it.
#pragma once

#include "session/session_types.h"

#include "relume/encoder.h"

#include <QObject>
#include <QSize>
#include <QString>
#include <QTimer>

namespace relume::ui {

class MainWindow;

// Applies AutomationOptions::settings to `s`; returns an error message or empty. A profile
// switch is applied first and brings that profile's k and rank (paper: k 9, fixed), which the
// other keys may then override.
QString parseSettingsOption(const QString& text, relume::EncodeSettings& s);
// "psnr=DB", "size=BYTES[K|M]" (K = 1000 bytes, as the studio shows sizes) or "manual".
QString parseTargetOption(const QString& text, RateGoal& goal);

struct AutomationOptions {
    QString open;       // a path, or "sample"
    QString screenshot; // PNG path; empty: none
    QString busyShot;   // also a screenshot while the first encode runs (progress shown)
    bool quit = false;
    QString view;        // panel to raise: preview, eigen, tiles, plots, stats, lights, start
    QString previewMode; // relit, side, diff
    QString compare;     // eigen comparison: after, before, side, diff
    QString overlay;     // tiles overlay: none, error, bytes, rank
    int plane = -1;      // eigen panel row
    int tile = -1;       // tiles panel tile
    QString lights;      // "X,Y,Z[,I[,R,G,B]];..." (relume::parseLight for each)
    QString settings;    // "profile=rd|paper,quality=38,k=9,rb=3,ra=4,mean=3,block=16,..."
    QString target;      // rate mode: "psnr=DB", "size=BYTES[K|M]", "manual"
    bool waitSweeps = false;
    int timeoutSeconds = 600;
};

class AutomationRunner : public QObject {
    Q_OBJECT
public:
    AutomationRunner(MainWindow* window, AutomationOptions options, QObject* parent = nullptr);
    void start();
    // What the run waits for, now.
    bool conditionsMet() const;

signals:
    void finished(int exitCode);

private:
    void poll();
    void capture(const QString& path);
    void applyViewOptions();
    MainWindow* window_;
    AutomationOptions options_;
    QTimer poll_;
    qint64 startedMs_ = 0;
    bool viewApplied_ = false;
    bool busyTaken_ = false;
    QString stage_;
    double fraction_ = 0;
    int stableTicks_ = 0;
};

} // namespace relume::ui
