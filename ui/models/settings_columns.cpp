#include "models/settings_columns.h"

#include "session/session_types.h"

#include <QObject>

namespace relume::ui {

QString settingsColumnName(int column) {
    switch (column) {
    case ColK:
        return QStringLiteral("k");
    case ColProfile:
        return QObject::tr("Profile");
    case ColQuality:
        return QObject::tr("Quality");
    case ColRateEigen:
        return QStringLiteral("R_B");
    case ColRateCoeff:
        return QStringLiteral("R_A");
    case ColRateMean:
        return QObject::tr("Mean");
    case ColBlock:
        return QObject::tr("Block");
    case ColColour:
        return QObject::tr("Colour");
    case ColRank:
        return QObject::tr("Rank");
    }
    return {};
}

QVariant settingsColumnValue(const relume::EncodeSettings& s, int column, bool raw) {
    const bool rd = s.profile == relume::Profile::Rd;
    auto number = [raw](double v, int decimals) {
        return raw ? QVariant(v) : QVariant(QString::number(v, 'f', decimals));
    };
    switch (column) {
    case ColK:
        return s.k;
    case ColProfile:
        return raw ? QVariant(int(s.profile))
                   : QVariant(QString::fromLatin1(relume::profileName(s.profile)));
    case ColQuality:
        return rd ? number(s.quality, 1) : QVariant();
    case ColRateEigen:
        return rd ? QVariant() : number(s.rates.eigen, 2);
    case ColRateCoeff:
        return rd ? QVariant() : number(s.rates.coeff, 2);
    case ColRateMean:
        return rd ? QVariant() : number(s.rates.mean, 2);
    case ColBlock:
        return raw ? QVariant(s.block) : QVariant(blockText(s));
    case ColColour:
        return raw ? QVariant(int(s.color))
                   : QVariant(s.color == relume::ColorMode::Mixed ? QObject::tr("mixed")
                                                                  : QObject::tr("separated"));
    case ColRank: {
        // The rank mode; under paper its split too when it is not the mode's usual one.
        const relume::RateSplit usual = relume::usualSplit(s.rank);
        const relume::RateSplit split = rd ? usual : relume::effectiveSplit(s);
        if (raw)
            return int(s.rank) * 2 + int(split);
        QString text =
            s.rank == relume::RankMode::Adaptive ? QObject::tr("adaptive") : QObject::tr("fixed");
        if (split != usual)
            text += split == relume::RateSplit::Balanced ? QObject::tr(", balanced")
                                                         : QObject::tr(", manual");
        return text;
    }
    }
    return {};
}

} // namespace relume::ui
