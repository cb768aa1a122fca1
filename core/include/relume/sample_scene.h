// The built-in procedural sample scene: a textured table top seen from above with several
// objects (glossy spheres, a box, a cylinder), cast shadows, highlights and a flat backdrop, lit
// by one directional light of unit intensity. Rendered in linear radiance, orthographic camera
// looking down -z; directions use the .lp convention (x right, y up, z toward the camera).
// Every image also holds a constant fill term (3% of the albedo, the same whatever the light)
// so that shadows are not pure black: a sum of n rendered images holds it n times.
#pragma once

#include "relume/dataset.h"
#include "relume/image.h"
#include "relume/progress.h"
#include "relume/status.h"

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace relume {

// What surrounds the table. Lit: the slate floor, lit and shadowed like the rest (the default).
// Dark: a black cloth outside the lights' aim, as in a light stage: it holds only the constant
// fill term, the same in every image - a flat background that needs no eigenimage at all.
enum class Backdrop { Lit, Dark };

struct SampleSceneOptions {
    int width = 512;
    int height = 512;
    int thetaCount = 30; // p: theta_i = (i + 0.5) / p * 90 degrees
    int phiCount = 40;   // q: phi_j = j / q * 360 degrees
    Backdrop backdrop = Backdrop::Lit;
    // A black glossy sphere on the table's front right corner, the reference a highlight-RTI
    // capture puts in the frame: its sharp mirror highlight sits where the normal is the half
    // vector of the light and the view (sampleSphereCircle gives where it is in the image).
    // Off by default; the scene without it is unchanged.
    bool sphere = false;
};

// Where the reference sphere (SampleSceneOptions::sphere) is in a width x height image, in
// pixels: x right, y down, the centre of the top-left pixel at (0, 0).
struct SampleSphereCircle {
    double cx = 0, cy = 0, radius = 0;
};
SampleSphereCircle sampleSphereCircle(int width, int height);

const char* backdropName(Backdrop b); // "lit", "dark"
bool parseBackdrop(const std::string& name, Backdrop& out);

class SampleScene {
public:
    SampleScene(int width, int height, Backdrop backdrop = Backdrop::Lit, bool sphere = false);
    ~SampleScene();
    SampleScene(SampleScene&&) noexcept;
    SampleScene& operator=(SampleScene&&) noexcept;

    int width() const;
    int height() const;
    // Linear RGB radiance under one directional light of unit intensity (any direction).
    ImageF render(const Eigen::Vector3d& lightDir) const;
    // The same with a thread count (<= 0: all cores; 1 when the caller parallelises over images).
    ImageF render(const Eigen::Vector3d& lightDir, int threads) const;

    static std::vector<Eigen::Vector3d> gridDirections(int thetaCount, int phiCount);

    // The true surface normals the renders are shaded with (ground truth for normal
    // estimation): 4 channels per pixel, the unit normal (x right, y up, z toward the camera;
    // averaged over the pixel's shading samples) and its coverage, 1 where one surface fills
    // the pixel and 0 on a silhouette pixel that mixes surfaces. Renders are not affected.
    ImageF normals() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Renders the grid and writes OUT_DIR/img_TTT_PPP.png (8-bit sRGB) and OUT_DIR/lights.lp.
Status writeSampleDataSet(const std::string& outDir, const SampleSceneOptions& options,
                          const ProgressFn& progress = {});

// The same data set in memory (no files), for tests and benchmarks.
DataSet makeSampleDataSet(const SampleSceneOptions& options);

} // namespace relume
