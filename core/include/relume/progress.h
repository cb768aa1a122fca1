// The one progress/cancel contract of every long core job.
#pragma once

#include <functional>
#include <string_view>

namespace relume {

// Called with a stage name ("read", "pca", "eigenimages", ...) and the fraction of the whole job
// done (0..1). Return false to cancel: the job then stops soon and returns ErrorCode::Cancelled.
// It may be called from worker threads, but never concurrently (the core serialises calls).
using ProgressFn = std::function<bool(std::string_view stage, double fraction)>;

} // namespace relume
