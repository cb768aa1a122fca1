// relume-cli eval INPUT --holdout N [encode options] [--json]: held-out evaluation
// (relume/heldout.h). Every N-th light is left out, the rest encoded in memory, the bundle relit
// at the held-out directions and compared with the photographs, next to per-pixel PTM and HSH
// least-squares fits of the same kept lights.
#include "args.h"
#include "commands.h"
#include "json.h"

#include "relume/color.h"
#include "relume/heldout.h"

#include <chrono>
#include <cstdio>
#include <string>
#include <unistd.h>

namespace relume::cli {

namespace {

int holdoutUsage(const std::string& message) {
    std::fprintf(stderr, "relume-cli eval: %s (see relume-cli --help)\n", message.c_str());
    return 2;
}

int holdoutFailure(const Status& s) {
    std::fprintf(stderr, "relume-cli eval: %s\n", s.message().c_str());
    return 1;
}

const char* kindText(const InterpolationParams& p) {
    if (p.kind == InterpolationParams::Kind::Piecewise)
        return "piecewise";
    return p.width > 0 ? "kernel" : "trend";
}

std::string interpolationText(const InterpolationParams& p) {
    char buf[200];
    if (p.kind == InterpolationParams::Kind::Piecewise)
        std::snprintf(buf, sizeof buf, "piecewise (bilinear/barycentric)");
    else if (p.width > 0)
        std::snprintf(buf, sizeof buf,
                      "Gaussian RBF width %.4f, ridge %.3g, on an HSH trend of %d terms", p.width,
                      p.lambda, p.trendTerms);
    else
        std::snprintf(buf, sizeof buf, "HSH least squares, %d terms", p.trendTerms);
    return buf;
}

std::string holdoutJson(const HoldoutResult& r, int every) {
    Json j;
    j["holdout_every"] = every;
    j["kept"] = r.kept;
    j["held_out"] = r.heldOut;
    j["bundle_bytes"] = r.bundleBytes;
    j["interpolation"] = {{"kind", kindText(r.interpolation)},
                          {"trend_terms", r.interpolation.trendTerms},
                          {"width", r.interpolation.width},
                          {"ridge", r.interpolation.lambda},
                          {"loo_piecewise", r.interpolation.looPiecewise},
                          {"loo_kernel", r.interpolation.looKernel}};
    auto scores = [](const HoldoutScores& s, bool withRelume) {
        Json o = Json::object();
        if (withRelume) {
            o["relume"] = s.relume;
            o["piecewise"] = s.piecewise;
        }
        o["ptm"] = s.ptm;
        o["hsh9"] = s.hsh9;
        if (s.hsh16 > 0)
            o["hsh16"] = s.hsh16;
        return o;
    };
    j["psnr"] = scores(r.psnr, true);
    j["best_fit"] = r.psnr.bestFit();
    j["margin_db"] = r.psnr.relume - r.psnr.bestFit();
    j["ptm_domain"] = r.ptmDomain;
    j["hsh9_domain"] = r.hsh9Domain;
    if (!r.hsh16Domain.empty())
        j["hsh16_domain"] = r.hsh16Domain;
    j["fits_stored"] = scores(r.storedFits, false);
    j["fits_linear"] = scores(r.linearFits, false);
    j["captured_psnr_relume"] = r.capturedRelume;
    j["captured_psnr_piecewise"] = r.capturedPiecewise;
    j["encode_seconds"] = r.encodeSeconds;
    j["seconds"] = r.seconds;
    Json images = Json::array();
    for (const HoldoutImage& im : r.images) {
        Json o = {{"name", im.name},          {"x", im.dir.x()},
                  {"y", im.dir.y()},          {"z", im.dir.z()},
                  {"relume", im.psnr.relume}, {"piecewise", im.psnr.piecewise},
                  {"ptm", im.psnr.ptm},       {"hsh9", im.psnr.hsh9}};
        if (im.psnr.hsh16 > 0)
            o["hsh16"] = im.psnr.hsh16;
        images.push_back(std::move(o));
    }
    j["images"] = std::move(images);
    return jsonText(j);
}

std::string holdoutText(const HoldoutResult& r, int every, const std::string& input) {
    std::string s;
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "held-out evaluation of %s: every %dth light left out (%d held out, %d kept), "
                  "bundle %llu bytes\n",
                  input.c_str(), every, r.heldOut, r.kept, (unsigned long long)r.bundleBytes);
    s += buf;
    s += "interpolation: " + interpolationText(r.interpolation);
    if (r.interpolation.looPiecewise > 0) {
        std::snprintf(buf, sizeof buf, " (leave-one-out error %.4g, piecewise %.4g)",
                      r.interpolation.looKernel, r.interpolation.looPiecewise);
        s += buf;
    }
    s += "\n";
    std::snprintf(buf, sizeof buf, "%-24s %8s %9s %7s %7s %7s\n", "image", "relume", "piecewise",
                  "PTM", "HSH9", "HSH16");
    s += buf;
    for (const HoldoutImage& im : r.images) {
        std::snprintf(buf, sizeof buf, "%-24s %8.2f %9.2f %7.2f %7.2f %7.2f\n", im.name.c_str(),
                      im.psnr.relume, im.psnr.piecewise, im.psnr.ptm, im.psnr.hsh9, im.psnr.hsh16);
        s += buf;
    }
    std::snprintf(buf, sizeof buf, "%-24s %8.2f %9.2f %7.2f %7.2f %7.2f\n", "all held out (dB)",
                  r.psnr.relume, r.psnr.piecewise, r.psnr.ptm, r.psnr.hsh9, r.psnr.hsh16);
    s += buf;
    std::snprintf(buf, sizeof buf,
                  "relume - best fit: %+.2f dB (fits: PTM on %s values, HSH9 on %s%s%s)\n",
                  r.psnr.relume - r.psnr.bestFit(), r.ptmDomain.c_str(), r.hsh9Domain.c_str(),
                  r.hsh16Domain.empty() ? "" : ", HSH16 on ", r.hsh16Domain.c_str());
    s += buf;
    std::snprintf(buf, sizeof buf,
                  "at the kept lights: %.2f dB through the interpolation, %.2f dB piecewise\n",
                  r.capturedRelume, r.capturedPiecewise);
    s += buf;
    std::snprintf(buf, sizeof buf, "time: encode %.2f s, all %.2f s\n", r.encodeSeconds, r.seconds);
    s += buf;
    return s;
}

} // namespace

