// What the preview shows, computed on the CPU: the relit image with the display adjustments
// (exposure and white balance, in linear light, never touching the bundle) encoded to sRGB for
// the screen, side by side with (or as a difference against) the original image nearest to the
// chosen light; or one of the RTI views: the normal map, the relit image with a specular
// highlight from the normals, or a raking light (the panel replaces the lights). The OpenGL
// preview's shader does the same arithmetic; tests compare the two.
#pragma once

#include "relume/image.h"
#include "relume/normals.h"
#include "relume/relight.h"

#include <QImage>

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <vector>

namespace relume::ui {

enum class PreviewMode {
    Relit = 0,
    SideBySide = 1,
    Difference = 2,
    Normals = 3,  // the estimated normal map, (n + 1) / 2, no exposure or white balance
    Specular = 4, // relit plus a Blinn-Phong highlight from the normals (relume/normals.h)
    Raking = 5,   // relit under one low light (the panel sets it)
    Split = 6,    // relit left of a divider, the captured image right of it
};
// The modes that need a normal map.
inline bool needsNormals(PreviewMode m) {
    return m == PreviewMode::Normals || m == PreviewMode::Specular;
}
// The modes that compare with the captured original.
inline bool comparesOriginal(PreviewMode m) {
    return m == PreviewMode::SideBySide || m == PreviewMode::Difference || m == PreviewMode::Split;
}

// Gap in pixels between the two images of the side-by-side view.
constexpr int kSideBySideGap = 4;
// The difference view amplifies |relit - original| (8-bit display levels) by an automatic gain:
// the one that shows the 99th percentile of the differences as white, within these bounds.
constexpr float kMinDifferenceGain = 1.0f, kMaxDifferenceGain = 64.0f;
constexpr double kDifferencePercentile = 0.99;
// The gain for a histogram of |relit - original| over every channel of every pixel (256 bins
// of 8-bit levels).
float autoDifferenceGain(const std::vector<uint64_t>& histogram);
// The key of the gain in a composed difference image's text (QImage::text).
inline constexpr const char* kDifferenceGainKey = "relume.differenceGain";

struct ComposeParams {
    double exposureEv = 0.0;
    // Per-channel gains in linear light (whiteBalanceGains); display only.
    Eigen::Vector3f whiteBalance{1.0f, 1.0f, 1.0f};
    // What the original's 8-bit values hold (relume::displayTransfer of the source). The
    // output is always sRGB.
    relume::Transfer transfer = relume::Transfer::SRGB;
    PreviewMode mode = PreviewMode::Relit;
    QImage original;                                 // display values (the stored 8-bit view)
    Eigen::Vector3f originalScale{1.0f, 1.0f, 1.0f}; // the chosen light's intensity x colour
    // Normals and Specular: the model's normal map (null: relit is shown until it arrives).
    std::shared_ptr<const relume::NormalMap> normals;
    std::vector<relume::Light> lights; // Specular: the lights the highlight is added for
    relume::SpecularParams specular;
    double split = 0.5; // Split: the divider, as a fraction of the width
};

// White balance as gains in linear light: temperature shifts red against blue, tint green
// against magenta (each in stops, -1..1 sensible), normalised so that a grey keeps its
// luminance (Rec. 709 weights): exposure alone sets brightness.
Eigen::Vector3f whiteBalanceGains(double temperature, double tint);

// Display value of a linear value with the output transfer (no clamping beyond [0, 1]).
float encodeDisplay(float linear, relume::Transfer transfer);
float decodeDisplay(float display, relume::Transfer transfer);

// Linear RGB image -> 8-bit display image at exposure gain 2^ev (and white-balance gains).
QImage linearToImage(const relume::ImageF& linear, relume::Transfer transfer, double ev,
                     const Eigen::Vector3f& whiteBalance = Eigen::Vector3f(1, 1, 1));
// The whole preview (one image, or two side by side with a gap). Specular: the highlight is
// added to relitLinear first (relume::addSpecular). Difference: the gain chosen is in the
// image's text under kDifferenceGainKey.
QImage composePreview(const relume::ImageF& relitLinear, const ComposeParams& params);

} // namespace relume::ui
