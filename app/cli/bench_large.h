// The bench's large case (section "large", run with --only large): a big sample stack encoded
// into a tiled bundle under a memory budget in a child process (peak RSS against the budget,
// wall time against merely decoding the images), then the time to open the bundle and show the
// first relit frame (the overview) and one 1920x1080 viewport at full resolution.
#pragma once

#include "relume/bench_table.h"
#include "relume/status.h"

#include <cstdint>
#include <string>
#include <vector>

namespace relume::cli {

struct LargeCaseOptions {
    int size = 4096;        // sample scene side
    int theta = 2, phi = 4; // lights
    int tile = 256;
    uint64_t budget = uint64_t(2) << 30;
    std::string tmpDir;
    int threads = 0;
    int runs = 3;
};

struct LargeCaseResult {
    BenchTable table;
    std::string text; // Markdown for the report
};

Result<LargeCaseResult> runLargeCase(const LargeCaseOptions& o);

// This executable run again with `args` (args[0] is its name), stdout and stderr to logPath:
// whether it exited 0, its wall time and its peak resident memory (wait4).
struct Child {
    bool ok = false;
    double seconds = 0;
    uint64_t peakBytes = 0;
    std::string error;
};
Child runChild(std::vector<std::string> args, const std::string& logPath);

} // namespace relume::cli
