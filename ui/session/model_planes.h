// Whole eigenimage planes of a model in either form (full planes, or the packed tiles each block
// keeps: relume::ModelPlanes::Packed, as the studio opens bundles): for the views that show or
// upload a whole plane.
#pragma once

#include "relume/model.h"

#include <vector>

namespace relume::ui {

// Channel ch (0 Y, 1 Cr, 2 Cb) of component comp: paddedWidth x paddedHeight values, zeros
// where a block does not keep it. A full model's plane is returned in place (out untouched);
// a packed model's is built in out.
const float* eigenPlaneYcc(const relume::Model& m, int comp, int ch, std::vector<float>& out);

// Component comp in RGB, interleaved (paddedWidth x paddedHeight x 3), as Model::eigenRgb holds
// it; built in out for a packed model.
const float* eigenPlaneRgb(const relume::Model& m, int comp, std::vector<float>& out);

} // namespace relume::ui
