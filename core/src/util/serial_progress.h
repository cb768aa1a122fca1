// A progress callback shared by worker threads: calls are serialised and a cancel is sticky.
#pragma once

#include "relume/progress.h"

#include <algorithm>
#include <atomic>
#include <mutex>

namespace relume::detail {

class SerialProgress {
public:
    explicit SerialProgress(const ProgressFn& fn) : fn_(fn) {}
    // False once the callback has asked to stop.
    bool report(std::string_view stage, double fraction) {
        if (cancelled_)
            return false;
        if (!fn_)
            return true;
        std::lock_guard lock(mutex_);
        if (!fn_(stage, std::clamp(fraction, 0.0, 1.0)))
            cancelled_ = true;
        return !cancelled_;
    }
    bool operator()(std::string_view stage, double fraction) { return report(stage, fraction); }
    bool cancelled() const { return cancelled_; }

private:
    const ProgressFn& fn_;
    std::mutex mutex_;
    std::atomic<bool> cancelled_{false};
};

} // namespace relume::detail
