// The encoder: data set -> bundle, with stats of every part and phase.
#pragma once

#include "relume/bundle.h"
#include "relume/dataset.h"
#include "relume/metrics.h"
#include "relume/model.h"
#include "relume/pca.h"
#include "relume/progress.h"
#include "relume/status.h"
#include "relume/stream_rates.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace relume {

// Fixed: k components in every block. Adaptive: k is the cap; each block gets the rank that
// minimises distortion + lambda * bits over the whole image (0 allowed: the block is its mean).
enum class RankMode : uint8_t { Fixed = 0, Adaptive = 1 };
const char* rankModeName(RankMode m);
bool parseRankMode(const std::string& name, RankMode& out);

// How the rates are shared between the mean image, the eigenimages and the coefficients.
// Manual: exactly the rates given (the method as published). Balanced: the rates given set the
// budget (the bits they spend at full rank); the encoder probes each stream at two rates and
// moves bits between the three until each removes the same error per bit.
enum class RateSplit : uint8_t { Manual = 0, Balanced = 1 };
const char* rateSplitName(RateSplit s);
bool parseRateSplit(const std::string& name, RateSplit& out);

// Profile Rd (the default): one quality knob sets every quantiser step (entropy-coded uniform
// dead-zone quantisers, each step weighted by how much that value's error shows in the images),
// in the coded domain of the source (Stored for 8/16-bit, Log for float). Profile Paper: the
// method exactly as published (Lloyd-Max, Eq. 9 allocation, R_B/R_A/mean rates, 2:1:1, fixed k,
// linear radiance).
enum class Profile : uint8_t { Rd = 0, Paper = 1 };
const char* profileName(Profile p);
bool parseProfile(const std::string& name, Profile& out);

struct EncodeSettings {
    Profile profile = Profile::Rd;
    // Rd profile: the nominal PSNR (dB, on [0, 1] values of the coded domain) the quantisers aim
    // at: the base step is sqrt(12) * 10^(-quality / 20). Higher is better and larger.
    double quality = 38.0;
    // Unset: defaultDomain(source format) under Rd, Linear under Paper.
    std::optional<CodedDomain> domain;
    // Components per block (per channel when Separated); the cap when the rank is adaptive.
    // Profile Paper uses k as given (the method's suggestion is 9); under Rd it is a cap, at most
    // the number of samples - 1.
    int k = 32;
    RankMode rank = RankMode::Adaptive;
    // Rd with an adaptive rank, up to 255 samples and at most 2k: a block may keep its samples
    // themselves instead of its PCA where that costs less at the same slope (the MODE chunk).
    bool sampleBlocks = true;
    // Rd with at most 400 samples: the coefficients are coded in one basis of principal modes
    // over the lights, shared by every block (the LBAS chunk, META method 3), where that costs
    // fewer bits than predicting them along the light path.
    bool lightTransform = true;
    // Unset: balanced with an adaptive rank, manual with a fixed one (the method as published).
    std::optional<RateSplit> split;
    // R_B (rates.eigen, --rb), R_A (rates.coeff, --ra) and the mean rate (rates.mean, --rmean):
    // what profile Paper codes, or the budget a balanced split shares out (stream_rates.h).
    StreamRates rates;
    // 8, 16 or 32; 0 (auto): under Rd, the one that codes a sample of the image at the lowest
    // cost D + lambda R at this quality (chooseBlockSize); 16 under Paper and in tiled bundles
    // (whose bands are coded before the whole image is seen).
    int block = 0;
    ColorMode color = ColorMode::Mixed;
    PcaOptions pca;
    int threads = 0;      // 0: all cores
    bool evaluate = true; // compute PSNR figures against the input (one decode pass)
    // Rd: EncodeResult::model holds the packed tiles each block keeps (ModelPlanes::Packed, as
    // a viewer loads it), not full planes: enough to relight and to write the bundle, in less
    // memory and time. For a caller that needs no planes (relume-cli encode --no-eval).
    bool packedModel = false;
};

Status validateSettings(const EncodeSettings& s);
// What an encode of `samples` images runs with: under Rd k is capped at samples - 1 and the
// randomized solver gives way to the Gram solver (exact, and cheaper) up to kGramSamples lights.
constexpr int kGramSamples = 128;
EncodeSettings resolveSettings(const EncodeSettings& s, int samples);
// The split a rank mode brings when none is asked for: balanced with adaptive, manual with fixed.
RateSplit usualSplit(RankMode rank);
RateSplit effectiveSplit(const EncodeSettings& s); // s.split, else usualSplit(s.rank)
// s.domain, else the profile's: defaultDomain(source) under Rd, Linear under Paper.
CodedDomain effectiveDomain(const EncodeSettings& s, SampleFormat source);

