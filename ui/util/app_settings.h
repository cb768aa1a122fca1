// What the studio remembers between runs (QSettings): encode settings (profile and quality
// included) and the rate mode with its targets, recent files, the last folder, exposure, window
// geometry and dock layout.
#pragma once

#include "session/session_types.h"

#include "relume/encoder.h"

#include <QByteArray>
#include <QString>
#include <QStringList>

namespace relume::ui {

class AppSettings {
public:
    static constexpr int kMaxRecent = 10;
    // The qualities (dB) kept of a stored one: what rate control may choose under rd.
    static constexpr double kMinQuality = 10.0, kMaxQuality = 70.0;

    // Automation runs (--screenshot, --quit, --scratch-settings, RELUME_SCRATCH_SETTINGS=1) and
    // the tests keep their settings apart: from here on every QSettings of the process reads and
    // writes a temporary folder, so the user's settings and Recent list are never touched.
    // Call before anything reads the settings.
    static void useScratchScope();
    static bool scratchScope();
    // The folder the settings go to in the scratch scope (empty otherwise).
    static QString scratchFolder();

    static relume::EncodeSettings encodeSettings();
    static void setEncodeSettings(const relume::EncodeSettings& s);
    static RateGoal rateGoal();
    static void setRateGoal(const RateGoal& g);
    static QStringList recentFiles();
    static void addRecentFile(const QString& path); // most recent first, no duplicates
    static QString lastFolder();
    static void setLastFolder(const QString& folder);
    static double exposure();
    static void setExposure(double ev);
    static bool sweepsEnabled();
    static void setSweepsEnabled(bool on);
    // The tile grid over the eigenimage and tile views (View → Tile Grid).
    static bool tileGridShown();
    static void setTileGridShown(bool on);
    static QByteArray windowGeometry();
    static QByteArray windowState();
    static void setWindow(const QByteArray& geometry, const QByteArray& state);
};

} // namespace relume::ui
