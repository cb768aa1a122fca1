// Publishing a bundle for the RTI web viewers (OpenLIME, Relight's relight-viewer) and for
// RTIViewer (legacy .ptm).
//
// A bundle's block-wise PCA is not a model those viewers know, so a global one is fitted to the
// bundle's own relighting at the captured lights (8-bit sRGB-encoded, the values `decode`
// writes), and written in the viewers' layout:
//
// - OpenLIME / Relight directory: info.json plus plane_J.jpg, three coefficient planes per JPEG
//   (R, G, B channels; 4:4:4). Two models:
//   * "bilinear" + colorspace "mrgb" (the default): a PCA of the whole image over all lights and
//     colours (one coefficient per pixel and plane; the basis holds, per plane, an RGB value for
//     each node of a resolution x resolution grid over the octahedral map of the hemisphere that
//     both viewers interpolate bilinearly). The basis is fitted so that the viewers' bilinear
//     interpolation reproduces it at the captured lights (a least-squares fit with a
//     thin-plate smoothness term between them). info.json "basis": (nplanes + 1) x res^2 x 3
//     integers; plane 0, the mean, as value x 255; plane p > 0 as 127 + range[p-1] x value.
//   * "hsh" + colorspace "rgb": 9 hemispherical harmonics per colour channel (27 planes), the
//     usual RTI fallback, fitted per pixel by least squares.
//   Each plane t (0..255 in the JPEG) dequantises as (t / 255 - bias[p]) * scale[p].
//   --tiles deepzoom: each plane also as plane_J.dzi + plane_J_files/L/C_R.jpg (Deep Zoom, root
//   tile larger than 1 px, the layout OpenLIME's "deepzoom" reads).
// - .ptm: PTM 1.2, PTM_FORMAT_LRGB: six luminance polynomial coefficients per pixel
//   (Lu^2, Lv^2, Lu Lv, Lu, Lv, 1; a = (raw - bias) x scale, luminance in 0..255 units) then one
//   RGB triple per pixel; rows bottom to top. Pixel = clamp(L / 255 x RGB).
#pragma once

#include "relume/model.h"
#include "relume/progress.h"
#include "relume/status.h"

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace relume {

// The bundle's relighting at each captured light, 8-bit sRGB-encoded (what the web viewers show).
struct WebReference {
    int width = 0;
    int height = 0;
    int count = 0;
    std::vector<Eigen::Vector3d> directions; // unit, x right, y up, z toward the camera
    std::vector<uint8_t> rgb;                // [((light * height + y) * width + x) * 3 + c]
    size_t pixels() const { return size_t(width) * height; }
};
WebReference webReference(const Model& model, int threads = 0);

enum class WebModel : uint8_t { Bilinear = 0, Hsh = 1 };

struct WebExportOptions {
    WebModel model = WebModel::Bilinear;
    int planes = 18; // bilinear: PCA components, a multiple of 3 (capped by 3 x lights)
    // bilinear: refinement planes (0, 3, 6 ...), which repeat the strongest components and hold
    // the coding error of their planes (measured on the JPEGs read back); info.json's nplanes
    // is planes + refine.
    int refine = 3;
    int resolution = 0; // bilinear: grid side, 0 = chosen in 8..32 (fits the lights without
                        // overshooting their values)
    // JPEG quality of the planes; 0: the lowest of 95, 98 and 100 that keeps the files within
    // 1 dB of the fitted model's PSNR.
    int quality = 0;
    bool deepZoom = false;
    int tileSize = 254;
    int overlap = 1;
    int threads = 0;
};

struct WebExportReport {
    std::string type;       // "bilinear" or "hsh" (info.json "type")
    std::string colorspace; // "mrgb" or "rgb"
    int planes = 0;
    int resolution = 0; // bilinear grid side (0 for hsh)
    int quality = 0;    // JPEG quality used
    int width = 0, height = 0, lights = 0;
    // PSNR (dB, peak 255, all captured lights and RGB channels) against the bundle's relighting:
    double modelPsnr = 0;  // the fitted model before its values are quantised (float basis and
                           // coefficients)
    double exportPsnr = 0; // the files as written, evaluated by the format's arithmetic
    uint64_t bytes = 0;    // everything written
    std::vector<std::string> files; // relative to the directory
};

// Fits the model and writes DIR (created if missing; files written atomically). The written
// planes are read back and evaluated (exportPsnr).
Result<WebExportReport> exportOpenLime(const Model& model, const std::string& dir,
                                       const WebExportOptions& options);
Result<WebExportReport> exportOpenLime(const WebReference& reference, const std::string& dir,
                                       const WebExportOptions& options);

// Reads DIR/info.json and the JPEG planes and evaluates them at the reference's lights with the
// viewers' arithmetic (types bilinear/mrgb and hsh/rgb); PSNR against the reference.
Result<double> evaluateOpenLime(const std::string& dir, const WebReference& reference);

struct PtmReport {
    int width = 0, height = 0, lights = 0;
    double modelPsnr = 0;  // the fit before quantisation
    double exportPsnr = 0; // the file read back and evaluated
    uint64_t bytes = 0;
};
Result<PtmReport> exportPtm(const Model& model, const std::string& path, int threads = 0);
Result<PtmReport> exportPtm(const WebReference& reference, const std::string& path);
Result<double> evaluatePtm(const std::string& path, const WebReference& reference);
// The same PTM from a tiled bundle (format version 2), tile by tile, so that the image's
// relighting is never held whole: a first pass over the tiles fits every pixel and takes each
// coefficient's range (from every pixel, or an even sample of 2^21 of them on larger images), a
// second fits each tile again and writes its rows where they belong in the file (a temporary
// file, renamed when complete). Memory: one tile's relighting at the captured lights, and the
// range samples. Each tile is relit on its own (deblock: the filter within the tile, not across
// its seams). exportPsnr is measured as the tiles are written, with a reader's arithmetic (the
// header's printed scales). progress: stage "fit" then "write", fraction over both passes.
Result<PtmReport> exportPtmTiled(const std::string& bundlePath, const std::string& path,
                                 bool deblock = true, int threads = 0,
                                 const ProgressFn& progress = {});

} // namespace relume
