#include "util/format.h"

#include <cmath>

namespace relume::ui {

QString formatBytes(uint64_t bytes) {
    if (bytes < 1000)
        return QStringLiteral("%1 B").arg(bytes);
    if (bytes < 1000 * 1000)
        return QStringLiteral("%1 KB").arg(double(bytes) / 1e3, 0, 'f', 1);
    if (bytes < uint64_t(1000) * 1000 * 1000)
        return QStringLiteral("%1 MB").arg(double(bytes) / 1e6, 0, 'f', 2);
    return QStringLiteral("%1 GB").arg(double(bytes) / 1e9, 0, 'f', 2);
}

QString formatSeconds(double s) {
    if (!std::isfinite(s) || s < 0)
        return QStringLiteral("-");
    if (s < 1.0)
        return QStringLiteral("%1 ms").arg(s * 1e3, 0, 'f', s < 0.01 ? 2 : 0);
    return QStringLiteral("%1 s").arg(s, 0, 'f', 2);
}

QString formatDb(double db) {
    if (!std::isfinite(db) || db <= 0)
        return QStringLiteral("-");
    return QStringLiteral("%1 dB").arg(db, 0, 'f', 2);
}

QString formatRatio(double r) {
    if (!std::isfinite(r) || r <= 0)
        return QStringLiteral("-");
    return QStringLiteral("%1:1").arg(r, 0, 'f', r < 100 ? 1 : 0);
}

QString channelName(int channel) {
    switch (channel) {
    case 0:
        return QStringLiteral("Y");
    case 1:
        return QStringLiteral("Cr");
    default:
        return QStringLiteral("Cb");
    }
}

QString tileName(int tile, int blocksX, int block) {
    const int bx = blocksX > 0 ? tile % blocksX : 0, by = blocksX > 0 ? tile / blocksX : 0;
    return QStringLiteral("(%1, %2) at pixel (%3, %4)")
        .arg(bx)
        .arg(by)
        .arg(bx * block)
        .arg(by * block);
}

} // namespace relume::ui
