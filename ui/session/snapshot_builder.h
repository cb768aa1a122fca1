// Worker-side construction of snapshots: plane summaries, the relighting engine, timings.
#pragma once

#include "session/session_types.h"

#include "relume/dataset.h"
#include "relume/status.h"

#include <QString>

#include <vector>

namespace relume::ui {

// Wraps an encoder result; times one CPU relighting frame. `rateControl`: how a target mode's
// search went (settings are then the ones it chose).
SnapshotPtr buildSnapshot(relume::EncodeResult result, const relume::EncodeSettings& settings,
                          int serial, double encodeSeconds,
                          const RateControlInfo& rateControl = {});

// A decoded bundle as a snapshot (stats from the chunk sizes; no PSNR) and its DataInfo.
relume::Result<SnapshotPtr> buildBundleSnapshot(const QString& path, std::vector<uint8_t> bytes,
                                                int serial, DataInfo& info);

DataInfo describeDataSet(const relume::DataSet& data, const QString& source, double seconds);

// 8-bit RGB view of sample i as stored (what the PSNR is measured against).
QImage originalImage(const relume::DataSet& data, int sample);

std::vector<PlaneSummary> summarisePlanes(const relume::Model& model,
                                          const relume::EncodeStats* stats,
                                          const relume::EncodeSettings& settings);

} // namespace relume::ui
