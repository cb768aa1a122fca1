#include "bench_studio_open.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <unistd.h>

namespace fs = std::filesystem;

namespace relume::cli {

namespace {
std::string studioBeside() {
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    if (ec)
        return {};
    for (const fs::path& p :
         {self.parent_path() / "relume", self.parent_path() / "studio" / "relume"})
        if (fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0)
            return p.string();
    return {};
}

std::string field(const std::string& line, const std::string& key) {
    const size_t at = line.find(" " + key + "=");
    if (at == std::string::npos)
        return {};
    size_t from = at + key.size() + 2;
    if (from < line.size() && line[from] == '"') {
        const size_t end = line.find('"', from + 1);
        return line.substr(from + 1, end == std::string::npos ? std::string::npos : end - from - 1);
    }
    const size_t end = line.find_first_of(" \n", from);
    return line.substr(from, end == std::string::npos ? std::string::npos : end - from);
}
} // namespace

StudioLaunch studioLaunch(const std::string& screen, bool offscreenFallback) {
    StudioLaunch l;
    l.studio = studioBeside();
    if (l.studio.empty()) {
        l.why = "the studio (relume) is not installed beside relume-cli";
        return l;
    }
    const char* display = std::getenv("DISPLAY");
    const char* wayland = std::getenv("WAYLAND_DISPLAY");
    if ((display && *display) || (wayland && *wayland))
        return l;
    if (std::system("command -v xvfb-run >/dev/null 2>&1") == 0) {
        l.prefix = "xvfb-run -a -s '-screen 0 " + screen + "' ";
        l.underXvfb = true;
    } else if (offscreenFallback) {
        l.prefix = "QT_QPA_PLATFORM=offscreen "; // the CPU preview
    } else {
        l.why = "no display and no xvfb-run";
    }
    return l;
}

StudioOpen runStudioOpenBench(const std::string& bundle, int runs) {
    StudioOpen r;
    if (const char* no = std::getenv("RELUME_BENCH_NO_GL"); no && *no && std::string(no) != "0") {
        r.why = "RELUME_BENCH_NO_GL is set";
        return r;
    }
    const StudioLaunch launch = studioLaunch("1920x1200x24", true);
    if (!launch.why.empty()) {
        r.why = launch.why;
        return r;
    }
    r.underXvfb = launch.underXvfb;
    const std::string &studio = launch.studio, &prefix = launch.prefix;
    const std::string cmd = "RELUME_SCRATCH_SETTINGS=1 timeout 300 " + prefix + "'" + studio +
                            "' --bench-open '" + bundle + "' --bench-frames " +
                            std::to_string(runs) + " 2>/dev/null";
    std::FILE* pipe = ::popen(cmd.c_str(), "r");
    if (!pipe) {
        r.why = "cannot start the studio";
        return r;
    }
    char line[2048];
    while (std::fgets(line, sizeof line, pipe)) {
        const std::string l = line;
        if (l.rfind("open ", 0) != 0)
            continue;
        r.ok = true;
        r.firstMs = std::atof(field(l, "first_ms").c_str());
        r.bestMs = std::atof(field(l, "best_ms").c_str());
        r.decodeMs = std::atof(field(l, "decode_ms").c_str());
        r.settledMs = std::atof(field(l, "settled_ms").c_str());
        r.renderer = field(l, "renderer");
        r.shown = field(l, "shown");
        r.tiled = field(l, "tiled") == "1";
    }
    const int status = ::pclose(pipe);
    if (!r.ok)
        r.why = "relume --bench-open failed (status " + std::to_string(status) + ")";
    return r;
}

} // namespace relume::cli
