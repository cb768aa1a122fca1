#include "session/session_types.h"

#include "util/format.h"

#include <QObject>

namespace relume::ui {

QString settingsKey(const relume::EncodeSettings& s) {
    return QStringLiteral("k%1 b%2 a%3 m%4 B%5 c%6 p%7 r%8 s%9")
        .arg(s.k)
        .arg(s.rateEigen, 0, 'f', 3)
        .arg(s.rateCoeff, 0, 'f', 3)
        .arg(s.rateMean, 0, 'f', 3)
        .arg(s.block)
        .arg(int(s.color))
        .arg(int(s.pca.solver))
        .arg(int(s.rank))
        .arg(int(relume::effectiveSplit(s)));
}

QString pcaKey(const relume::EncodeSettings& s) {
    return QStringLiteral("k%1 B%2 c%3 p%4 o%5 i%6")
        .arg(s.k)
        .arg(s.block)
        .arg(int(s.color))
        .arg(int(s.pca.solver))
        .arg(s.pca.oversampling)
        .arg(s.pca.powerIterations);
}

QString describeSettings(const relume::EncodeSettings& s) {
    return QStringLiteral(
               "k = %1, R_B = %2, R_A = %3, mean = %4 bits, block %5, %6, %7 rank, %8 split")
        .arg(s.k)
        .arg(s.rateEigen, 0, 'f', 2)
        .arg(s.rateCoeff, 0, 'f', 2)
        .arg(s.rateMean, 0, 'f', 2)
        .arg(s.block)
        .arg(s.color == relume::ColorMode::Mixed ? QStringLiteral("mixed")
                                                 : QStringLiteral("separated"))
        .arg(s.rank == relume::RankMode::Adaptive ? QStringLiteral("adaptive")
                                                  : QStringLiteral("fixed"))
        .arg(QString::fromLatin1(relume::rateSplitName(relume::effectiveSplit(s))));
}

HistoryEntry historyEntryOf(const EncodeSnapshot& snap) {
    HistoryEntry e;
    e.settings = snap.settings;
    e.psnr = snap.psnr();
    e.bytes = snap.stats().bundleBytes;
    e.ratio = snap.stats().ratio;
    e.encodeSeconds = snap.encodeSeconds;
    e.relightSeconds = snap.relightSeconds;
    return e;
}

double meanRankOf(const relume::Model& model) {
    const int blocks = model.layout.count();
    if (blocks <= 0)
        return 0;
    double sum = 0;
    for (int g = 0; g < model.groups(); ++g)
        for (int b = 0; b < blocks; ++b)
            sum += model.rankOf(g, b);
    return sum / (double(blocks) * model.groups());
}

QString describeRateControl(const EncodeSnapshot& snap) {
    const RateControlInfo& rc = snap.rateControl;
    if (!rc.used)
        return {};
    const bool psnr = rc.mode == RateMode::TargetPsnr;
    const QString target = psnr ? formatDb(rc.target) : formatBytes(uint64_t(rc.target));
    const QString got = psnr ? (snap.evaluated() ? formatDb(snap.psnr()) : QStringLiteral("-"))
                             : formatBytes(snap.stats().bundleBytes);
    QString text =
        QObject::tr("Target %1: %2 %3 in %n trial encode(s); chose R_B %4, R_A %5, mean %6",
                    nullptr, rc.trials)
            .arg(target, rc.reached ? QObject::tr("reached") : QObject::tr("got"), got)
            .arg(snap.settings.rateEigen, 0, 'f', 2)
            .arg(snap.settings.rateCoeff, 0, 'f', 2)
            .arg(snap.settings.rateMean, 0, 'f', 2);
    if (!rc.reached && !rc.note.isEmpty()) {
        QString note = rc.note;
        note.replace(QStringLiteral("--k"), QStringLiteral("k")); // the core words it for the CLI
        text += QStringLiteral(" (") + note + QStringLiteral(")");
    }
    return text;
}

} // namespace relume::ui
