#include "session/session_types.h"

namespace relume::ui {

QString settingsKey(const relume::EncodeSettings& s) {
    return QStringLiteral("k%1 b%2 a%3 m%4 B%5 c%6 p%7")
        .arg(s.k)
        .arg(s.rateEigen, 0, 'f', 3)
        .arg(s.rateCoeff, 0, 'f', 3)
        .arg(s.rateMean, 0, 'f', 3)
        .arg(s.block)
        .arg(int(s.color))
        .arg(int(s.pca.solver));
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
    return QStringLiteral("k = %1, R_B = %2, R_A = %3, mean = %4 bits, block %5, %6")
        .arg(s.k)
        .arg(s.rateEigen, 0, 'f', 2)
        .arg(s.rateCoeff, 0, 'f', 2)
        .arg(s.rateMean, 0, 'f', 2)
        .arg(s.block)
        .arg(s.color == relume::ColorMode::Mixed ? QStringLiteral("mixed")
                                                 : QStringLiteral("separated"));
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

} // namespace relume::ui
