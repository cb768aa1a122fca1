// The CPU relighting engine. Light adds linearly in radiance and the codec works in linear
// radiance, so several lights are summed in coefficient space first: the frame cost does not
// grow with the number of lights.
#pragma once

#include "relume/direction_interpolator.h"
#include "relume/image.h"
#include "relume/model.h"

#include <Eigen/Core>
#include <memory>
#include <span>
#include <vector>

namespace relume {

struct Light {
    Eigen::Vector3d dir{0, 0, 1};
    double intensity = 1.0;
    Eigen::Vector3d color{1, 1, 1}; // linear RGB
};

// Summed weights of all lights: what one frame needs besides the eigenimages and the mean.
struct LightCombination {
    float meanWeight[3] = {0, 0, 0}; // per RGB channel
    std::vector<float> coeff;        // [(channel * components + comp) * blocks + block]
};

class RelightEngine {
public:
    explicit RelightEngine(std::shared_ptr<const Model> model);

    const Model& model() const { return *model_; }
    const DirectionInterpolator& interpolator() const { return interp_; }

    LightCombination combine(std::span<const Light> lights) const;
    // Linear RGB radiance, width x height, 3 channels.
    ImageF render(const LightCombination& combination, int threads = 0) const;
    ImageF relight(std::span<const Light> lights, int threads = 0) const;
    // The same frame into a caller's image, reused from frame to frame: resized (not cleared)
    // only when its size differs, then every value overwritten. Block by block: the mean plus
    // each component the block's rank keeps (dropped components cost nothing), in parallel
    // over block rows. The result equals render(combination).
    void render(const LightCombination& combination, ImageF& out, int threads = 0) const;
    void relight(std::span<const Light> lights, ImageF& out, int threads = 0) const;

private:
    std::shared_ptr<const Model> model_;
    DirectionInterpolator interp_;
};

// Parses "X,Y,Z[,INTENSITY[,R,G,B]]".
bool parseLight(const std::string& text, Light& out, std::string& error);

} // namespace relume
