// relume-cli relight: the bundle under any lights, and the views RTI users expect (a normal
// map by photometric stereo, specular enhancement, raking light).
#include "commands.h"

#include "args.h"
#include "cmd_tiled.h"

#include "relume/bundle.h"
#include "relume/image_io.h"
#include "relume/metrics.h"
#include "relume/normals.h"
#include "relume/relight.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>

namespace fs = std::filesystem;

namespace relume::cli {

namespace {

int usage(const std::string& message) {
    std::fprintf(stderr, "relume-cli relight: %s (see relume-cli --help)\n", message.c_str());
    return 2;
}

int failure(const Status& s) {
    std::fprintf(stderr, "relume-cli relight: %s\n", s.message().c_str());
    return 1;
}

double seconds(std::chrono::steady_clock::time_point since) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

enum class Mode { Relit, Normals, Specular, Raking };

bool parseMode(const std::string& s, Mode& out) {
    if (s == "relit")
        out = Mode::Relit;
    else if (s == "normals")
        out = Mode::Normals;
    else if (s == "specular")
        out = Mode::Specular;
    else if (s == "raking")
        out = Mode::Raking;
    else
        return false;
    return true;
}

} // namespace

int cmdRelight(const std::vector<std::string>& argv) {
    Args a(argv, {"--no-deblock"},
           {"-o", "--output", "--light", "--exposure", "--threads", "--mode", "--elevation",
            "--azimuth", "--contrast", "--specular-exponent", "--specular-strength",
            "--normal-lights", "--region"},
           {"--light"});
    int threads = 0, normalLights = 64;
    double exposure = 0, elevation = 15, azimuth = 0, contrast = 1;
    SpecularParams spec;
    if (!a.ok() || !a.getInt("--threads", threads, 0, 256) ||
        !a.getDouble("--exposure", exposure, -30, 30) ||
        !a.getDouble("--elevation", elevation, 0, 90) ||
        !a.getDouble("--azimuth", azimuth, -360, 360) ||
        !a.getDouble("--contrast", contrast, 0.25, 4) ||
        !a.getDouble("--specular-exponent", spec.exponent, 1, 10000) ||
        !a.getDouble("--specular-strength", spec.strength, 0, 100) ||
        !a.getInt("--normal-lights", normalLights, 4, 100000))
        return usage(a.error());
    Mode mode = Mode::Relit;
    if (a.has("--mode") && !parseMode(a.get("--mode"), mode))
        return usage("--mode must be relit, normals, specular or raking, got '" + a.get("--mode") +
                     "'");
    if (a.positional().size() != 1)
        return usage("expected one BUNDLE");
    const std::string out = a.get("-o", a.get("--output"));
    if (out.empty())
        return usage("missing -o OUT.png");
    std::vector<Light> lights;
    for (const std::string& text : a.all("--light")) {
        Light l;
        std::string err;
        if (!parseLight(text, l, err))
            return usage(err);
        lights.push_back(l);
    }
    if ((mode == Mode::Relit || mode == Mode::Specular) && lights.empty())
        return usage("give at least one --light X,Y,Z");
    if ((mode == Mode::Raking || mode == Mode::Normals) && !lights.empty())
        return usage(
            std::string("--light does not go with --mode ") +
            (mode == Mode::Raking ? "raking (it takes --elevation and --azimuth)" : "normals"));
    if (mode != Mode::Raking && (a.has("--elevation") || a.has("--azimuth") || a.has("--contrast")))
        return usage("--elevation, --azimuth and --contrast go with --mode raking");
    if (mode != Mode::Specular && (a.has("--specular-exponent") || a.has("--specular-strength")))
        return usage("--specular-exponent and --specular-strength go with --mode specular");
    const std::string ext = fs::path(out).extension().string();
    const bool exr = ext == ".exr" || ext == ".EXR";
    if (mode == Mode::Normals && exr)
        return usage("--mode normals writes an 8-bit normal map: give OUT.png");
    if (mode == Mode::Raking)
        lights.push_back(rakingLight(elevation, azimuth));

    const auto t0 = std::chrono::steady_clock::now();
    if (mode == Mode::Normals && a.has("--region"))
        return usage("--region does not go with --mode normals");
    // Packed: the tiles each block keeps, what relighting reads (the normals expand them).
    auto region = loadRegion(a.positional()[0], a.get("--region"), threads,
                             ModelPlanes::Packed); // cmd_tiled.cpp
    if (!region)
        return region.status().code() == ErrorCode::InvalidArgument
                   ? usage(region.status().message())
                   : failure(region.status());
    region->model.deblock = !a.has("--no-deblock");
    const double loadSeconds = seconds(t0);
    auto shared = std::make_shared<const Model>(std::move(region->model));

    NormalMap normals;
    double normalSeconds = 0;
    if (mode == Mode::Normals || mode == Mode::Specular) {
        const auto t1 = std::chrono::steady_clock::now();
        NormalOptions no;
        no.maxLights = normalLights;
        no.threads = threads;
        auto n = estimateNormals(*shared, no);
        if (!n)
            return failure(
                Status::error(n.status().code(), a.positional()[0] + ": " + n.status().message()));
        normals = std::move(*n);
        normalSeconds = seconds(t1);
    }
    if (mode == Mode::Normals) {
        Status s = writeNormalMap(out, normals);
        if (!s)
            return failure(s);
        size_t valid = 0;
        for (uint8_t v : normals.valid)
            valid += v;
        std::printf("normals %s from %d of %d lights: %dx%d, %.1f%% of pixels fitted, load %.3f s, "
                    "normals %.3f s\n",
                    out.c_str(), normals.lightsUsed, int(shared->directions.size()), normals.width,
                    normals.height, 100.0 * double(valid) / double(normals.valid.size()),
                    loadSeconds, normalSeconds);
        return 0;
    }

    RelightEngine engine(shared);
    const auto t1 = std::chrono::steady_clock::now();
    ImageF img = engine.relight(lights, threads);
    if (mode == Mode::Specular)
        addSpecular(img, normals, lights, spec);
    if (mode == Mode::Raking)
        boostContrast(img, contrast);
    const double relightSeconds = seconds(t1);
    img = cropToRegion(*region, img);
    const float gain = float(std::exp2(exposure));
    for (float& v : img.data)
        v *= gain;
    Status s;
    if (exr) {
        RawImage raw;
        raw.info = {img.width, img.height, 3, SampleFormat::Float};
        raw.f32 = img.data;
        s = writeImage(out, raw);
    } else {
        s = writeImage8(out, img, displayTransfer(shared->sourceFormat, shared->transfer));
    }
    if (!s)
        return failure(s);
    const char* what = mode == Mode::Relit      ? "relit"
                       : mode == Mode::Specular ? "specular"
                                                : "raking";
    std::printf("%s %s under %zu light(s): %dx%d, load %.3f s, ", what, out.c_str(), lights.size(),
                img.width, img.height, loadSeconds);
    if (mode == Mode::Specular)
        std::printf("normals %.3f s, ", normalSeconds);
    const std::string note = regionNote(*region);
    std::printf("relight %.4f s%s%s\n", relightSeconds, note.empty() ? "" : "; ", note.c_str());
    return 0;
}

} // namespace relume::cli