struct PhaseTime {
    std::string name;
    double seconds = 0;
};

// Per block position (tile), what the inspector shows.
struct TileStats {
    std::vector<float> singular; // leading singular values found, descending
    double energy = 0;           // ||M_b||_F^2 (mean removed)
    double discarded = 0;        // energy not captured by the kept components
    double bytes = 0;            // estimated bytes spent on this tile (eigenimages + coefficients)
    int rank = 0;                // components kept (summed over channels when separated)
};

// What EncodeSettings::block = 0 chose, and from what.
struct BlockChoice {
    int block = 16;
    bool trial = false; // chosen by the trial (else given, or the fixed default)
    int regions = 0;    // 64 x 64 regions of the image the trial coded
    // The trial's D + lambda R (squared error in [0, 1] units); cost8 0 where 8 was not tried.
    double cost8 = 0, cost16 = 0, cost32 = 0;
    double seconds = 0;
};

// The block size an encode with these settings codes: settings.block when given; under Rd with
// block 0, a trial: the regions blockTrialRegions picks, as one mosaic, coded at 16 and at 32
// with the settings (quality, k, rank mode) and measured on the 8-bit view, and at 8 where 16
// wins; the lowest D + lambda R wins (lambda the rd slope of the quality), 8 only where it is at
// least 3% below 16. 16 where the image has no 64 x 64 region.
Result<BlockChoice> chooseBlockSize(const DataSet& data, const EncodeSettings& settings,
                                    const ProgressFn& progress = {});
// The block where no trial runs (tiled bundles, profile paper, a stage run alone): the settings'
// block, 16 for auto.
inline int fixedBlock(const EncodeSettings& s) {
    return s.block != 0 ? s.block : 16;
}
// The trial's 64 x 64 regions (x, y in region units) of a width x height image: about one in 16,
// at least 4 (or all) and at most 64, on evenly spaced rows at golden-ratio columns.
std::vector<std::pair<int, int>> blockTrialRegions(int width, int height);

struct EncodeStats {
    uint64_t inputBytes = 0; // m * W * H * 3 at 8 bits
    uint64_t bundleBytes = 0;
    double ratio = 0;
    uint64_t metaBytes = 0, meanBytes = 0, eigenBytes = 0, coeffBytes = 0;

    double pcaMse = 0;        // of the unquantised rank-k model, linear [0,1] units, per value
    double eigenPlaneMse = 0; // quantisation error of the eigenimage planes (per pixel)
    double meanPlaneMse = 0;
    double coeffMse = 0;
    std::vector<double> eigenPlaneRates; // per coded plane: comp*3 + channel
    std::vector<TileStats> tiles;

    // The rates coded (after a balanced split; the settings' rates under a manual one; 0 under
    // profile Rd).
    StreamRates rates{0, 0, 0};
    RateSplit split = RateSplit::Manual;
    double meanRank = 0;    // components kept per block, averaged (per PCA group)
    int codingPasses = 0;   // coding passes run (adaptive rank measures costs in a first pass)
    bool pcaReused = false; // the session reused the previous call's PCA

    bool evaluated = false;
    StackMetrics metrics; // when evaluated
    std::vector<PhaseTime> phases;
    double totalSeconds = 0;
    BlockChoice block; // the block size coded, and how it was chosen
};

struct EncodeResult {
    std::vector<uint8_t> bundle;
    EncodeStats stats;
    Model model; // decoded from `bundle`: exactly what a reader of the file gets
};

// One data set, many encodes: the PCA of a call is kept and reused by the next call when the
// block size, colour mode, k and solver are unchanged (rates and rank mode may change), which
// is what a rate slider or a rate-control search needs. The data set must outlive the session.
class EncoderSession {
public:
    explicit EncoderSession(const DataSet& data);
    ~EncoderSession();
    EncoderSession(const EncoderSession&) = delete;
    EncoderSession& operator=(const EncoderSession&) = delete;

    Result<EncodeResult> encode(const EncodeSettings& settings, const ProgressFn& progress = {});
    const DataSet& data() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

Result<EncodeResult> encodeDataSet(const DataSet& data, const EncodeSettings& settings,
                                   const ProgressFn& progress = {});

} // namespace relume
