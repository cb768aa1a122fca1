// Which background encode the error plots need next. For each axis of the profile (rd: k and
// the quality; paper: k, R_B and R_A) the other settings stay at the user's current ones; values
// are visited coarse to fine (ends, middle, then halves) and the axes take turns, so every curve
// has a rough shape early and is refined while the user works.
#pragma once

#include "session/session_types.h"

#include <functional>
#include <optional>
#include <vector>

namespace relume::ui {

// The axes swept for these settings' profile (rd: k, quality; paper: k, R_B, R_A).
std::vector<SweepAxis> sweepAxes(const relume::EncodeSettings& s);
std::vector<double> sweepValues(SweepAxis axis, int maxK);
// The values swept for these settings: under rd k stops at maxK - 1 (the encoder caps k at the
// lights - 1, and maxK is the lights when there are few).
std::vector<double> sweepValues(const relume::EncodeSettings& s, SweepAxis axis, int maxK);
double axisValue(const relume::EncodeSettings& s, SweepAxis axis);
relume::EncodeSettings withAxisValue(relume::EncodeSettings s, SweepAxis axis, double value);
const char* axisName(SweepAxis axis);

// Indices 0..n-1 in coarse-to-fine order: 0, n-1, the middle, then the middles of the halves...
std::vector<int> coarseToFineOrder(int n);

struct PlannedPoint {
    SweepAxis axis;
    double value;
    relume::EncodeSettings settings;
};

// The next point whose settings are not yet done (done(settingsKey) is true), or nothing.
std::optional<PlannedPoint> nextSweepPoint(const relume::EncodeSettings& current, int maxK,
                                           const std::function<bool(const QString&)>& done);

} // namespace relume::ui
