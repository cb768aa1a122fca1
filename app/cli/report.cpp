#include "report.h"

#include "json_writer.h"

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
        o += format("settings     profile rd, quality %.1f, k up to %d (%s rank), block %d, %s, "
                    "%s domain, %s\n",
                    r.settings.quality, m.k, rankModeName(r.settings.rank), r.settings.block,
                    colorModeName(r.settings.color), codedDomainName(m.domain),
                    pcaSolverName(r.settings.pca.solver));
    else
        o += format(
            "settings     profile paper, k %d (%s rank), R_B %.2f, R_A %.2f, mean %.2f bits, "
            "block %d, %s, %s domain, %s\n",
            r.settings.k, rankModeName(r.settings.rank), r.settings.rateEigen, r.settings.rateCoeff,
            r.settings.rateMean, r.settings.block, colorModeName(r.settings.color),
            codedDomainName(m.domain), pcaSolverName(r.settings.pca.solver));
    if (s.codingPasses > 0 && r.settings.profile == Profile::Paper)
        o += format("rates coded  R_B %.2f, R_A %.2f, mean %.2f bits (%s split)\n", s.rateEigen,
                    s.rateCoeff, s.rateMean, rateSplitName(s.split));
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
    JsonWriter j;
    j.beginObject();
    j.beginObject("input")
        .value("images", m.count)
        .value("width", m.layout.width)
        .value("height", m.layout.height)
        .value("format", formatName(m.sourceFormat))
        .value("bytes", (unsigned long long)s.inputBytes)
        .endObject();
    j.beginObject("settings")
        .value("profile", profileName(r.settings.profile))
        .value("quality", r.settings.quality)
        .value("domain", codedDomainName(m.domain))
        .value("k", r.settings.k)
        .value("rank", rankModeName(r.settings.rank))
        .value("rb", r.settings.rateEigen)
        .value("ra", r.settings.rateCoeff)
        .value("rmean", r.settings.rateMean)
        .value("block", r.settings.block)
        .value("color", colorModeName(r.settings.color))
        .value("solver", pcaSolverName(r.settings.pca.solver))
        .endObject();
    if (s.codingPasses > 0)
        j.beginObject("coded_rates")
            .value("split", rateSplitName(s.split))
            .value("rb", s.rateEigen)
            .value("ra", s.rateCoeff)
            .value("rmean", s.rateMean)
            .endObject();
    j.beginObject("bundle")
        .value("path", r.bundlePath)
        .value("bytes", (unsigned long long)s.bundleBytes);
    if (s.eigenBytes)
        j.value("meta_bytes", (unsigned long long)s.metaBytes)
            .value("mean_bytes", (unsigned long long)s.meanBytes)
            .value("eigen_bytes", (unsigned long long)s.eigenBytes)
            .value("coeff_bytes", (unsigned long long)s.coeffBytes);
    j.endObject();
    j.value("ratio", s.ratio);
    if (r.data && r.data->fileBytes > 0)
        j.value("input_file_bytes", (unsigned long long)r.data->fileBytes)
            .value("ratio_to_files", double(r.data->fileBytes) / double(s.bundleBytes));
    j.value("evaluated", s.evaluated);
    if (s.evaluated) {
        const StackMetrics& e = s.metrics;
        j.value("psnr", e.psnr).value("mse", e.mse);
        j.beginArray("psnr_rgb");
        for (double v : e.psnrChannel)
            j.value(nullptr, v);
        j.endArray();
        j.beginObject("worst_image")
            .value("index", e.worstImage)
            .value("name", m.names[size_t(e.worstImage)])
            .value("psnr", e.psnrPerImage[size_t(e.worstImage)])
            .endObject();
        j.beginObject("worst_tile")
            .value("index", e.worstTile)
            .value("x", e.worstTile % m.layout.blocksX)
            .value("y", e.worstTile / m.layout.blocksX)
            .value("psnr", e.worstTilePsnr)
            .endObject();
        j.beginArray("psnr_per_image");
        for (double v : e.psnrPerImage)
            j.value(nullptr, v);
        j.endArray();
    }
    if (s.eigenBytes)
        j.value("pca_mse", s.pcaMse)
            .value("eigen_plane_mse", s.eigenPlaneMse)
            .value("mean_plane_mse", s.meanPlaneMse)
            .value("coeff_mse", s.coeffMse)
            .value("mean_rank", s.meanRank)
            .value("coding_passes", s.codingPasses);
    j.beginObject("seconds");
    double total = 0;
    for (const auto& p : s.phases) {
        j.value(p.name.c_str(), p.seconds);
        total += p.seconds;
    }
    j.value("total", total);
    j.endObject();
    j.endObject();
    return j.str();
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
                    info.settings.rateEigen, info.settings.rateCoeff, info.settings.rateMean,
                    codedDomainName(h.domain), pcaSolverName(PcaSolver(info.settings.solver)));
    o += "chunks      ";
    for (const auto& [name, bytes] : info.chunkBytes)
        o += format(" %s %zu", name.c_str(), bytes);
    o += "\n";
    return o;
}

std::string infoJson(const BundleInfo& info, const std::string& path) {
    const Model& h = info.header;
    JsonWriter j;
    j.beginObject();
    j.value("path", path).value("bytes", (unsigned long long)info.fileBytes).value("version", 1);
    j.value("images", h.count).value("width", h.layout.width).value("height", h.layout.height);
    j.value("source_format", formatName(h.sourceFormat))
        .value("transfer", h.transfer == Transfer::SRGB ? "srgb" : "linear");
    j.beginObject("lights").value("grid", h.grid.isGrid);
    if (h.grid.isGrid)
        j.value("theta", h.grid.p()).value("phi", h.grid.q());
    j.endObject();
    j.value("k", h.k).value("block", h.layout.block).value("color", colorModeName(h.color));
    j.value("method", info.settings.method >= 1 ? "rd" : "paper")
        .value("domain", codedDomainName(h.domain));
    if (info.settings.method >= 1)
        j.value("quality", info.settings.quality);
    j.value("rb", info.settings.rateEigen)
        .value("ra", info.settings.rateCoeff)
        .value("rmean", info.settings.rateMean)
        .value("solver", pcaSolverName(PcaSolver(info.settings.solver)));
    j.beginObject("chunks");
    for (const auto& [name, bytes] : info.chunkBytes)
        j.value(name.c_str(), (unsigned long long)bytes);
    j.endObject();
    j.endObject();
    return j.str();
}

} // namespace relume::cli
