#include "report.h"

#include "json.h"

#include "relume/color.h"
#include "relume/pca.h"

#include <cstdarg>
#include <cstdio>

namespace relume::cli {

namespace {

std::string format(const char* fmt, ...) {
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    return buf;
}

const char* formatName(SampleFormat f) {
    switch (f) {
    case SampleFormat::UInt8:
        return "8-bit";
    case SampleFormat::UInt16:
        return "16-bit";
    case SampleFormat::Float:
        return "float";
    }
    return "?";
}

std::string tileName(const Model& m, int tile) {
    return format("(%d, %d) at pixel (%d, %d)", tile % m.layout.blocksX, tile / m.layout.blocksX,
                  (tile % m.layout.blocksX) * m.layout.block,
                  (tile / m.layout.blocksX) * m.layout.block);
}

} // namespace

std::string reportText(const Report& r) {
    const EncodeStats& s = *r.stats;
    const Model& m = *r.model;
    std::string o;
    o += format("input        %d images of %dx%d (%s), %llu bytes at 8 bits\n", m.count,
                m.layout.width, m.layout.height, formatName(m.sourceFormat),
                (unsigned long long)s.inputBytes);
    if (r.settings.profile == Profile::Rd)
        o += format("settings     profile rd, quality %.1f, k up to %d (%s rank), block %d%s, %s, "
                    "%s domain, %s\n",
                    r.settings.quality, m.k, rankModeName(r.settings.rank), m.layout.block,
                    s.block.trial ? " (auto)" : "", colorModeName(r.settings.color),
                    codedDomainName(m.domain), pcaSolverName(r.settings.pca.solver));
    else
        o += format(
            "settings     profile paper, k %d (%s rank), R_B %.2f, R_A %.2f, mean %.2f bits, "
            "block %d, %s, %s domain, %s\n",
            r.settings.k, rankModeName(r.settings.rank), r.settings.rates.eigen,
            r.settings.rates.coeff, r.settings.rates.mean, m.layout.block,
            colorModeName(r.settings.color), codedDomainName(m.domain),
            pcaSolverName(r.settings.pca.solver));
    if (s.codingPasses > 0 && r.settings.profile == Profile::Paper)
        o += format("rates coded  R_B %.2f, R_A %.2f, mean %.2f bits (%s split)\n", s.rates.eigen,
                    s.rates.coeff, s.rates.mean, rateSplitName(s.split));
    if (s.block.trial)
        o +=
            format("block size   %d chosen by a trial on %d regions of 64x64: D + lambda R %.4g at "
                   "16, %.4g at 32%s\n",
                   s.block.block, s.block.regions, s.block.cost16, s.block.cost32,
                   s.block.cost8 > 0 ? format(", %.4g at 8", s.block.cost8).c_str() : "");
    if (s.eigenBytes)
        o += format("rank         %.2f components per block on average\n", s.meanRank);
    o += format("bundle       %s: %llu bytes\n", r.bundlePath.c_str(),
                (unsigned long long)s.bundleBytes);
    if (s.eigenBytes)
        o += format("  parts      header+meta %llu, mean %llu, eigenimages %llu, coefficients "
                    "%llu\n",
                    (unsigned long long)s.metaBytes, (unsigned long long)s.meanBytes,
                    (unsigned long long)s.eigenBytes, (unsigned long long)s.coeffBytes);
    o += format("ratio        %.1f:1 against the raw 8-bit pixels\n", s.ratio);
    if (r.data && r.data->fileBytes > 0)
        o += format("files        %.1f:1 against the input files (%llu bytes)%s\n",
                    double(r.data->fileBytes) / double(s.bundleBytes),
                    (unsigned long long)r.data->fileBytes,
                    s.bundleBytes >= r.data->fileBytes ? " - the bundle is not smaller than the "
                                                         "files it came from"
                                                       : "");
    if (s.evaluated) {
        const StackMetrics& e = s.metrics;
        o += format("PSNR         %.2f dB over the stack (R %.2f, G %.2f, B %.2f; MSE %.3f)\n",
                    e.psnr, e.psnrChannel[0], e.psnrChannel[1], e.psnrChannel[2], e.mse);
        o += format("worst image  %s: %.2f dB\n", m.names[size_t(e.worstImage)].c_str(),
                    e.psnrPerImage[size_t(e.worstImage)]);
        o +=
            format("worst tile   %s: %.2f dB\n", tileName(m, e.worstTile).c_str(), e.worstTilePsnr);
    } else {
        o += "PSNR         not evaluated (--no-eval)\n";
    }
    o += "time        ";
    double total = 0;
    for (const auto& p : s.phases) {
        o += format(" %s %.2f s,", p.name.c_str(), p.seconds);
        total += p.seconds;
    }
    o += format(" total %.2f s\n", total);
    return o;
}

std::string reportJson(const Report& r) {
    const EncodeStats& s = *r.stats;
    const Model& m = *r.model;
    Json j;
    j["input"] = {{"images", m.count},
                  {"width", m.layout.width},
                  {"height", m.layout.height},
                  {"format", formatName(m.sourceFormat)},
                  {"bytes", s.inputBytes}};
    j["settings"] = {{"profile", profileName(r.settings.profile)},
                     {"quality", r.settings.quality},
                     {"domain", codedDomainName(m.domain)},
                     {"k", r.settings.k},
                     {"rank", rankModeName(r.settings.rank)},
                     {"rb", r.settings.rates.eigen},
                     {"ra", r.settings.rates.coeff},
                     {"rmean", r.settings.rates.mean},
                     {"block", m.layout.block},
                     {"block_auto", s.block.trial},
                     {"color", colorModeName(r.settings.color)},
                     {"solver", pcaSolverName(r.settings.pca.solver)}};
    if (s.block.trial)
        j["block_trial"] = {{"regions", s.block.regions},
                            {"cost8", s.block.cost8},
                            {"cost16", s.block.cost16},
                            {"cost32", s.block.cost32},
                            {"seconds", s.block.seconds}};
    if (s.codingPasses > 0)
        j["coded_rates"] = {{"split", rateSplitName(s.split)},
                            {"rb", s.rates.eigen},
                            {"ra", s.rates.coeff},
                            {"rmean", s.rates.mean}};
    Json& bundle = j["bundle"];
    bundle["path"] = r.bundlePath;
    bundle["bytes"] = s.bundleBytes;
    if (s.eigenBytes) {
        bundle["meta_bytes"] = s.metaBytes;
        bundle["mean_bytes"] = s.meanBytes;
        bundle["eigen_bytes"] = s.eigenBytes;
        bundle["coeff_bytes"] = s.coeffBytes;
    }
    j["ratio"] = s.ratio;
    if (r.data && r.data->fileBytes > 0) {
        j["input_file_bytes"] = r.data->fileBytes;
        j["ratio_to_files"] = double(r.data->fileBytes) / double(s.bundleBytes);
    }
    j["evaluated"] = s.evaluated;
    if (s.evaluated) {
        const StackMetrics& e = s.metrics;
        j["psnr"] = e.psnr;
        j["mse"] = e.mse;
        j["psnr_rgb"] = Json::array();
        for (double v : e.psnrChannel)
            j["psnr_rgb"].push_back(v);
        j["worst_image"] = {{"index", e.worstImage},
                            {"name", m.names[size_t(e.worstImage)]},
                            {"psnr", e.psnrPerImage[size_t(e.worstImage)]}};
        j["worst_tile"] = {{"index", e.worstTile},
                           {"x", e.worstTile % m.layout.blocksX},
                           {"y", e.worstTile / m.layout.blocksX},
                           {"psnr", e.worstTilePsnr}};
        j["psnr_per_image"] = e.psnrPerImage;
    }
    if (s.eigenBytes) {
        j["pca_mse"] = s.pcaMse;
        j["eigen_plane_mse"] = s.eigenPlaneMse;
        j["mean_plane_mse"] = s.meanPlaneMse;
        j["coeff_mse"] = s.coeffMse;
        j["mean_rank"] = s.meanRank;
        j["coding_passes"] = s.codingPasses;
    }
    Json& seconds = j["seconds"] = Json::object();
    double total = 0;
    for (const auto& p : s.phases) {
        seconds[p.name] = p.seconds;
        total += p.seconds;
    }
    seconds["total"] = total;
    return jsonText(j);
}

std::string infoText(const BundleInfo& info, const std::string& path) {
    const Model& h = info.header;
    std::string o;
    o += format("bundle       %s, %zu bytes, format version 1\n", path.c_str(), info.fileBytes);
    o += format("images       %d of %dx%d (%s source, %s transfer)\n", h.count, h.layout.width,
                h.layout.height, formatName(h.sourceFormat),
                h.transfer == Transfer::SRGB ? "sRGB" : "linear");
    if (h.grid.isGrid)
        o += format("lights       %d x %d (theta x phi) grid%s\n", h.grid.p(), h.grid.q(),
                    h.grid.phiWraps ? ", phi wraps around" : "");
    else
        o += format("lights       %d scattered directions\n", h.count);
    if (info.settings.method >= 1)
        o += format("codec        rd, quality %.1f, %s domain, k up to %d, block %d (%d x %d "
                    "blocks), %s colour, solver %s\n",
                    info.settings.quality, codedDomainName(h.domain), h.k, h.layout.block,
                    h.layout.blocksX, h.layout.blocksY, colorModeName(h.color),
                    pcaSolverName(PcaSolver(info.settings.solver)));
    else
        o += format("codec        paper, k %d, block %d (%d x %d blocks), %s colour, R_B %.2f, "
                    "R_A %.2f, mean %.2f, %s domain, solver %s\n",
                    h.k, h.layout.block, h.layout.blocksX, h.layout.blocksY, colorModeName(h.color),
                    info.settings.rates.eigen, info.settings.rates.coeff, info.settings.rates.mean,
                    codedDomainName(h.domain), pcaSolverName(PcaSolver(info.settings.solver)));
    o += "chunks      ";
    for (const auto& [name, bytes] : info.chunkBytes)
        o += format(" %s %zu", name.c_str(), bytes);
    o += "\n";
    return o;
}

std::string infoJson(const BundleInfo& info, const std::string& path) {
    const Model& h = info.header;
    Json j;
    j["path"] = path;
    j["bytes"] = info.fileBytes;
    j["version"] = 1;
    j["images"] = h.count;
    j["width"] = h.layout.width;
    j["height"] = h.layout.height;
    j["source_format"] = formatName(h.sourceFormat);
    j["transfer"] = h.transfer == Transfer::SRGB ? "srgb" : "linear";
    Json& lights = j["lights"];
    lights["grid"] = h.grid.isGrid;
    if (h.grid.isGrid) {
        lights["theta"] = h.grid.p();
        lights["phi"] = h.grid.q();
    }
    j["k"] = h.k;
    j["block"] = h.layout.block;
    j["color"] = colorModeName(h.color);
    j["method"] = info.settings.method >= 1 ? "rd" : "paper";
    j["domain"] = codedDomainName(h.domain);
    if (info.settings.method >= 1)
        j["quality"] = info.settings.quality;
    j["rb"] = info.settings.rates.eigen;
    j["ra"] = info.settings.rates.coeff;
    j["rmean"] = info.settings.rates.mean;
    j["solver"] = pcaSolverName(PcaSolver(info.settings.solver));
    Json& chunks = j["chunks"] = Json::object();
    for (const auto& [name, bytes] : info.chunkBytes)
        chunks[name] = bytes;
    return jsonText(j);
}

} // namespace relume::cli
