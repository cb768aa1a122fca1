#include "models/settings_columns.h"

#include <QObject>

namespace relume::ui {

QString settingsColumnName(int column) {
    switch (column) {
    case 0:
        return QStringLiteral("k");
    case 1:
        return QStringLiteral("R_B");
    case 2:
        return QStringLiteral("R_A");
    case 3:
        return QObject::tr("Mean");
    case 4:
        return QObject::tr("Block");
    case 5:
        return QObject::tr("Colour");
    case 6:
        return QObject::tr("Rank");
    }
    return {};
}

QVariant settingsColumnValue(const relume::EncodeSettings& s, int column, bool raw) {
    switch (column) {
    case 0:
        return s.k;
    case 1:
        return raw ? QVariant(s.rateEigen) : QVariant(QString::number(s.rateEigen, 'f', 2));
    case 2:
        return raw ? QVariant(s.rateCoeff) : QVariant(QString::number(s.rateCoeff, 'f', 2));
    case 3:
        return raw ? QVariant(s.rateMean) : QVariant(QString::number(s.rateMean, 'f', 2));
    case 4:
        return s.block;
    case 5:
        return raw ? QVariant(int(s.color))
                   : QVariant(s.color == relume::ColorMode::Mixed ? QObject::tr("mixed")
                                                                  : QObject::tr("separated"));
    case 6: {
        // The rank mode; its split too when it is not the mode's usual one.
        const relume::RateSplit usual = relume::usualSplit(s.rank);
        const relume::RateSplit split = relume::effectiveSplit(s);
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
