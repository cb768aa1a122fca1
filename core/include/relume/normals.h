// The views RTI users expect from a relighting viewer, computed from a decoded model:
// - a surface-normal map by photometric stereo on the decoded stack (robust to cast shadows
//   and highlights), with an OpenGL-convention normal-map export;
// - specular enhancement: a relit image with a Phong-like highlight from those normals;
// - raking light: one light at a low elevation, optionally with a contrast boost.
#pragma once

#include "relume/image.h"
#include "relume/model.h"
#include "relume/relight.h"
#include "relume/status.h"

#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

namespace relume {

struct NormalOptions {
    // Captured lights used: at most this many, spread over the sphere (farthest-point order
    // from the light nearest the zenith); all of them when there are fewer.
    int maxLights = 64;
    // Per pixel the darkest and brightest fractions of the samples (by luminance) are left out
    // of the first fit (cast and attached shadows; highlights).
    double darkFraction = 0.3;
    double brightFraction = 0.1;
    // Reweighting passes after the first fit: Tukey biweight on the residuals (scale from
    // their median absolute deviation), and samples the fitted normal puts in attached shadow
    // left out.
    int iterations = 4;
    int threads = 0; // <= 0: all cores
};

// Per pixel, cropped width x height.
struct NormalMap {
    int width = 0, height = 0;
    std::vector<Eigen::Vector3f> normal; // unit; (0, 0, 1) where no fit was possible
    std::vector<float> albedo;           // rho of I = rho (n . l) + ambient, linear luminance
    std::vector<float> ambient;          // the light-independent term (fill light)
    std::vector<uint8_t> valid;          // 1 where the fit is supported by enough lit samples
    int lightsUsed = 0;
    bool empty() const { return normal.empty(); }
    const Eigen::Vector3f& at(int x, int y) const { return normal[size_t(y) * width + x]; }
};

// Photometric stereo on the model's images at the captured lights (a Lambertian model with an
// ambient term, I = rho (n . l) + a, on linear luminance). Each light's image is rebuilt block
// by block in the coded domain and taken to linear (the deblocking filter is not applied: it
// moves tile edges by a fraction of a quantiser step). Errors: a model with fewer than 4
// lights, or lights that do not span three dimensions.
Result<NormalMap> estimateNormals(const Model& model, const NormalOptions& options = {});

// OpenGL convention (+X right, +Y up, +Z toward the viewer): RGB = (n + 1) / 2, 8-bit, no
// transfer curve. Interleaved RGB, width x height.
std::vector<uint8_t> normalMapRgb8(const NormalMap& normals);
// The same as a linear float image (values in [0, 1]), for the previews.
ImageF normalMapImage(const NormalMap& normals);
// Writes normalMapRgb8 as an 8-bit RGB file (PNG by its extension), atomically.
Status writeNormalMap(const std::string& path, const NormalMap& normals);

struct SpecularParams {
    double exponent = 40.0; // Blinn-Phong exponent of the added lobe
    double strength = 0.5;  // its peak, in linear radiance per unit light
};

// The relit image (linear RGB, same size as the map) with a highlight added per light:
// strength * max(n . h, 0)^exponent * max(n . l, 0) * intensity * colour, h the half vector
// between the light and the viewer (+z). Pixels without a valid normal get no highlight.
void addSpecular(ImageF& relitLinear, const NormalMap& normals, std::span<const Light> lights,
                 const SpecularParams& params);

// A light at `elevationDeg` above the surface plane (0 grazing, 90 overhead) and `azimuthDeg`
// counter-clockwise from +x (the image's right).
Light rakingLight(double elevationDeg, double azimuthDeg, double intensity = 1.0);
// Contrast about the image's mean luminance: each pixel's RGB scaled by (Y / mean)^(amount-1)
// (amount 1: unchanged; > 1 deepens the relief a raking light shows). Non-finite values and
// black pixels give black.
void boostContrast(ImageF& linear, double amount);

} // namespace relume
