// Shared helpers of the studio's QtTest suites: a tiny sample data set and its encode.
#pragma once

#include "session/session_types.h"

#include "relume/dataset.h"
#include "relume/encoder.h"

#include <memory>

namespace relume::ui::test {

// The built-in scene at a tiny size (quick to encode): 48 x 32, 4 x 6 lights by default.
std::shared_ptr<const relume::DataSet> tinyData(int width = 48, int height = 32, int thetas = 4,
                                                int phis = 6);
// Encodes `data` and wraps the result as the worker would (null on failure).
SnapshotPtr encodeSnapshot(const relume::DataSet& data, const relume::EncodeSettings& settings);
// The default profile (rd) with k as the cap, on 2 threads.
relume::EncodeSettings quickSettings(int k = 4);
// The same under profile paper (the rates, the rank mode's usual split; adaptive rank, as the
// suites used before rd became the default).
relume::EncodeSettings paperSettings(int k = 4);
// Application names for the suites, so their QSettings do not touch the user's.
void setTestApplicationNames();

} // namespace relume::ui::test
