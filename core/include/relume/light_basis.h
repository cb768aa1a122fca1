// Functions of the light direction that per-pixel relighting fits use (and the direction
// interpolator's trend): spherical harmonics, hemispherical harmonics (HSH, Gautron et al.
// 2004: the associated Legendre functions of 2 cos(theta) - 1) and the polynomial texture map's
// biquadratic (PTM, Malzbender et al. 2001: lu^2, lv^2, lu lv, lu, lv, 1).
#pragma once

#include <Eigen/Core>

namespace relume {

enum class BasisKind { SphericalHarmonics, HemisphericalHarmonics, Ptm };
const char* basisName(BasisKind kind);
// Terms of a basis: order^2 for (hemi)spherical harmonics of bands 0..order-1; 6 for PTM.
int basisTerms(BasisKind kind, int order);
// The basis functions at a light direction (x right, y up, z toward the camera): `terms`
// values. HSH is defined over the upper hemisphere (z >= 0; lower directions are mirrored).
void evaluateBasis(BasisKind kind, int order, const Eigen::Vector3d& dir, double* out);

} // namespace relume
