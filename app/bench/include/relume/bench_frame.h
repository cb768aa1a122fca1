// Frame time of the CPU relighting engine on one model: one light change (combine + render) under
// 1 and under 8 lights, with the piecewise and with the kernel interpolation between the light
// samples; what an added light costs. For `relume-cli bench` (section frame_rate).
#pragma once

#include "relume/model.h"

#include <string>
#include <vector>

namespace relume {

struct FrameTimes {
    std::string interpolation; // "piecewise" or "kernel"
    // Kernel rows: whether the engine used it (it needs 8..kMaxKernelSamples samples); the
    // row is still measured (and is then the piecewise interpolation again) when not.
    bool kernelActive = false;
    std::string kernelSetting; // width, ridge and trend of the kernel measured
    double oneLight = 0;       // seconds per frame, best of the runs
    double eightLights = 0;    // the same with 8 lights
    double combineOne = 0;     // of oneLight: the light's weights and coefficients
    double combineEight = 0;   // of eightLights
    // CPU seconds of the same frames (every thread of the process, best of the runs): on a
    // machine other jobs share, the work itself, which the wall time above inflates.
    double cpuOne = 0, cpuEight = 0;
    double perAddedLight() const { return (eightLights - oneLight) / 7; }
};

// Both interpolations on `model` (its own kernel setting when the bundle has one, else a
// Gaussian RBF of width 0.3, ridge 1e-3 on a 9-term HSH trend). Every run moves the lights (a
// light change each frame, directions between the samples); best of `runs` frames.
std::vector<FrameTimes> measureFrameTimes(const Model& model, int threads, int runs);

// "1 light 3.100 ms (combine 0.100, cpu 6.000), 8 lights ..., 0.443 ms per added light".
std::string frameTimesText(const FrameTimes& t);

} // namespace relume