int cmdEvalHoldout(const std::vector<std::string>& argv) {
    Args a(argv, {"--json"},
           {"--holdout", "--profile", "--quality", "--k", "--block", "--domain", "--threads",
            "--transfer"});
    HoldoutSettings hs;
    EncodeSettings& s = hs.encode;
    if (a.ok() && a.has("--profile")) {
        if (!parseProfile(a.get("--profile"), s.profile))
            return holdoutUsage("--profile must be rd or paper");
        if (s.profile == Profile::Paper) {
            s.rank = RankMode::Fixed;
            s.k = 9;
        }
    }
    if (a.ok() && a.has("--domain")) {
        CodedDomain d;
        if (!parseCodedDomain(a.get("--domain").c_str(), d))
            return holdoutUsage("--domain must be stored, linear or log");
        s.domain = d;
    }
    if (!a.ok() || !a.getInt("--holdout", hs.every, 2, 1000000) || !a.getInt("--k", s.k, 0, 255) ||
        !a.getIntChoice("--block", s.block, {8, 16, 32}, "auto", 0) ||
        !a.getInt("--threads", s.threads, 0, 256) || !a.getDouble("--quality", s.quality, 0, 100))
        return holdoutUsage(a.error());
    if (a.positional().size() != 1)
        return holdoutUsage("with --holdout, expected one INPUT (no BUNDLE: it encodes the kept "
                            "lights itself)");
    LoadOptions lo;
    lo.threads = s.threads;
    if (a.has("--transfer")) {
        const std::string t = a.get("--transfer");
        if (t == "auto")
            lo.transfer = TransferOption::Auto;
        else if (t == "srgb")
            lo.transfer = TransferOption::SRGB;
        else if (t == "linear")
            lo.transfer = TransferOption::Linear;
        else
            return holdoutUsage("--transfer must be auto, srgb or linear");
    }
    auto data = loadDataSet(a.positional()[0], lo);
    if (!data)
        return data.status().code() == ErrorCode::InvalidArgument
                   ? holdoutUsage(data.status().message())
                   : holdoutFailure(data.status());
    auto r = evaluateHoldout(*data, hs);
    if (!r)
        return r.status().code() == ErrorCode::InvalidArgument ? holdoutUsage(r.status().message())
                                                               : holdoutFailure(r.status());
    std::fputs(
        (a.has("--json") ? holdoutJson(*r, hs.every) : holdoutText(*r, hs.every, a.positional()[0]))
            .c_str(),
        stdout);
    return 0;
}

} // namespace relume::cli
