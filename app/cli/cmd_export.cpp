// relume-cli export: a bundle for the RTI viewers (OpenLIME / Relight web viewer directory, or a
// legacy PTM 1.2 LRGB file for RTIViewer). The work is in relume/web_export.h.
#include "args.h"
#include "commands.h"
#include "json.h"

#include "relume/bundle.h"
#include "relume/tiled_bundle.h"
#include "relume/web_export.h"

#include <chrono>
#include <cstdio>

namespace relume::cli {

namespace {

int exportUsage(const std::string& message) {
    std::fprintf(stderr, "relume-cli export: %s (see relume-cli --help)\n", message.c_str());
    return 2;
}

int exportFailure(const Status& s) {
    std::fprintf(stderr, "relume-cli export: %s\n", s.message().c_str());
    return 1;
}

} // namespace

int cmdExport(const std::vector<std::string>& argv) {
    Args a(argv, {"--json", "--no-deblock", "--verify"},
           {"-o", "--output", "--format", "--model", "--planes", "--refine", "--resolution",
            "--quality", "--tiles", "--tile-size", "--threads"});
    WebExportOptions o;
    if (!a.ok() || !a.getInt("--threads", o.threads, 0, 256) ||
        !a.getInt("--planes", o.planes, 3, 96) || !a.getInt("--refine", o.refine, 0, 96) ||
        !a.getInt("--resolution", o.resolution, 2, 64) ||
        !a.getInt("--quality", o.quality, 0, 100) || !a.getInt("--tile-size", o.tileSize, 16, 8192))
        return exportUsage(a.error());
    if (a.positional().size() != 1)
        return exportUsage("expected one BUNDLE");
    const std::string out = a.get("-o", a.get("--output"));
    if (out.empty())
        return exportUsage("missing -o OUT");
    const std::string format = a.get("--format", "openlime");
    if (format != "openlime" && format != "ptm")
        return exportUsage("--format must be openlime or ptm");
    const std::string model = a.get("--model", "bilinear");
    if (model == "bilinear")
        o.model = WebModel::Bilinear;
    else if (model == "hsh")
        o.model = WebModel::Hsh;
    else
        return exportUsage("--model must be bilinear or hsh");
    if (o.planes % 3 != 0 || o.refine % 3 != 0 || o.refine > o.planes)
        return exportUsage(
            "--planes and --refine must be multiples of 3, --refine at most --planes");
    if (o.model == WebModel::Hsh &&
        (a.has("--planes") || a.has("--refine") || a.has("--resolution")))
        return exportUsage("--model hsh has 27 planes: no --planes, --refine or --resolution");
    const std::string tiles = a.get("--tiles", "none");
    if (tiles != "none" && tiles != "deepzoom")
        return exportUsage("--tiles must be none or deepzoom");
    o.deepZoom = tiles == "deepzoom";
    if (format == "ptm" && (a.has("--model") || a.has("--planes") || a.has("--refine") ||
                            a.has("--resolution") || a.has("--tiles") || a.has("--quality")))
        return exportUsage(
            "--format ptm takes none of --model, --planes, --refine, --resolution, --tiles, "
            "--quality");

    const auto t0 = std::chrono::steady_clock::now();
    const bool json = a.has("--json");
    auto printPtm = [&](const PtmReport& r) {
        const double secs =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (json) {
            Json w = {
                {"output", out},    {"format", "ptm"},           {"ptm_format", "PTM_FORMAT_LRGB"},
                {"width", r.width}, {"height", r.height},        {"lights", r.lights},
                {"bytes", r.bytes}, {"model_psnr", r.modelPsnr}, {"export_psnr", r.exportPsnr},
                {"seconds", secs}};
            std::fputs(jsonText(w).c_str(), stdout);
        } else {
            std::printf("%s: PTM 1.2 LRGB, %dx%d, %d lights, %llu bytes\n", out.c_str(), r.width,
                        r.height, r.lights, (unsigned long long)r.bytes);
            std::printf("PSNR against the bundle's relighting at the captured lights: fitted "
                        "model %.2f dB, file as written %.2f dB (%.1f s)\n",
                        r.modelPsnr, r.exportPsnr, secs);
        }
        return 0;
    };
    if (isTiledBundleFile(a.positional()[0])) {
        // Streamed tile by tile (relume/web_export.h); the OpenLIME models are fitted to the
        // whole image's relighting at once, which a tiled (large) bundle is made to avoid.
        if (format != "ptm")
            return exportFailure(Status::error(
                ErrorCode::Unsupported,
                a.positional()[0] +
                    ": a tiled bundle exports as --format ptm (written tile by tile); "
                    "--format openlime reads untiled bundles only"));
        auto r = exportPtmTiled(a.positional()[0], out, !a.has("--no-deblock"), o.threads);
        if (!r)
            return exportFailure(r.status());
        return printPtm(*r);
    }
    auto m = loadBundle(a.positional()[0], o.threads);
    if (!m)
        return exportFailure(m.status());
    m->deblock = !a.has("--no-deblock");
    const WebReference ref = webReference(*m, o.threads);

    if (format == "ptm") {
        auto r = exportPtm(ref, out);
        if (!r)
            return exportFailure(r.status());
        return printPtm(*r);
    }

    auto r = exportOpenLime(ref, out, o);
    if (!r)
        return exportFailure(r.status());
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (a.has("--verify")) {
        // An independent re-read (exportOpenLime already evaluated what it wrote).
        auto again = evaluateOpenLime(out, ref);
        if (!again)
            return exportFailure(again.status());
        r->exportPsnr = *again;
    }
    if (json) {
        Json w = {{"output", out},
                  {"format", "openlime"},
                  {"type", r->type},
                  {"colorspace", r->colorspace},
                  {"nplanes", r->planes},
                  {"resolution", r->resolution},
                  {"quality", r->quality},
                  {"width", r->width},
                  {"height", r->height},
                  {"lights", r->lights},
                  {"tiles", tiles},
                  {"files", r->files.size()},
                  {"bytes", r->bytes},
                  {"model_psnr", r->modelPsnr},
                  {"export_psnr", r->exportPsnr},
                  {"seconds", secs}};
        std::fputs(jsonText(w).c_str(), stdout);
    } else {
        std::printf("%s: OpenLIME/Relight %s, colorspace %s, %d planes", out.c_str(),
                    r->type.c_str(), r->colorspace.c_str(), r->planes);
        if (r->resolution > 0)
            std::printf(", light grid %dx%d", r->resolution, r->resolution);
        std::printf(", %dx%d, %d lights, JPEG quality %d; %zu files, %llu bytes%s\n", r->width,
                    r->height, r->lights, r->quality, r->files.size(), (unsigned long long)r->bytes,
                    o.deepZoom ? " (with Deep Zoom pyramids)" : "");
        std::printf("PSNR against the bundle's relighting at the captured lights: fitted model "
                    "%.2f dB, files as written %.2f dB (%.1f s)\n",
                    r->modelPsnr, r->exportPsnr, secs);
    }
    return 0;
}

} // namespace relume::cli
