// The settings columns that the sweep and history tables share. A row shows the knobs of its
// profile: the quality under rd, the three rates under paper (the other cells stay empty).
#pragma once

#include "relume/encoder.h"

#include <QString>
#include <QVariant>

namespace relume::ui {

enum SettingsColumn {
    ColK = 0,
    ColProfile,
    ColQuality,
    ColRateEigen,
    ColRateCoeff,
    ColRateMean,
    ColBlock,
    ColColour,
    ColRank,
    kSettingsColumns
};

QString settingsColumnName(int column);
// raw: a sortable value (Qt::UserRole); a knob the row's profile ignores is an invalid QVariant.
QVariant settingsColumnValue(const relume::EncodeSettings& s, int column, bool raw);

} // namespace relume::ui
