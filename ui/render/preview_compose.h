// What the preview shows, computed on the CPU: the relit image with exposure and the output
// transfer, side by side with (or as a difference against) the original image nearest to the
// chosen light. The OpenGL preview's shader does the same arithmetic; tests compare the two.
#pragma once

#include "relume/image.h"

#include <QImage>

#include <Eigen/Core>

namespace relume::ui {

enum class PreviewMode { Relit = 0, SideBySide = 1, Difference = 2 };

// Gap in pixels between the two images of the side-by-side view.
constexpr int kSideBySideGap = 4;
// The difference view amplifies |relit - original| by this factor.
constexpr float kDifferenceGain = 4.0f;

struct ComposeParams {
    double exposureEv = 0.0;
    relume::Transfer transfer = relume::Transfer::SRGB;
    PreviewMode mode = PreviewMode::Relit;
    QImage original;                                 // display values (the stored 8-bit view)
    Eigen::Vector3f originalScale{1.0f, 1.0f, 1.0f}; // the chosen light's intensity x colour
};

// Display value of a linear value with the output transfer (no clamping beyond [0, 1]).
float encodeDisplay(float linear, relume::Transfer transfer);
float decodeDisplay(float display, relume::Transfer transfer);

// Linear RGB image -> 8-bit display image at exposure gain 2^ev.
QImage linearToImage(const relume::ImageF& linear, relume::Transfer transfer, double ev);
// The whole preview (one image, or two side by side with a gap).
QImage composePreview(const relume::ImageF& relitLinear, const ComposeParams& params);

} // namespace relume::ui
