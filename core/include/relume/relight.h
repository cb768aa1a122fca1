// The CPU relighting engine. Light adds linearly in radiance. A model coded in linear radiance
// (Model::domain Linear) sums several lights in coefficient space first: the frame cost does not
// grow with the number of lights. A model coded in another domain (Stored, Log) cannot: each
// light's image is rebuilt in that domain (its interpolated coefficients x the eigenimages plus
// the mean), clamped at 0 (a light takes no light away), taken to linear and only then weighted
// by the light's intensity and colour and summed. The eigenimages are still read once per frame
// (up to 8 lights at a time per block row): an added light costs its multiply-adds and one curve
// evaluation per value.
#pragma once

#include "relume/direction_interpolator.h"
#include "relume/image.h"
#include "relume/model.h"

#include <Eigen/Core>
#include <memory>
#include <span>
#include <vector>

namespace relume {

struct RelightScratch;     // buffers the engine reuses from frame to frame (relight.cpp)
struct ActiveCoefficients; // the coefficients within the blocks' ranks, packed (relight.cpp)
struct CompactEigen;       // the eigenimages as 16-bit integers with per-block scales (relight.cpp)

struct Light {
    Eigen::Vector3d dir{0, 0, 1};
    double intensity = 1.0;
    Eigen::Vector3d color{1, 1, 1}; // linear RGB
};

// What one frame needs besides the eigenimages and the mean.
struct LightCombination {
    // Domain Linear: the summed weights of all lights (the per-light fields stay empty).
    float meanWeight[3] = {0, 0, 0}; // per RGB channel
    std::vector<float> coeff;        // [(channel * components + comp) * blocks + block]
    // Any other domain: one entry per light that gives light (zero intensity or colour, or a
    // zero direction, is left out), in the order given; meanWeight and coeff stay empty.
    int lights = 0;
    std::vector<float> lightMean;  // [light]: the mean's weight (its interpolation weights' sum)
    std::vector<float> lightRgb;   // [light * 3 + c]: intensity x colour, applied in linear
    std::vector<float> lightCoeff; // [(light * components + comp) * blocks + block], coded
};

class RelightEngine {
public:
    explicit RelightEngine(std::shared_ptr<const Model> model);

    const Model& model() const { return *model_; }
    const DirectionInterpolator& interpolator() const { return interp_; }

    // Each light's sample weights (one interpolation per light), then the weighted sums of the
    // samples' coefficients within the blocks' ranks (beyond a block's rank: 0), in parallel
    // over the lights and stretches of the coefficients (threads <= 0: all cores); the same
    // values whatever the thread count.
    LightCombination combine(std::span<const Light> lights, int threads = 0) const;
    // Linear RGB radiance, width x height, 3 channels.
    ImageF render(const LightCombination& combination, int threads = 0) const;
    ImageF relight(std::span<const Light> lights, int threads = 0) const;
    // The same frame into a caller's image, reused from frame to frame: resized (not cleared)
    // only when its size differs, then every value overwritten. Block by block: the mean plus
    // each component the block's rank keeps (dropped components cost nothing), in parallel
    // over block rows; in a non-linear domain, every light of the combination so and taken to
    // linear (codedToLinear) before the weighted sum; where the model asks for it
    // (relume/deblock.h) each light's image is deblocked in the coded domain before the curve,
    // as Model::reconstruct does. The result equals render(combination).
    void render(const LightCombination& combination, ImageF& out, int threads = 0) const;
    void relight(std::span<const Light> lights, ImageF& out, int threads = 0) const;

private:
    std::shared_ptr<const Model> model_;
    DirectionInterpolator interp_;
    std::shared_ptr<RelightScratch> scratch_;          // thread-safe; shared by copies
    std::shared_ptr<const ActiveCoefficients> active_; // built once; shared by copies
    std::shared_ptr<const CompactEigen> compact_;      // built once; shared by copies
};

// The curve the engine takes coded values to linear radiance with: domainToLinear (color.h)
// through a table with linear interpolation where the curve is not trivial. Stored sRGB: 4096
// entries over [0, 1] (values above 1 give 1, as srgbToLinear); Log: 8192 entries over [0, 2]
// (2^20 in linear), exact beyond. Values below 0 and NaN give 0. Linear, and Stored with a
// linear transfer: the value itself (negative to 0).
float codedToLinear(CodedDomain domain, Transfer transfer, float v);
// Whether the per-light path may use its AVX2 + FMA kernel on a CPU that has both (the
// default); false: the portable kernel (the same tables, float rounding aside, except the sRGB
// curve, which the AVX2 kernel evaluates as a polynomial within 7.7e-7 of it). Returns the
// previous setting. For tests and measurements; process-wide.
bool setRelightSimd(bool allowed);
// Whether frames stream the eigenimages as 16-bit integers with one scale per component and
// block (the default: half the bytes of the floats, the frame's main cost; each value within
// 1/65534 of its block's largest magnitude, well under one level of an 8-bit image); false: the
// model's floats. Returns the previous setting. For tests and measurements; process-wide.
bool setRelightCompact(bool allowed);

// Whether a model with kernel interpolation (every sample weighed by every light) sums its
// samples' coefficients from 16-bit copies (the default: one scale per coefficient over its
// samples, each within 1/65534 of its largest magnitude; sums in float, 64 samples at a time,
// then in double: a light change streams half the bytes with a quarter of the arithmetic; a
// light that weighs 16 samples or fewer, as at or next to a captured direction, keeps the
// floats, so the captured images come back as decoded);
// false: the floats, summed in double in the samples' order exactly as the other
// interpolations are. Returns the previous setting. For tests and measurements; process-wide.
bool setRelightCompactCoefficients(bool allowed);

// Parses "X,Y,Z[,INTENSITY[,R,G,B]]".
bool parseLight(const std::string& text, Light& out, std::string& error);

} // namespace relume
