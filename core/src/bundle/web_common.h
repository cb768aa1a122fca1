// What the web viewers' exports share (bundle/web_export.cpp, bundle/ptm_export.cpp): the
// 8-bit rounding, the light as the viewers take it, numbers as info.json and PTM headers print
// them, and a plane's quantisation range.
#pragma once

#include "relume/status.h"
#include "relume/web_export.h"

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace relume::detail {

// A value in 0..1 to 0..255 (rounded; below 0 and NaN give 0, 1 and above 255).
inline uint8_t to8(double v) {
    if (!(v > 0))
        return 0;
    if (v >= 1)
        return 255;
    return uint8_t(std::lround(v * 255.0));
}

// The light as the viewers take it: (x, y) of the unit direction, z recomputed (OpenLIME's
// setLight maps the square to the disc and sets z = sqrt(1 - x^2 - y^2)).
inline Eigen::Vector3d viewerLight(const Eigen::Vector3d& d) {
    const double n = d.norm();
    double x = n > 0 ? d.x() / n : 0, y = n > 0 ? d.y() / n : 0;
    const double r = std::sqrt(x * x + y * y);
    if (r > 1) {
        x /= r;
        y /= r;
    }
    return {x, y, std::sqrt(std::max(0.0, 1 - x * x - y * y))};
}

// PTM polynomial terms in the file's order: Lu^2, Lv^2, Lu Lv, Lu, Lv, 1.
inline std::array<double, 6> ptmTerms(const Eigen::Vector3d& l) {
    const double u = l.x(), v = l.y();
    return {u * u, v * v, u * v, u, v, 1.0};
}

// "%.9g" (non-finite as 0).
std::string num(double v);
// Quantisation range of one plane: the [0.0002, 0.9998] quantiles (a few outliers clip rather
// than coarsen the step for every pixel), widened to at least 1e-6.
std::pair<float, float> planeRange(std::vector<float> v);
// The relit images are there and consistent (InvalidArgument otherwise).
Status checkReference(const WebReference& ref);

} // namespace relume::detail
