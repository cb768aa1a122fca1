#include "commands.h"

#include "args.h"
#include "cmd_tiled.h"
#include "report.h"

#include "relume/bundle.h"
#include "relume/color.h"
#include "relume/dataset.h"
#include "relume/encoder.h"
#include "relume/file_util.h"
#include "relume/image_io.h"
#include "relume/light_file.h"
#include "relume/metrics.h"
#include "relume/rate_control.h"
#include "relume/relight.h"
#include "relume/sample_scene.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <unistd.h>

namespace fs = std::filesystem;

namespace relume::cli {

namespace {

int usage(const std::string& cmd, const std::string& message) {
    std::fprintf(stderr, "relume-cli %s: %s (see relume-cli --help)\n", cmd.c_str(),
                 message.c_str());
    return 2;
}

int failure(const std::string& cmd, const Status& s) {
    std::fprintf(stderr, "relume-cli %s: %s\n", cmd.c_str(), s.message().c_str());
    return 1;
}

double seconds(std::chrono::steady_clock::time_point since) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

bool parseTransfer(const std::string& s, TransferOption& out) {
    if (s == "auto")
        out = TransferOption::Auto;
    else if (s == "srgb")
        out = TransferOption::SRGB;
    else if (s == "linear")
        out = TransferOption::Linear;
    else
        return false;
    return true;
}

Result<DataSet> loadInput(const std::string& input, const Args& a, double& readSeconds) {
    LoadOptions lo;
    if (a.has("--transfer") && !parseTransfer(a.get("--transfer"), lo.transfer))
        return Status::error(ErrorCode::InvalidArgument, "--transfer must be auto, srgb or linear");
    const auto t0 = std::chrono::steady_clock::now();
    auto data = loadDataSet(input, lo, terminalProgress());
    readSeconds = seconds(t0);
    if (data)
        for (const std::string& w : data->warnings)
            std::fprintf(stderr, "relume-cli: warning: %s\n", w.c_str());
    return data;
}

bool parseBytes(const std::string& text, double& out) {
    try {
        size_t used = 0;
        double v = std::stod(text, &used);
        const std::string suffix = text.substr(used);
        if (suffix == "K" || suffix == "k")
            v *= 1024;
        else if (suffix == "M" || suffix == "m")
            v *= 1024 * 1024;
        else if (!suffix.empty())
            return false;
        if (!std::isfinite(v) || v < 64)
            return false;
        out = v;
        return true;
    } catch (...) {
        return false;
    }
}

// A bundle's stored names are written under OUT_DIR; refuse anything that would escape it.
std::string safeName(const std::string& name) {
    fs::path p(name);
    if (p.is_absolute() || name.find("..") != std::string::npos)
        return p.filename().string();
    return name;
}

} // namespace

void printUsage(std::FILE* to) {
    std::fprintf(to, R"(relume-cli %s - compressed image-based relighting (block-wise PCA)

usage:
  relume-cli sample OUT_DIR [--size N] [--theta T] [--phi P] [--backdrop lit|dark] [--sphere]
      Render the built-in sample scene (N x N, T x P light grid; default 512, 30 x 40) to
      OUT_DIR/img_TTT_PPP.png and OUT_DIR/lights.lp. --backdrop dark: the floor around the
      table is a black cloth the lights do not reach (a flat background); default lit.
      --sphere: a black glossy reference sphere on the table (for relume-cli lights).
  relume-cli encode INPUT -o OUT.relume [--profile rd|paper] [--quality Q] [--k K]
      [--domain stored|linear|log] [--rb R] [--ra R] [--rmean R] [--block 8|16|32|auto]
      [--rank adaptive|fixed] [--split balanced|manual] [--color mixed|separated]
      [--solver randomized|gram|exact] [--transfer auto|srgb|linear]
      [--target-psnr DB | --target-size BYTES[K|M]]
      [--threads N] [--no-eval] [--no-sample-blocks] [--no-light-transform] [--json]
      [--tile T] [--memory BYTES] [--overview N]
      INPUT is a .lp file or a folder holding one. --no-eval: no PSNR pass after coding.
      --tile T: a tiled bundle (format version 2): T x T pixel tiles (a multiple of the block)
      coded apart, an index and an overview (the image downsampled, at most N px a side, default
      256), read band by band from the files under --memory (default: half the RAM, at most 8G;
      0: the stack read whole). Images over 16 megapixels, or a stack that does not fit --memory, are
      tiled (256 px) by default under profile rd; --tile 0: never.
      --profile rd (the default): one knob, --quality Q (default 38; higher is better and
      larger), the nominal PSNR in dB the quantisers aim at; every step (mean, eigenimages,
      coefficients) is weighted by how much its error shows in the images, and each block keeps
      the components worth their bits (k, default 32, is the cap, at most the lights - 1), or,
      where that costs less (lights at most 2k and 255), its samples themselves: sharp detail that
      differs from light to light, such as a JPEG capture's own noise (--no-sample-blocks: PCA
      everywhere). With at most 400 lights the coefficients are coded in one basis of principal
      modes over the lights, shared by all blocks, where that is smaller (--no-light-transform:
      predicted along the light path).
      Coded in the stored values of 8/16-bit files (--domain stored) or a log curve for float
      files (--domain log); --domain linear codes linear radiance. Mixed colour only.
      --profile paper: the method as published (Lloyd-Max, bit allocation, k 9 fixed, linear
      radiance, R_B 3.0, R_A 4.0, mean 3.0, 2:1:1). With it: --rank adaptive makes k the cap
      per block; --split balanced (the default with an adaptive rank) takes the three rates as
      a budget and moves bits between the mean, the eigenimages and the coefficients until each
      buys the same error per bit; --split manual (the default with --rank fixed) codes
      exactly the rates given.
      --block auto (the default): under rd, 8, 16 or 32, whichever codes a sample of the image
      (about one 64x64 region in 16) at the lowest error + lambda bits (8 is tried where 16
      beats 32, and taken at 3%% below 16); 16 under paper and tiles.
      --target-psnr finds the smallest bundle within
      0.3 dB of the target; --target-size the best PSNR within 3%% under the size; under rd
      they search the quality (and raise k when the target needs more components), under paper
      they shift R_B, R_A and the mean rate together; both say how many trial encodes they
      needed.
  relume-cli decode BUNDLE -o OUT_DIR [--threads N] [--no-deblock] [--region X,Y,W,H]
      Rebuild every sample image (same file names as the .lp) and OUT_DIR/lights.lp.
      --region (decode, relight): only that pixel rectangle; of a tiled bundle only the tiles
      it touches are read (the command says how many bytes).
      --no-deblock (decode, relight, eval): without the filter at tile edges (profile rd).
  relume-cli relight BUNDLE -o OUT.png --light X,Y,Z[,INTENSITY[,R,G,B]] [--light ...]
      [--exposure EV] [--threads N] [--no-deblock] [--mode relit|normals|specular|raking]
      [--region X,Y,W,H]
      Relight under one or more directional lights (x right, y up, z toward the camera).
      OUT.exr writes linear float radiance; other extensions 8-bit with the source's transfer.
      --mode normals (no --light): a normal map by robust photometric stereo on the decoded
      images at up to --normal-lights N captured lights (default 64), OpenGL convention
      (RGB = (n + 1) / 2, +Y up, +Z toward the viewer), 8-bit PNG.
      --mode specular: the relit image plus a Blinn-Phong highlight from those normals
      [--specular-exponent E (default 40)] [--specular-strength S (default 0.5)].
      --mode raking (no --light): one light [--elevation DEG (default 15)] above the surface
      at [--azimuth DEG (default 0, from +x toward +y)], [--contrast F (default 1, up to 4)].
  relume-cli info BUNDLE [--json]
  relume-cli eval INPUT BUNDLE [--json] [--transfer ...] [--threads N] [--no-deblock]
      Error of the bundle against the original stack.
  relume-cli eval INPUT --holdout N [--profile rd|paper] [--quality Q] [--k K] [--block 8|16|32|auto]
      [--domain ...] [--transfer ...] [--threads N] [--json]
      Held-out evaluation: every N-th light (the first, the N+1-th, ...) is left out, the rest
      encoded in memory, the bundle relit at the held-out directions and compared with those
      photographs (PSNR per image and over all), next to per-pixel least-squares PTM (6 terms)
      and HSH (9 and 16 terms) fits of the same kept lights, uncompressed.
  relume-cli bench [INPUT] -o DIR [--quick] [--size N --theta T --phi P] [--threads N]
      [--only SECTION,...]
      The method's experiments, peers at matched PSNR and performance goals on the sample
      scene (or INPUT): DIR/report.md, DIR/*.csv, DIR/*.png, DIR/bench.json.
      --only large (not in the default run): a 4096^2 sample under 8 lights (1024^2 with
      --quick; --large-size N) encoded tiled under --memory 2G (256M under 2048^2), its peak RSS
      and wall time against
      decoding the images, and the time to the first relit frame and to a 1920x1080 viewport.
  relume-cli lights IMAGES... --sphere X,Y,R|auto -o OUT.lp [--min-confidence C] [--threads N]
      Light directions from a black glossy sphere in the frame (highlight RTI): each image's
      highlight on the circle (centre X,Y and radius R in pixels, x right, y down, the top-left
      pixel's centre at 0,0; auto finds the sphere and says where), mirrored about the
      sphere's normal for a camera looking straight down. IMAGES: files or a folder. Prints
      each direction and its confidence (0..1); images without a highlight (or under
      --min-confidence) are listed with the reason and left out of OUT.lp.
  relume-cli export BUNDLE --format openlime -o DIR [--model bilinear|hsh] [--planes N]
      [--refine R] [--resolution G] [--quality Q] [--tiles none|deepzoom] [--tile-size T]
      [--verify] [--json] [--threads N] [--no-deblock]
  relume-cli export BUNDLE --format ptm -o OUT.ptm [--json] [--threads N] [--no-deblock]
      For the RTI viewers: a global model fitted to the bundle's relighting at the captured
      lights. openlime: DIR/info.json + plane_J.jpg as OpenLIME and Relight's web viewer load
      them; --model bilinear (default): a PCA of the whole image, N components (default 18, a
      multiple of 3), colorspace mrgb, basis on a G x G bilinear light grid (default: chosen,
      8..32), plus R refinement planes (default 3) that carry the JPEG error of the strongest
      components; --model hsh: hemispherical harmonics, colorspace rgb, 27 planes. JPEG
      quality Q (default 0: the lowest of 95, 98, 100 within 1 dB of the fit). --tiles
      deepzoom adds plane_J.dzi + plane_J_files/ pyramids (--tile-size, default 254). ptm:
      PTM 1.2 PTM_FORMAT_LRGB for RTIViewer; a tiled bundle exports as ptm only, written tile
      by tile (the image's relighting is never held whole). Prints the PSNR of the fitted
      model and of the files as written (evaluated by the format's arithmetic).
  relume-cli --version | --help

Options: given as --k 5 or --k=5, each once (--light repeats); -o is --output; a flag takes
an explicit boolean too (--json=0 or =false is off); an unknown option is an error.
Exit status: 0 success, 1 bad input or failure, 2 usage error.
)",
                 RELUME_VERSION);
}

int cmdSample(const std::vector<std::string>& argv) {
    Args a(argv, {"--sphere"}, {"--size", "--theta", "--phi", "--width", "--height", "--backdrop"});
    SampleSceneOptions o;
    int size = 512;
    if (!a.ok() || !a.getInt("--size", size, 1, 8192) ||
        !a.getInt("--theta", o.thetaCount, 1, 1000) || !a.getInt("--phi", o.phiCount, 1, 1000))
        return usage("sample", a.error());
    o.width = o.height = size;
    if (!a.getInt("--width", o.width, 1, 8192) || !a.getInt("--height", o.height, 1, 8192))
        return usage("sample", a.error());
    if (a.has("--backdrop") && !parseBackdrop(a.get("--backdrop"), o.backdrop))
        return usage("sample", "--backdrop must be lit or dark");
    o.sphere = a.has("--sphere");
    if (a.positional().size() != 1)
        return usage("sample", "expected one OUT_DIR");
    const auto t0 = std::chrono::steady_clock::now();
    Status s = writeSampleDataSet(a.positional()[0], o, terminalProgress());
    if (!s)
        return failure("sample", s);
    std::printf("wrote %d images of %dx%d and %s in %.2f s\n", o.thetaCount * o.phiCount, o.width,
                o.height, (fs::path(a.positional()[0]) / "lights.lp").c_str(), seconds(t0));
    if (o.sphere) {
        const SampleSphereCircle c = sampleSphereCircle(o.width, o.height);
        std::printf("reference sphere at %.2f,%.2f radius %.2f pixels (x right, y down)\n", c.cx,
                    c.cy, c.radius);
    }
    return 0;
}

int cmdEncode(const std::vector<std::string>& argv) {
    Args a(argv, {"--json", "--no-eval", "--no-sample-blocks", "--no-light-transform"},
           {"-o",      "--output",      "--k",           "--rb",       "--ra",      "--rmean",
            "--block", "--color",       "--solver",      "--transfer", "--threads", "--rank",
            "--split", "--target-psnr", "--target-size", "--profile",  "--quality", "--domain",
            "--tile",  "--memory",      "--overview"});
    EncodeSettings s;
    s.sampleBlocks = !a.has("--no-sample-blocks");
    s.lightTransform = !a.has("--no-light-transform");
    if (a.ok() && a.has("--profile")) {
        if (!parseProfile(a.get("--profile"), s.profile))
            return usage("encode", "--profile must be rd or paper");
        if (s.profile == Profile::Paper) { // the method as published: k 9 fixed, the rates given
            s.rank = RankMode::Fixed;
            s.k = 9;
        }
    }
    if (a.ok() && a.has("--domain")) {
        CodedDomain d;
        if (!parseCodedDomain(a.get("--domain").c_str(), d))
            return usage("encode", "--domain must be stored, linear or log");
        s.domain = d;
    }
    if (!a.ok() || !a.getInt("--k", s.k, 0, 255) || !a.getDouble("--rb", s.rates.eigen, 0, 16) ||
        !a.getDouble("--ra", s.rates.coeff, 0, 16) ||
        !a.getDouble("--rmean", s.rates.mean, 0, 16) ||
        !a.getIntChoice("--block", s.block, {8, 16, 32}, "auto", 0) ||
        !a.getInt("--threads", s.threads, 0, 256) || !a.getDouble("--quality", s.quality, 0, 100))
        return usage("encode", a.error());
    if (a.positional().size() != 1)
        return usage("encode", "expected one INPUT (.lp file or folder)");
    const std::string out = a.get("-o", a.get("--output"));
    if (out.empty())
        return usage("encode", "missing -o OUT.relume");
    if (a.has("--color")) {
        const std::string c = a.get("--color");
        if (c == "mixed")
            s.color = ColorMode::Mixed;
        else if (c == "separated")
            s.color = ColorMode::Separated;
        else
            return usage("encode", "--color must be mixed or separated");
    }
    if (a.has("--rank") && !parseRankMode(a.get("--rank"), s.rank))
        return usage("encode", "--rank must be adaptive or fixed");
    if (a.has("--split")) {
        RateSplit split;
        if (!parseRateSplit(a.get("--split"), split))
            return usage("encode", "--split must be balanced or manual");
        s.split = split;
    }
    if (a.has("--solver") && !parsePcaSolver(a.get("--solver"), s.pca.solver))
        return usage("encode", "--solver must be randomized, gram or exact");
    s.evaluate = !a.has("--no-eval");
    s.packedModel = !s.evaluate; // the report reads no planes: the tiles a viewer loads
    std::optional<RateTarget> target;
    if (a.has("--target-psnr") && a.has("--target-size"))
        return usage("encode", "give --target-psnr or --target-size, not both");
    if (a.has("--target-psnr")) {
        target = RateTarget{RateTarget::Kind::Psnr, 0};
        if (!a.getDouble("--target-psnr", target->value, 1, 98))
            return usage("encode", a.error());
    }
    if (a.has("--target-size")) {
        target = RateTarget{RateTarget::Kind::Size, 0};
        if (!parseBytes(a.get("--target-size"), target->value))
            return usage("encode", "--target-size must be a byte count (suffix K or M allowed)");
    }

    { // A tiled bundle (app/cli/cmd_tiled.cpp) when --tile asks or the input is large.
        LoadOptions lo;
        lo.threads = s.threads;
        if (a.has("--transfer") && !parseTransfer(a.get("--transfer"), lo.transfer))
            return usage("encode", "--transfer must be auto, srgb or linear");
        const int code =
            encodeTiledIfAsked(a.positional()[0], out, s, lo, a.get("--tile"), a.get("--memory"),
                               a.get("--overview"), a.has("--json"), bool(target));
        if (code >= 0)
            return code;
    }
    double readSeconds = 0;
    auto data = loadInput(a.positional()[0], a, readSeconds);
    if (!data)
        return data.status().code() == ErrorCode::InvalidArgument
                   ? usage("encode", data.status().message())
                   : failure("encode", data.status());
    EncoderSession session(*data);
    std::string rateNote;
    Result<EncodeResult> result = Status::error(ErrorCode::Internal, "not encoded");
    if (target) {
        auto rc = encodeToTarget(session, s, *target, terminalProgress());
        if (!rc)
            return failure("encode", rc.status());
        for (const std::string& w : rc->warnings)
            std::fprintf(stderr, "relume-cli: warning: %s\n", w.c_str());
        char what[64];
        if (target->kind == RateTarget::Kind::Psnr)
            std::snprintf(what, sizeof what, "to %.2f dB", target->value);
        else
            std::snprintf(what, sizeof what, "under %.0f bytes", target->value);
        char buf[512];
        if (rc->settings.profile == Profile::Rd)
            std::snprintf(
                buf, sizeof buf,
                "rate control %s: %zu trial encodes, chose quality %.2f (k up to %d)%s%s\n", what,
                rc->trials.size(), rc->settings.quality, rc->settings.k,
                rc->reached ? "" : "; not reached: ", rc->note.c_str());
        else
            std::snprintf(
                buf, sizeof buf,
                "rate control %s: %zu trial encodes, chose R_B %.2f, R_A %.2f, mean %.2f%s%s\n",
                what, rc->trials.size(), rc->settings.rates.eigen, rc->settings.rates.coeff,
                rc->settings.rates.mean, rc->reached ? "" : "; not reached: ", rc->note.c_str());
        rateNote = buf;
        s = rc->settings;
        result = std::move(rc->result);
    } else {
        result = session.encode(s, terminalProgress());
    }
    if (!result)
        return failure("encode", result.status());
    const auto t0 = std::chrono::steady_clock::now();
    Status w = writeFileAtomic(out, result->bundle);
    if (!w)
        return failure("encode", w);
    EncodeStats& st = result->stats;
    st.phases.insert(st.phases.begin(), {"read", readSeconds});
    st.phases.push_back({"write", seconds(t0)});
    Report r{&*data, &result->model, &st, nullptr, out, s};
    if (a.has("--json")) {
        std::fputs(reportJson(r).c_str(), stdout);
    } else {
        std::fputs(rateNote.c_str(), stdout);
        std::fputs(reportText(r).c_str(), stdout);
    }
    return 0;
}

int cmdDecode(const std::vector<std::string>& argv) {
    Args a(argv, {"--no-deblock"}, {"-o", "--output", "--threads", "--region"});
    int threads = 0;
    if (!a.ok() || !a.getInt("--threads", threads, 0, 256))
        return usage("decode", a.error());
    if (a.positional().size() != 1)
        return usage("decode", "expected one BUNDLE");
    const std::string outDir = a.get("-o", a.get("--output"));
    if (outDir.empty())
        return usage("decode", "missing -o OUT_DIR");
    const auto t0 = std::chrono::steady_clock::now();
    auto region = loadRegion(a.positional()[0], a.get("--region"), threads); // cmd_tiled.cpp
    if (!region)
        return region.status().code() == ErrorCode::InvalidArgument
                   ? usage("decode", region.status().message())
                   : failure("decode", region.status());
    Model* model = &region->model;
    model->deblock = !a.has("--no-deblock");
    const double loadSeconds = seconds(t0);
    std::error_code ec;
    fs::create_directories(outDir, ec);
    if (ec)
        return failure("decode", Status::error(ErrorCode::IoError,
                                               outDir + ": cannot create folder: " + ec.message()));
    const Model& m = *model;
    std::vector<std::string> files;
    for (int i = 0; i < m.count; ++i) {
        const std::string name = safeName(m.names[size_t(i)]);
        const fs::path path = fs::path(outDir) / name;
        fs::create_directories(path.parent_path(), ec);
        const ImageF img = cropToRegion(*region, m.reconstruct(i));
        Status s;
        if (m.sourceFormat == SampleFormat::UInt8) {
            s = writeImage8(path.string(), img, m.transfer);
        } else {
            RawImage raw;
            raw.info = {img.width, img.height, 3, m.sourceFormat};
            if (m.sourceFormat == SampleFormat::UInt16) {
                raw.u16.resize(img.data.size());
                for (size_t j = 0; j < img.data.size(); ++j) {
                    float v = std::clamp(img.data[j], 0.0f, 1.0f);
                    if (m.transfer == Transfer::SRGB)
                        v = linearToSrgb(v);
                    raw.u16[j] = uint16_t(std::lround(v * 65535.0f));
                }
            } else {
                raw.f32 = img.data;
            }
            s = writeImage(path.string(), raw);
        }
        if (!s)
            return failure("decode", s);
        files.push_back(name);
    }
    Status s = writeLightFile((fs::path(outDir) / "lights.lp").string(), files, m.directions);
    if (!s)
        return failure("decode", s);
    const std::string note = regionNote(*region);
    std::printf("decoded %d images of %dx%d into %s (bundle load %.3f s, total %.2f s)%s%s\n",
                m.count, region->cropped ? region->cropW : m.layout.width,
                region->cropped ? region->cropH : m.layout.height, outDir.c_str(), loadSeconds,
                seconds(t0), note.empty() ? "" : "; ", note.c_str());
    return 0;
}

// cmdRelight: app/cli/cmd_relight.cpp.

int cmdInfo(const std::vector<std::string>& argv) {
    Args a(argv, {"--json"}, {});
    if (!a.ok())
        return usage("info", a.error());
    if (a.positional().size() != 1)
        return usage("info", "expected one BUNDLE");
    const std::string path = a.positional()[0];
    if (const int code = infoTiled(path, a.has("--json")); code >= 0) // cmd_tiled.cpp
        return code;
    auto bytes = readFile(path);
    if (!bytes)
        return failure("info", bytes.status());
    auto info = readBundleInfo(*bytes);
    if (!info)
        return failure("info",
                       Status::error(info.status().code(), path + ": " + info.status().message()));
    std::fputs((a.has("--json") ? infoJson(*info, path) : infoText(*info, path)).c_str(), stdout);
    return 0;
}

int cmdEval(const std::vector<std::string>& argv) {
    for (const std::string& arg : argv)
        if (arg == "--holdout" || arg.rfind("--holdout=", 0) == 0)
            return cmdEvalHoldout(argv);
    Args a(argv, {"--json", "--no-deblock"}, {"--transfer", "--threads"});
    int threads = 0;
    if (!a.ok() || !a.getInt("--threads", threads, 0, 256))
        return usage("eval", a.error());
    if (a.positional().size() != 2)
        return usage("eval", "expected INPUT and BUNDLE");
    double readSeconds = 0;
    auto data = loadInput(a.positional()[0], a, readSeconds);
    if (!data)
        return data.status().code() == ErrorCode::InvalidArgument
                   ? usage("eval", data.status().message())
                   : failure("eval", data.status());
    const auto t0 = std::chrono::steady_clock::now();
    const std::string bundlePath = a.positional()[1];
    auto bytes = readFile(bundlePath);
    if (!bytes)
        return failure("eval", bytes.status());
    BundleInfo tiled;
    const bool isTiled = tiledBundleInfo(bundlePath, tiled); // cmd_tiled.cpp
    auto model = isTiled ? Result<Model>(Status::error(ErrorCode::Internal, "unread"))
                         : decodeBundle(*bytes, threads);
    if (isTiled) { // every tile, joined
        auto region = loadRegion(bundlePath, "", threads);
        if (!region)
            return failure("eval", region.status());
        model = std::move(region->model);
    }
    if (!model)
        return failure("eval", Status::error(model.status().code(),
                                             bundlePath + ": " + model.status().message()));
    model->deblock = !a.has("--no-deblock");
    const double loadSeconds = seconds(t0);
    const auto t1 = std::chrono::steady_clock::now();
    auto metrics = evaluateModel(*data, *model, threads);
    if (!metrics)
        return failure("eval", metrics.status());
    EncodeStats st;
    st.inputBytes = uint64_t(data->count()) * data->stack.width * data->stack.height * 3;
    st.bundleBytes = bytes->size();
    st.ratio = double(st.inputBytes) / double(st.bundleBytes);
    st.metrics = *metrics;
    st.evaluated = true;
    st.phases = {{"read", readSeconds}, {"decode", loadSeconds}, {"evaluate", seconds(t1)}};
    auto info = isTiled ? Result<BundleInfo>(tiled) : readBundleInfo(*bytes);
    EncodeSettings s;
    if (info) {
        s.k = info->header.k;
        s.rank = RankMode(info->settings.rankMode);
        s.block = info->header.layout.block;
        s.color = info->header.color;
        s.rates = info->settings.rates;
        s.pca.solver = PcaSolver(info->settings.solver);
    }
    Report r{&*data, &*model, &st, info ? &*info : nullptr, bundlePath, s};
    std::fputs((a.has("--json") ? reportJson(r) : reportText(r)).c_str(), stdout);
    return 0;
}

ProgressFn terminalProgress() {
    if (!isatty(fileno(stderr)))
        return {};
    return [](std::string_view stage, double f) {
        std::fprintf(stderr, "\r%-12.*s %5.1f%%", int(stage.size()), stage.data(), f * 100.0);
        if (f >= 1.0)
            std::fprintf(stderr, "\r%30s\r", "");
        std::fflush(stderr);
        return true;
    };
}

} // namespace relume::cli
