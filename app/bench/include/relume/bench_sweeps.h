// The method's experiments as sweeps over one data set, for `relume-cli bench` (Qt-free; the
// studio runs its own background sweeps through the encoder, not these; it only borrows the
// synthetic preview model below for `relume --bench-preview`):
// PSNR against k before quantisation, against the eigenimage rate R_B and the coefficient rate
// R_A with the other stage unquantised, the whole codec's rate-distortion grid, error against
// run time per PCA solver, and the decode and relighting times.
#pragma once

#include "relume/bundle.h"
#include "relume/dataset.h"
#include "relume/encoder.h"
#include "relume/model.h"
#include "relume/progress.h"
#include "relume/relight.h"
#include "relume/status.h"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace relume {

// The 8-bit view of reconstructions, exactly as evaluateModel measures it (toDisplay8 with the
// stack's transfer).
class DisplayQuantizer {
public:
    explicit DisplayQuantizer(Transfer transfer) : srgb_(transfer == Transfer::SRGB) {}
    uint8_t operator()(float linear) const;

private:
    bool srgb_;
};

// Sum of squared 8-bit differences of a linear RGB image against the stack's image i.
double displaySse(const DataSet& data, int image, const ImageF& linear, const DisplayQuantizer& q);

// PSNR (8-bit, as evaluateModel) of a model against the data set; same figure, faster.
struct StackError {
    double mse8 = 0;
    double psnr = 0;
};
Result<StackError> stackError(const DataSet& data, const Model& model, int threads = 0);

// The block PCA alone: mean, eigenimages and coefficients as the PCA gives them (no
// quantisation), in Model layout with the RGB planes built.
Result<Model> unquantizedModel(const DataSet& data, const EncodeSettings& settings,
                               const ProgressFn& progress = {});
// The first k components of every PCA of the model (k <= model.k; separated: k per channel).
Model truncateComponents(const Model& model, int k);

// --- 1. PSNR against k, before quantisation ---------------------------------------------------
struct ComponentRow {
    int k = 0;
    double psnr = 0;      // 8-bit display, over the stack
    double mse8 = 0;      // the same error as MSE (8-bit units)
    double mseLinear = 0; // PCA error per value in linear YCrCb ([0, 1] units)
};
// One PCA at kMax, then every k = 1..kMax by truncation, evaluated in one pass.
Result<std::vector<ComponentRow>> sweepComponents(const DataSet& data, ColorMode color, int kMax,
                                                  const PcaOptions& pca, int threads = 0,
                                                  const ProgressFn& progress = {});

// --- stages coded alone -----------------------------------------------------------------------
// One codec stage of an unquantised model, coded at a rate: the decoded values (same layout as
// the model's), the payloads as the bundle stores them, and the quantisation error.
struct CodedStage {
    std::vector<float> values;
    std::vector<std::vector<uint8_t>> payloads; // planes: one per plane; coefficients: one
    uint64_t bytes = 0;                         // sum of payload sizes
    double mse = 0;                             // per value, against the unquantised stage
};
Result<CodedStage> codeMeanStage(const Model& exact, double rate, int threads = 0);
Result<CodedStage> codeEigenStage(const Model& exact, double rate, int threads = 0);
Result<CodedStage> codeCoefficientStage(const Model& exact, double rate, int threads = 0);
// The unquantised model with the given stages replaced (nullptr keeps a stage exact).
Model withStages(const Model& exact, const CodedStage* mean, const CodedStage* eigen,
                 const CodedStage* coeff);

// --- 2. error against R_B and R_A, the other stage unquantised -------------------------------
struct StageRow {
    double rate = 0;
    uint64_t bytes = 0;   // of the stage coded alone
    double stageMse = 0;  // quantisation error of the stage (eigenimage plane pixels or coeffs)
    double stagePsnr = 0; // 10 log10(1 / stageMse): entries of A and B mostly lie in [-1, 1]
    double psnr = 0;      // of the whole stack (8-bit), mean and the other stage exact
};
Result<std::vector<StageRow>> sweepEigenRate(const DataSet& data, const Model& exact,
                                             const std::vector<double>& rates, int threads = 0);
Result<std::vector<StageRow>> sweepCoeffRate(const DataSet& data, const Model& exact,
                                             const std::vector<double>& rates, int threads = 0);

// --- 3. rate-distortion of the whole codec ----------------------------------------------------
struct RdRow {
    int k = 0;
    RankMode rank = RankMode::Fixed;
    StreamRates rates{0, 0, 0};
    double meanRank = 0; // components kept per block (adaptive rank: below k)
    uint64_t bytes = 0;  // bundle bytes: the encoder's own bundle for the setting
    double ratio = 0;    // 8-bit input bytes / bundle bytes
    double psnr = 0;
    double seconds = 0; // that encode (the PCA is shared by the settings of one k)
};
// Every (k, R_B, R_A) encoded by the encoder itself (one EncoderSession per k, so the PCA runs
// once per k); PSNR of the decoded bundle.
Result<std::vector<RdRow>> sweepRateDistortion(const DataSet& data, const std::vector<int>& ks,
                                               const std::vector<double>& ratesEigen,
                                               const std::vector<double>& ratesCoeff,
                                               const EncodeSettings& base,
                                               const ProgressFn& progress = {});

// --- 4. error against run time ----------------------------------------------------------------
struct SolverRow {
    PcaSolver solver = PcaSolver::Randomized;
    int k = 0;
    double encodeSeconds = 0; // encodeDataSet without the evaluation pass
    double pcaSeconds = 0;    // its PCA phase
    double psnr = 0;          // of the bundle (default rates)
    uint64_t bytes = 0;
};
Result<std::vector<SolverRow>> sweepSolvers(const DataSet& data,
                                            const std::vector<PcaSolver>& solvers,
                                            const std::vector<int>& ks, const EncodeSettings& base,
                                            const ProgressFn& progress = {});

// The truth of a light combination: for the sample scene, rendered; otherwise the sum of the
// input images of on-grid lights. Returns linear RGB, or an empty image when unknown.
using TruthFn = std::function<ImageF(const std::vector<Light>& lights)>;

// `count` lights of deterministic directions and colours with intensities summing to 1.
// onGrid: directions of captured samples (truth known from the input); otherwise between them.
std::vector<Light> benchLights(const Model& model, int count, bool onGrid, uint64_t seed);
// Truth for on-grid lights of a data set (lights must be sample directions).
ImageF truthFromSamples(const DataSet& data, const std::vector<Light>& lights);

struct RelightRow {
    int lights = 0;
    double seconds = 0;        // one frame, best of the runs (combine + render)
    double combineSeconds = 0; // summing the lights in coefficient space
    double psnr = 0;           // against the truth (0 when none)
    bool onGrid = false;
};
std::vector<RelightRow> timeRelighting(const RelightEngine& engine, const std::vector<int>& counts,
                                       bool onGrid, const TruthFn& truth, int runs,
                                       int threads = 0);

// Time to stream `bytes` (a memcpy split over the threads, best of `runs`).
double streamSeconds(size_t bytes, int runs, int threads = 0);
// Bytes one frame must read: the RGB eigenimages and the mean.
size_t frameBytes(const Model& model);

// A model of the given size with random content (frame-rate tests of large images without
// encoding them): k components, a theta x phi grid of lights.
Model syntheticModel(int width, int height, int k, int thetaCount, int phiCount, uint64_t seed);

// Seconds of a callable, the best of `runs` (>= 1): on a shared machine the least disturbed
// run is the closest to the cost of the work itself.
double bestSeconds(const std::function<void()>& fn, int runs);

} // namespace relume
