// relume-cli lights: light directions from a reflective sphere in the frame (highlight RTI).
#include "commands.h"

#include "args.h"

#include "relume/sphere_lights.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

namespace fs = std::filesystem;

namespace relume::cli {

namespace {

int usageError(const std::string& message) {
    std::fprintf(stderr, "relume-cli lights: %s (see relume-cli --help)\n", message.c_str());
    return 2;
}

int failed(const std::string& message) {
    std::fprintf(stderr, "relume-cli lights: %s\n", message.c_str());
    return 1;
}

// "X,Y,R" in pixels, or "auto".
bool parseSphere(const std::string& text, SphereLightsOptions& o) {
    if (text == "auto") {
        o.autoDetect = true;
        return true;
    }
    double v[3];
    size_t at = 0;
    for (int k = 0; k < 3; ++k) {
        const size_t end = k < 2 ? text.find(',', at) : text.size();
        if (end == std::string::npos || end == at)
            return false;
        const std::string part = text.substr(at, end - at);
        try {
            size_t used = 0;
            v[k] = std::stod(part, &used);
            if (used != part.size() || !std::isfinite(v[k]))
                return false;
        } catch (...) {
            return false;
        }
        at = end + 1;
    }
    if (!(v[2] > 0))
        return false;
    o.autoDetect = false;
    o.circle = {v[0], v[1], v[2]};
    return true;
}

std::string nameFor(const std::string& path, const fs::path& lpFolder) {
    std::error_code ec;
    const fs::path abs = fs::absolute(fs::path(path), ec).lexically_normal();
    const fs::path rel = abs.lexically_proximate(lpFolder);
    return rel.empty() ? abs.generic_string() : rel.generic_string();
}

} // namespace

int cmdLights(const std::vector<std::string>& argv) {
    Args a(argv, {}, {"--sphere", "-o", "--output", "--min-confidence", "--threads"});
    if (!a.ok())
        return usageError(a.error());
    SphereLightsOptions o;
    if (!a.has("--sphere"))
        return usageError("missing --sphere X,Y,R or --sphere auto");
    if (!parseSphere(a.get("--sphere"), o))
        return usageError("--sphere must be X,Y,R (the circle's centre and radius in pixels, R > "
                          "0) or auto, got '" +
                          a.get("--sphere") + "'");
    const std::string out = a.has("-o") ? a.get("-o") : a.get("--output");
    if (out.empty())
        return usageError("missing -o OUT.lp");
    double minConfidence = 0.0;
    if (!a.getDouble("--min-confidence", minConfidence, 0.0, 1.0) ||
        !a.getInt("--threads", o.threads, 0, 1024))
        return usageError(a.error());
    if (a.positional().empty())
        return usageError("expected IMAGES... (image files or a folder of them)");

    std::vector<std::string> paths;
    for (const std::string& p : a.positional()) {
        std::error_code ec;
        if (fs::is_directory(p, ec)) {
            auto files = listImageFiles(p);
            if (!files)
                return failed(files.status().message());
            paths.insert(paths.end(), files->begin(), files->end());
        } else if (fs::exists(p, ec)) {
            paths.push_back(p);
        } else {
            return failed(p + ": no such file or folder");
        }
    }

    auto res = lightsFromSphere(paths, o, terminalProgress());
    if (!res)
        return failed(res.status().message());
    const SphereLightsResult& r = *res;
    if (r.detected)
        std::printf("sphere %s\n", r.detection.describe().c_str());
    else
        std::printf("sphere %.2f,%.2f radius %.2f (given)\n", r.circle.cx, r.circle.cy,
                    r.circle.radius);

    std::error_code ec;
    const fs::path lpFolder = fs::absolute(fs::path(out), ec).parent_path().lexically_normal();
    std::vector<std::string> names;
    size_t width = 5;
    for (const std::string& p : r.paths) {
        names.push_back(nameFor(p, lpFolder));
        width = std::max(width, names.back().size());
    }
    std::printf("%-*s  %8s %8s %8s  %6s  %5s  %s\n", int(width), "image", "x", "y", "z", "elev",
                "conf", "highlight at (px)");
    std::vector<size_t> missing, weak;
    for (size_t i = 0; i < r.paths.size(); ++i) {
        const Highlight& h = r.highlights[i];
        if (!h.found) {
            missing.push_back(i);
            std::printf("%-*s  %s\n", int(width), names[i].c_str(), "no highlight");
            continue;
        }
        if (h.confidence < minConfidence)
            weak.push_back(i);
        std::printf("%-*s  %8.4f %8.4f %8.4f  %6.1f  %5.2f  %.1f,%.1f%s\n", int(width),
                    names[i].c_str(), h.direction.x(), h.direction.y(), h.direction.z(),
                    elevationDeg(h.direction), h.confidence, h.x, h.y,
                    h.confidence < minConfidence ? "  (under --min-confidence)" : "");
    }
    if (!missing.empty()) {
        std::printf("no highlight found in %zu of %zu images (left out of %s):\n", missing.size(),
                    r.paths.size(), out.c_str());
        for (size_t i : missing)
            std::printf("  %s: %s\n", names[i].c_str(), r.highlights[i].reason.c_str());
    }
    if (!weak.empty()) {
        std::printf("%zu images under --min-confidence %.2f (left out of %s):", weak.size(),
                    minConfidence, out.c_str());
        for (size_t i : weak)
            std::printf(" %s", names[i].c_str());
        std::printf("\n");
    }
    int written = 0;
    const Status s = writeSphereLightFile(out, r, minConfidence, &written);
    if (!s)
        return failed(s.message());
    std::printf("wrote %s: %d of %zu images\n", out.c_str(), written, r.paths.size());
    return 0;
}

} // namespace relume::cli
