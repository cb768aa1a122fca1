#include "util/app_settings.h"

#include "relume/color.h"

#include <QDir>
#include <QFileInfo>
#include <QSettings>
#include <QTemporaryDir>

#include <algorithm>
#include <cmath>

namespace relume::ui {

namespace {
QTemporaryDir* scratchDir() {
    static QTemporaryDir dir(QDir::tempPath() + QStringLiteral("/relume-settings-XXXXXX"));
    return &dir;
}
bool gScratch = false;

double finiteOr(const QVariant& v, double fallback, double lo, double hi) {
    bool ok = false;
    const double d = v.toDouble(&ok);
    return ok && std::isfinite(d) ? std::clamp(d, lo, hi) : fallback;
}
} // namespace

void AppSettings::useScratchScope() {
    if (gScratch || !scratchDir()->isValid())
        return;
    gScratch = true;
    for (QSettings::Format f : {QSettings::NativeFormat, QSettings::IniFormat})
        for (QSettings::Scope s : {QSettings::UserScope, QSettings::SystemScope})
            QSettings::setPath(f, s, scratchDir()->path());
}

bool AppSettings::scratchScope() {
    return gScratch;
}

QString AppSettings::scratchFolder() {
    return gScratch ? scratchDir()->path() : QString();
}

relume::EncodeSettings AppSettings::encodeSettings() {
    QSettings q;
    relume::EncodeSettings s;
    q.beginGroup(QStringLiteral("encode"));
    // Unset or unreadable: the default profile (rd).
    relume::Profile profile;
    const bool hasProfile =
        relume::parseProfile(q.value(QStringLiteral("profile")).toString().toStdString(), profile);
    if (hasProfile)
        s.profile = profile;
    s.quality =
        finiteOr(q.value(QStringLiteral("quality"), s.quality), 38.0, kMinQuality, kMaxQuality);
    // Settings stored before there were profiles hold the paper's k (9): rd keeps its own cap.
    if (hasProfile)
        s.k = std::clamp(q.value(QStringLiteral("k"), s.k).toInt(), 1, 256);
    s.rates.eigen = finiteOr(q.value(QStringLiteral("rateEigen"), s.rates.eigen), 3.0, 0.25, 12.0);
    s.rates.coeff = finiteOr(q.value(QStringLiteral("rateCoeff"), s.rates.coeff), 4.0, 0.25, 12.0);
    s.rates.mean = finiteOr(q.value(QStringLiteral("rateMean"), s.rates.mean), 3.0, 0.25, 12.0);
    const int block = q.value(QStringLiteral("block"), s.block).toInt();
    s.block = (block == 0 || block == 8 || block == 16 || block == 32) ? block : 0;
    s.color = q.value(QStringLiteral("color"), 0).toInt() == 1 ? relume::ColorMode::Separated
                                                               : relume::ColorMode::Mixed;
    s.rank = q.value(QStringLiteral("rank"), int(s.rank)).toInt() == int(relume::RankMode::Fixed)
                 ? relume::RankMode::Fixed
                 : relume::RankMode::Adaptive;
    // Unset (or unreadable): the rank mode's usual split.
    const QString split = q.value(QStringLiteral("split")).toString();
    relume::RateSplit parsed;
    if (relume::parseRateSplit(split.toStdString(), parsed))
        s.split = parsed;
    // Unset: the profile's usual domain.
    const QByteArray domain = q.value(QStringLiteral("domain")).toString().toLatin1();
    relume::CodedDomain d;
    if (!domain.isEmpty() && relume::parseCodedDomain(domain.constData(), d))
        s.domain = d;
    // The rd profile codes mixed channels only.
    if (s.profile == relume::Profile::Rd)
        s.color = relume::ColorMode::Mixed;
    q.endGroup();
    return s;
}

void AppSettings::setEncodeSettings(const relume::EncodeSettings& s) {
    QSettings q;
    q.beginGroup(QStringLiteral("encode"));
    q.setValue(QStringLiteral("profile"), QString::fromLatin1(relume::profileName(s.profile)));
    q.setValue(QStringLiteral("quality"), s.quality);
    if (s.domain)
        q.setValue(QStringLiteral("domain"),
                   QString::fromLatin1(relume::codedDomainName(*s.domain)));
    else
        q.remove(QStringLiteral("domain"));
    q.setValue(QStringLiteral("k"), s.k);
    q.setValue(QStringLiteral("rateEigen"), s.rates.eigen);
    q.setValue(QStringLiteral("rateCoeff"), s.rates.coeff);
    q.setValue(QStringLiteral("rateMean"), s.rates.mean);
    q.setValue(QStringLiteral("block"), s.block);
    q.setValue(QStringLiteral("color"), int(s.color));
    q.setValue(QStringLiteral("rank"), int(s.rank));
    q.setValue(QStringLiteral("split"),
               QString::fromLatin1(relume::rateSplitName(relume::effectiveSplit(s))));
    q.endGroup();
}

RateGoal AppSettings::rateGoal() {
    QSettings q;
    RateGoal g;
    q.beginGroup(QStringLiteral("rateControl"));
    const int mode = q.value(QStringLiteral("mode"), 0).toInt();
    g.mode = mode == 1 ? RateMode::TargetPsnr : mode == 2 ? RateMode::TargetSize : RateMode::Manual;
    g.psnr = finiteOr(q.value(QStringLiteral("psnr"), g.psnr), g.psnr, 15.0, 70.0);
    g.bytes = finiteOr(q.value(QStringLiteral("bytes"), g.bytes), g.bytes, 100.0, 1e11);
    q.endGroup();
    return g;
}

void AppSettings::setRateGoal(const RateGoal& g) {
    QSettings q;
    q.beginGroup(QStringLiteral("rateControl"));
    q.setValue(QStringLiteral("mode"), int(g.mode));
    q.setValue(QStringLiteral("psnr"), g.psnr);
    q.setValue(QStringLiteral("bytes"), g.bytes);
    q.endGroup();
}

QStringList AppSettings::recentFiles() {
    QStringList files = QSettings().value(QStringLiteral("recentFiles")).toStringList();
    files.removeIf([](const QString& f) { return f.isEmpty(); });
    return files.mid(0, kMaxRecent);
}

void AppSettings::addRecentFile(const QString& path) {
    if (path.isEmpty() || path == QLatin1String("sample"))
        return;
    const QString abs = QFileInfo(path).absoluteFilePath();
    QStringList files = recentFiles();
    files.removeAll(abs);
    files.prepend(abs);
    QSettings().setValue(QStringLiteral("recentFiles"), files.mid(0, kMaxRecent));
}

QString AppSettings::lastFolder() {
    return QSettings().value(QStringLiteral("lastFolder"), QDir::homePath()).toString();
}
void AppSettings::setLastFolder(const QString& folder) {
    QSettings().setValue(QStringLiteral("lastFolder"), folder);
}

double AppSettings::exposure() {
    return finiteOr(QSettings().value(QStringLiteral("preview/exposure"), 0.0), 0.0, -6.0, 6.0);
}
void AppSettings::setExposure(double ev) {
    QSettings().setValue(QStringLiteral("preview/exposure"), ev);
}

bool AppSettings::sweepsEnabled() {
    return QSettings().value(QStringLiteral("plots/sweeps"), true).toBool();
}
void AppSettings::setSweepsEnabled(bool on) {
    QSettings().setValue(QStringLiteral("plots/sweeps"), on);
}

bool AppSettings::tileGridShown() {
    return QSettings().value(QStringLiteral("view/tileGrid"), true).toBool();
}
void AppSettings::setTileGridShown(bool on) {
    QSettings().setValue(QStringLiteral("view/tileGrid"), on);
}

QByteArray AppSettings::windowGeometry() {
    return QSettings().value(QStringLiteral("window/geometry")).toByteArray();
}
QByteArray AppSettings::windowState() {
    return QSettings().value(QStringLiteral("window/state")).toByteArray();
}
void AppSettings::setWindow(const QByteArray& geometry, const QByteArray& state) {
    QSettings q;
    q.setValue(QStringLiteral("window/geometry"), geometry);
    q.setValue(QStringLiteral("window/state"), state);
}

} // namespace relume::ui
