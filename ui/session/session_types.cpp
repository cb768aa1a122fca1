#include "session/session_types.h"

#include "util/format.h"

#include "relume/color.h"

#include <QObject>

namespace relume::ui {

namespace {
// The coded domain asked for: its number, or -1 for the profile's default.
int domainCode(const relume::EncodeSettings& s) {
    return s.domain ? int(*s.domain) : -1;
}

QString colourWord(relume::ColorMode c) {
    return c == relume::ColorMode::Mixed ? QStringLiteral("mixed") : QStringLiteral("separated");
}
} // namespace

QString settingsKey(const relume::EncodeSettings& s) {
    if (s.profile == relume::Profile::Rd)
        return QStringLiteral("rd k%1 q%2 B%3 c%4 p%5 r%6 d%7")
            .arg(s.k)
            .arg(s.quality, 0, 'f', 3)
            .arg(s.block)
            .arg(int(s.color))
            .arg(int(s.pca.solver))
            .arg(int(s.rank))
            .arg(domainCode(s));
    return QStringLiteral("paper k%1 b%2 a%3 m%4 B%5 c%6 p%7 r%8 s%9 d%10")
        .arg(s.k)
        .arg(s.rates.eigen, 0, 'f', 3)
        .arg(s.rates.coeff, 0, 'f', 3)
        .arg(s.rates.mean, 0, 'f', 3)
        .arg(s.block)
        .arg(int(s.color))
        .arg(int(s.pca.solver))
        .arg(int(s.rank))
        .arg(int(relume::effectiveSplit(s)))
        .arg(domainCode(s));
}

QString pcaKey(const relume::EncodeSettings& s) {
    // The profile picks the default coded domain, which the PCA runs in.
    return QStringLiteral("k%1 B%2 c%3 p%4 o%5 i%6 P%7 d%8")
        .arg(s.k)
        .arg(s.block)
        .arg(int(s.color))
        .arg(int(s.pca.solver))
        .arg(s.pca.oversampling)
        .arg(s.pca.powerIterations)
        .arg(int(s.profile))
        .arg(domainCode(s));
}

QString blockText(const relume::EncodeSettings& s, int codedBlock) {
    return s.block != 0     ? QString::number(s.block)
           : codedBlock > 0 ? QObject::tr("%1 (auto)").arg(codedBlock)
                            : QObject::tr("auto");
}

QString describeSettings(const relume::EncodeSettings& s, int codedBlock) {
    const QString block = blockText(s, codedBlock);
    const QString rank =
        s.rank == relume::RankMode::Adaptive ? QStringLiteral("adaptive") : QStringLiteral("fixed");
    const QString domain =
        s.domain
            ? QStringLiteral(", %1 domain").arg(QLatin1String(relume::codedDomainName(*s.domain)))
            : QString();
    if (s.profile == relume::Profile::Rd)
        return QStringLiteral("k = %1 (cap), quality = %2 dB, block %3, %4, %5 rank, profile rd%6")
            .arg(s.k)
            .arg(s.quality, 0, 'f', 1)
            .arg(block)
            .arg(colourWord(s.color), rank, domain);
    return QStringLiteral("k = %1, R_B = %2, R_A = %3, mean = %4 bits, block %5, %6, %7 rank, %8 "
                          "split, profile paper%9")
        .arg(s.k)
        .arg(s.rates.eigen, 0, 'f', 2)
        .arg(s.rates.coeff, 0, 'f', 2)
        .arg(s.rates.mean, 0, 'f', 2)
        .arg(relume::fixedBlock(s))
        .arg(colourWord(s.color), rank,
             QString::fromLatin1(relume::rateSplitName(relume::effectiveSplit(s))), domain);
}

QString profileLabel(relume::Profile p) {
    return p == relume::Profile::Paper ? QObject::tr("Paper (as published)")
                                       : QObject::tr("Rd (default)");
}

QString describeChoice(const relume::EncodeSettings& s) {
    if (s.profile == relume::Profile::Rd)
        return QObject::tr("quality %1 dB (k up to %2)").arg(s.quality, 0, 'f', 2).arg(s.k);
    return QObject::tr("R_B %1, R_A %2, mean %3")
        .arg(s.rates.eigen, 0, 'f', 2)
        .arg(s.rates.coeff, 0, 'f', 2)
        .arg(s.rates.mean, 0, 'f', 2);
}

HistoryEntry historyEntryOf(const EncodeSnapshot& snap) {
    HistoryEntry e;
    e.settings = snap.settings;
    e.block = snap.model ? snap.model->layout.block : snap.settings.block;
    e.psnr = snap.psnr();
    e.bytes = snap.stats().bundleBytes;
    e.ratio = snap.stats().ratio;
    e.encodeSeconds = snap.encodeSeconds;
    e.relightSeconds = snap.relightSeconds();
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
    if (rc.reached)
        return QObject::tr("Target %1: reached %2 in %n trial encode(s); chose %3", nullptr,
                           rc.trials)
            .arg(target, got, describeChoice(snap.settings));
    // Not reached: said first, then what would reach it (why in rateControlWhy).
    const bool rd = snap.settings.profile == relume::Profile::Rd;
    QString text =
        QObject::tr("Target %1 NOT reached: kept %2 after %n trial encode(s).", nullptr, rc.trials)
            .arg(target, got);
    if (psnr && !rc.note.contains(QStringLiteral("below")))
        text += rd ? QObject::tr(" To reach it: raise the k cap, or aim at %1 or less.").arg(got)
                   : QObject::tr(" To reach it: raise k, or aim at %1 or less.").arg(got);
    else if (psnr)
        text += QObject::tr(" To reach it: aim at %1 or more.").arg(got);
    else if (!rc.note.contains(QStringLiteral("no trial landed")))
        text += QObject::tr(" To reach it: lower k, or allow %1 or more.").arg(got);
    return text;
}

QString describeRateControlWhy(const EncodeSnapshot& snap) {
    const RateControlInfo& rc = snap.rateControl;
    QString why;
    if (rc.used && !rc.reached && !rc.note.isEmpty()) {
        why = rc.note;
        why.replace(QStringLiteral("--k"), QStringLiteral("the k cap")); // worded for the CLI
        why = why.left(1).toUpper() + why.mid(1) + QStringLiteral(". ");
    }
    return why +
           QObject::tr("Chose %1")
               .arg(describeSettings(snap.settings, snap.model ? snap.model->layout.block : 0));
}

} // namespace relume::ui
