// The codec comparison of the benchmark: Relume's rate-distortion curves (the Rd profile swept
// over `quality`, the published method swept over its rates) against x265 (4:4:4 RGB through
// ffmpeg, CRF swept, frames along a path over the light directions), with the figures that
// compare two curves: the Bjontegaard delta rate and the ratio at a matched PSNR.
#pragma once

#include "relume/bench_peers.h"
#include "relume/dataset.h"
#include "relume/encoder.h"
#include "relume/progress.h"
#include "relume/status.h"

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace relume {

// --- curve math -------------------------------------------------------------------------------
// One point of a rate-distortion curve: its PSNR (dB) and its size (bytes, > 0).
struct RdSample {
    double psnr = 0;
    double bytes = 0;
};
std::vector<RdSample> rdSamples(const std::vector<PeerPoint>& points);

// The points no other point beats (fewer or equal bytes at a higher or equal PSNR), by
// ascending PSNR: PSNR strictly rises and bytes strictly rise along it. Non-finite PSNR and
// sizes <= 0 are dropped.
std::vector<RdSample> rdFront(std::vector<RdSample> points);

// How log(bytes) is interpolated as a function of PSNR between the measured points.
//  Pchip:  piecewise cubic Hermite with Fritsch-Carlson slopes (monotone, passes through every
//          point; what the JVET common test conditions use for BD-rate).
//  Cubic:  one least-squares cubic polynomial over all points (Bjontegaard's VCEG-M33 original;
//          degree points-1 when there are fewer than 4).
//  Linear: piecewise linear.
enum class RdInterp { Pchip = 0, Cubic = 1, Linear = 2 };
const char* rdInterpName(RdInterp m);

// log(bytes) of the curve (its front) at `psnr`, interpolated; false outside the front's PSNR
// range (never extrapolated) or with no points.
bool logBytesAt(const std::vector<RdSample>& curve, double psnr, RdInterp method, double& out);

// Bjontegaard delta rate of `test` against `reference`: the mean of log(bytes_test) -
// log(bytes_ref) over the PSNR range both fronts cover, as a fraction (exp(mean) - 1: -0.25 is
// 25% fewer bytes at equal PSNR). ok = false (and a note) when a front has fewer than 2 points
// or the ranges do not overlap.
struct BdRate {
    bool ok = false;
    double rate = 0;               // fraction; multiply by 100 for %
    double psnrLo = 0, psnrHi = 0; // the overlap integrated over
    std::string note;
};
BdRate bdRate(const std::vector<RdSample>& reference, const std::vector<RdSample>& test,
              RdInterp method = RdInterp::Pchip);

// The ratio of `test` at the PSNR of its point `at` over the reference curve's, the reference
// interpolated in log(bytes) against PSNR (`method`): bytes_ref(psnr) / bytes_at. found = false
// (and a note) when the reference does not reach that PSNR.
struct MatchedGain {
    bool found = false;
    double psnr = 0;
    double referenceBytes = 0; // interpolated at psnr
    double gain = 0;           // referenceBytes / at.bytes: above 1, test is smaller
    std::string note;
};
MatchedGain gainAtPsnr(const std::vector<RdSample>& reference, const RdSample& at,
                       RdInterp method = RdInterp::Pchip);

// --- frame orders -----------------------------------------------------------------------------
// A greedy nearest-neighbour path over light directions: starts at the direction nearest the
// zenith (+z), then always goes to the unvisited direction at the smallest angle from the
// current one (ties: the lower index). Directions need not be normalised.
std::vector<int> nearestNeighbourOrder(const std::vector<Eigen::Vector3d>& dirs);
// Sum of the angles (radians) between consecutive frames of an order: how smooth a video of the
// stack is in that order.
double pathAngle(const std::vector<Eigen::Vector3d>& dirs, const std::vector<int>& order);

// --- x265 -------------------------------------------------------------------------------------
struct X265Variant {
    std::string preset = "slow";  // x265 preset (slow, medium, ...)
    bool nearestNeighbour = true; // frame order: nearest-neighbour path, else theta-major
    // x265 tune: "psnr" turns off the psycho-visual tools (psy-rd, psy-rdoq, adaptive
    // quantisation) that spend bits on what the eye sees rather than on PSNR; empty: none.
    std::string tune;
    std::string name() const; // "x265 slow NN-order", "x265 slow tune-psnr theta-major"
};
// One CRF sweep of x265 in 4:4:4 RGB (ffmpeg -pix_fmt gbrp) in the variant's frame order,
// measured on the decoded 8-bit RGB frames against the stack (peak 255, all images and RGB
// channels). Points carry peer = variant.name() and quality = CRF. With a cacheDir, points
// measured before for the same stack (stackHash), ffmpeg version and variant are read from it
// and new ones appended: x265 never changes while Relume does.
Result<std::vector<PeerPoint>> sweepX265(const DataSet& data, const FfmpegInfo& ffmpeg,
                                         const X265Variant& variant, const std::vector<int>& crfs,
                                         const std::string& workDir, int threads = 0,
                                         const ProgressFn& progress = {},
                                         const std::string& cacheDir = {});
// FNV-1a of the stack's 8-bit images, size and light directions.
uint64_t stackHash(const DataSet& data);

// --- Relume -----------------------------------------------------------------------------------
struct RelumePoint {
    EncodeSettings settings;
    PeerPoint point;            // peer, setting, bytes, ratio, psnr, seconds (of the encode)
    double meanRank = 0;        // components kept per block
    StreamRates rates{0, 0, 0}; // the rates coded
    bool pcaReused = false;
};
// Every setting encoded in one EncoderSession (the PCA is reused while block size, colour mode,
// k and solver stay the same), PSNR of the decoded bundle over the stack.
Result<std::vector<RelumePoint>> sweepRelume(const DataSet& data,
                                             const std::vector<EncodeSettings>& settings,
                                             const std::string& curve,
                                             const ProgressFn& progress = {});
// The Rd profile at each quality (the rest from `base`, profile set to Rd).
std::vector<EncodeSettings> rdProfileSettings(const EncodeSettings& base,
                                              const std::vector<double>& qualities);
// The published method: profile Paper, fixed rank k (the method's 9), manual split, the rates
// 3 / 4 / 3 (R_B, R_A, mean) times each scale.
std::vector<EncodeSettings> paperProfileSettings(const EncodeSettings& base,
                                                 const std::vector<double>& scales, int k = 9);
// The settings of `base` with the three rates scaled (a budget sweep of the legacy default:
// adaptive rank, balanced split), for encoders whose Rd profile ignores `quality`.
std::vector<EncodeSettings> scaledRateSettings(const EncodeSettings& base,
                                               const std::vector<double>& scales);

// --- the capture's own files ------------------------------------------------------------------
// Total bytes of the image files a .lp names (0 when the data set has no .lp: the sample).
uint64_t sourceFileBytes(const DataSet& data);

} // namespace relume
