// SH, HSH and PTM basis functions of the light direction (moved here from the bench's peers so
// that the core's held-out evaluation and the direction interpolator share them).
#include "relume/light_basis.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace relume {

namespace {

// Associated Legendre P_l^m(x), m >= 0, by the standard recurrences.
double legendre(int l, int m, double x) {
    double pmm = 1.0;
    if (m > 0) {
        const double s = std::sqrt(std::max(0.0, (1 - x) * (1 + x)));
        double f = 1.0;
        for (int i = 1; i <= m; ++i) {
            pmm *= -f * s;
            f += 2.0;
        }
    }
    if (l == m)
        return pmm;
    double pm1 = x * (2 * m + 1) * pmm;
    if (l == m + 1)
        return pm1;
    double pl = 0;
    for (int ll = m + 2; ll <= l; ++ll) {
        pl = ((2 * ll - 1) * x * pm1 - (ll + m - 1) * pmm) / (ll - m);
        pmm = pm1;
        pm1 = pl;
    }
    return pl;
}

// sqrt((2l + 1) / area * (l - m)! / (l + m)!)
double shNorm(int l, int m, double area) {
    double r = 1.0;
    for (int i = l - m + 1; i <= l + m; ++i)
        r /= i;
    return std::sqrt((2 * l + 1) / area * r);
}

} // namespace

const char* basisName(BasisKind kind) {
    switch (kind) {
    case BasisKind::SphericalHarmonics:
        return "SH";
    case BasisKind::HemisphericalHarmonics:
        return "HSH";
    default:
        return "PTM";
    }
}

int basisTerms(BasisKind kind, int order) {
    return kind == BasisKind::Ptm ? 6 : std::max(order, 1) * std::max(order, 1);
}

void evaluateBasis(BasisKind kind, int order, const Eigen::Vector3d& dirIn, double* out) {
    Eigen::Vector3d dir = dirIn.norm() > 1e-12 && dirIn.allFinite()
                              ? Eigen::Vector3d(dirIn.normalized())
                              : Eigen::Vector3d(0, 0, 1);
    if (kind == BasisKind::Ptm) {
        const double u = dir.x(), v = dir.y();
        const double b[6] = {u * u, v * v, u * v, u, v, 1.0};
        std::copy(b, b + 6, out);
        return;
    }
    const bool hemi = kind == BasisKind::HemisphericalHarmonics;
    const double z = hemi ? std::abs(dir.z()) : std::clamp(dir.z(), -1.0, 1.0);
    const double phi = std::atan2(dir.y(), dir.x());
    const double x = hemi ? 2 * z - 1 : z;
    const double area = hemi ? 2 * std::numbers::pi : 4 * std::numbers::pi;
    int t = 0;
    for (int l = 0; l < std::max(order, 1); ++l)
        for (int m = -l; m <= l; ++m) {
            const int am = std::abs(m);
            const double p = shNorm(l, am, area) * legendre(l, am, x);
            if (m > 0)
                out[t++] = std::numbers::sqrt2 * p * std::cos(m * phi);
            else if (m < 0)
                out[t++] = std::numbers::sqrt2 * p * std::sin(am * phi);
            else
                out[t++] = p;
        }
}

} // namespace relume
