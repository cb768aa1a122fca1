// The codecs a user would use instead of Relume, measured on the same data set and with the
// same error measure (8-bit PSNR over the stack): JPEG per image, H.264 / H.265 video through
// ffmpeg, per-pixel fits of spherical or hemispherical harmonics and PTM (biquadratic)
// quantised with Relume's coefficient coder, and the ratio of each at a matched PSNR.
#pragma once

#include "relume/dataset.h"
#include "relume/light_basis.h"
#include "relume/status.h"

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace relume {

// One setting of one codec: its size and error.
struct PeerPoint {
    std::string peer;    // "JPEG", "H.264", "PTM", ...
    std::string setting; // "q 75", "crf 23", "order 3, 4.0 bits", ...
    double quality = 0;  // the swept parameter
    uint64_t bytes = 0;
    double ratio = 0; // 8-bit input bytes / bytes
    double psnr = 0;
    double seconds = 0; // encode + decode
};

// --- matching at equal PSNR -------------------------------------------------------------------
// The points no other point beats (higher ratio at a higher or equal PSNR), by ascending PSNR.
std::vector<PeerPoint> paretoFront(std::vector<PeerPoint> points);

struct MatchedRatio {
    bool found = false;     // target inside the front's PSNR range (never extrapolated)
    double ratio = 0;       // interpolated: log(ratio) linear in PSNR between the two neighbours
    PeerPoint below, above; // the bracketing points (PSNR <= target <= PSNR)
    double minPsnr = 0, maxPsnr = 0; // the front's range
    std::string note;                // why not found ("best 31.2 dB < 36.0 dB", ...)
};
MatchedRatio ratioAtPsnr(const std::vector<PeerPoint>& points, double psnr);

// --- per-pixel basis fits ---------------------------------------------------------------------
// BasisKind, basisName, basisTerms, evaluateBasis: relume/light_basis.h (core).

// Least-squares fit per pixel and YCrCb channel (linear radiance), one projection matrix for
// all pixels. coeff[(channel * terms + term) * pixels + pixel] (pixels = width * height).
struct BasisFit {
    BasisKind kind = BasisKind::Ptm;
    int order = 0;
    int terms = 0;
    int width = 0, height = 0;
    std::vector<float> coeff;
    std::vector<double> basis; // [sample * terms + term]
};
Result<BasisFit> fitBasis(const DataSet& data, BasisKind kind, int order, int threads = 0);
// Quantises the fit with Relume's coefficient coder (one source per channel and term, bit
// allocation, uniform quantiser, arithmetic coding) at `rate` bits per coefficient
// (rate < 0: unquantised float, 4 bytes each), rebuilds every image and measures the error.
Result<PeerPoint> codeBasisFit(const DataSet& data, const BasisFit& fit, double rate,
                               int threads = 0);

// --- JPEG per image ---------------------------------------------------------------------------
// Every image as a JPEG of the given quality (OpenImageIO / libjpeg, its default chroma
// subsampling), written into workDir, read back, measured.
Result<PeerPoint> jpegPeer(const DataSet& data, int quality, const std::string& workDir,
                           int threads = 0);

// --- video through ffmpeg ---------------------------------------------------------------------
struct FfmpegInfo {
    bool found = false;
    bool x264 = false, x265 = false;
    std::string path;    // the ffmpeg executable
    std::string version; // first line of `ffmpeg -version`
};
// Looks for ffmpeg on PATH and its libx264 / libx265 encoders.
FfmpegInfo probeFfmpeg();
// Frames θ-major then φ (grid samples; scattered sets sorted by θ then φ).
std::vector<int> videoFrameOrder(const DataSet& data);
// How a video peer codes the stack.
struct VideoOptions {
    std::string encoder = "libx265"; // "libx264" or "libx265"
    std::string preset = "medium";
    // The coded picture format: "yuv444p" (YCbCr 4:4:4, BT.601 through swscale) or "gbrp"
    // (planar RGB 4:4:4: the 8-bit RGB frames go in unchanged; libx265 only).
    std::string pixFmt = "yuv444p";
    std::string tune;       // encoder tune ("psnr": no psycho-visual tuning); empty: none
    std::vector<int> order; // frame order (a permutation of the images); empty: videoFrameOrder
};
// The stack as video at the given CRF: the raw bitstream's size, decoded back through ffmpeg to
// 8-bit RGB and measured against the stack (peak 255, all images and RGB channels).
Result<PeerPoint> videoPeer(const DataSet& data, const FfmpegInfo& ffmpeg,
                            const VideoOptions& options, int crf, const std::string& workDir,
                            int threads = 0);
// encoder: "libx264" or "libx265"; yuv444p, preset medium, theta-major frames.
Result<PeerPoint> videoPeer(const DataSet& data, const FfmpegInfo& ffmpeg,
                            const std::string& encoder, int crf, const std::string& workDir,
                            int threads = 0);

} // namespace relume
