// The studio's bundle load to first relit frame (`relume --bench-open BUNDLE`, run as a child
// process, under Xvfb when there is no display), for the bench's goals and large sections.
#pragma once

#include <string>

namespace relume::cli {

struct StudioOpen {
    bool ok = false;
    double firstMs = 0, bestMs = 0, decodeMs = 0; // first open, best open, the session's decode
    double settledMs = 0;        // best open to every panel updated too (the frame comes first)
    std::string renderer, shown; // the preview's renderer; the model drawn first ("WxH")
    bool tiled = false, underXvfb = false;
    std::string why; // when not ok
};

StudioOpen runStudioOpenBench(const std::string& bundle, int runs);

// How the bench starts the studio as a child: its executable beside relume-cli, and the command
// prefix that gives it a display when there is none (xvfb-run with `screen`, e.g. "640x480x24";
// without xvfb-run, offscreen (the CPU preview) when offscreenFallback). why: set when it
// cannot run.
struct StudioLaunch {
    std::string studio, prefix, why;
    bool underXvfb = false;
};
StudioLaunch studioLaunch(const std::string& screen, bool offscreenFallback);

} // namespace relume::cli
