// The settings columns that the sweep and history tables share.
#pragma once

#include "relume/encoder.h"

#include <QString>
#include <QVariant>

namespace relume::ui {

constexpr int kSettingsColumns = 7; // k, R_B, R_A, mean, block, colour, rank

QString settingsColumnName(int column);
QVariant settingsColumnValue(const relume::EncodeSettings& s, int column, bool raw);

} // namespace relume::ui
