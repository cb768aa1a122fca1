// Colour maps and plane-to-image conversion for the inspectors.
#pragma once

#include "relume/image.h"
#include "relume/model.h"

#include <vector>

#include <QColor>
#include <QImage>

namespace relume::ui {

// Diverging map for signed values, t in [-1, 1]: blue (negative), white (0), red (positive).
QRgb signedColor(float t);
// Sequential heat map, t in [0, 1]: dark purple -> orange -> pale yellow.
QRgb heatColor(float t);

// A signed plane (row stride `stride`), cropped to w x h, mapped with signedColor(v / scale).
QImage signedPlaneImage(const float* plane, int stride, int w, int h, float scale);
// A grey plane (the mean's Y), v in [0, 1] shown through the sRGB curve when srgb.
QImage greyPlaneImage(const float* plane, int stride, int w, int h, bool srgb);
// Interleaved linear RGB (row stride `stride` pixels), cropped to w x h, to display values.
QImage rgbImage(const float* rgb, int stride, int w, int h, relume::Transfer transfer);

// A model's mean values (coded domain, n of them) as an image shows them: stored values are
// display values already (curve false), linear radiance of an sRGB source still needs the sRGB
// curve (curve true), log values are taken to linear radiance into `scratch` (curve true).
// Returns the values to draw (v, or scratch's).
const float* meanForDisplay(const relume::Model& m, const float* v, size_t n,
                            std::vector<float>& scratch, bool& curve);

// A legend bar for a colour map, with its end labels.
QImage legendImage(bool signedMap, int width, int height);

} // namespace relume::ui
