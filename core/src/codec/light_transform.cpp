#include "codec/light_transform.h"

#include "codec/signed_index_coder.h"

#include "codec/range_coder.h"
#include "util/byte_io.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <bit>
#include <cmath>
#include <string>

namespace relume::detail {

namespace {

// Step exponents: a mode's entries are quantised with 2^-e, e in [kMinExp, kMaxExp].
constexpr int kMinExp = 2;  // the coarsest step, 1/4: a mode that holds next to nothing
constexpr int kMaxExp = 16; // the finest, 1/4096
constexpr int kBands = 8;
constexpr double kStepScale = 0.25;

int band(int u) {
    return std::min(int(std::bit_width(unsigned(u))), kBands - 1);
}

Status corrupt(const std::string& what) {
    return Status::error(ErrorCode::FormatError, "LBAS chunk: " + what);
}

// Orthonormalises the columns of q in order (modified Gram-Schmidt, twice). A column that the
// earlier ones already span is replaced by the unit vector least spanned so far, so the result
// is always an orthonormal basis. Both sides run exactly this on the same integers.
Eigen::MatrixXd orthonormalise(Eigen::MatrixXd q) {
    const Eigen::Index m = q.rows();
    for (Eigen::Index u = 0; u < m; ++u) {
        for (int pass = 0; pass < 2; ++pass)
            for (Eigen::Index v = 0; v < u; ++v)
                q.col(u) -= q.col(v).dot(q.col(u)) * q.col(v);
        double n = q.col(u).norm();
        if (!(n > 1e-6)) {
            // The unit vector with the largest part outside the span of columns 0..u-1.
            Eigen::Index best = 0;
            double bestNorm = -1;
            for (Eigen::Index i = 0; i < m; ++i) {
                double inside = 0;
                for (Eigen::Index v = 0; v < u; ++v)
                    inside += q(i, v) * q(i, v);
                if (1.0 - inside > bestNorm) {
                    bestNorm = 1.0 - inside;
                    best = i;
                }
            }
            q.col(u).setZero();
            q(best, u) = 1.0;
            for (int pass = 0; pass < 2; ++pass)
                for (Eigen::Index v = 0; v < u; ++v)
                    q.col(u) -= q.col(v).dot(q.col(u)) * q.col(v);
            n = q.col(u).norm();
        }
        q.col(u) /= n;
    }
    return q;
}

} // namespace

LightModes principalLightModes(const Eigen::MatrixXd& gram, int columns) {
    LightModes out;
    out.columns = columns;
    const int m = int(gram.rows());
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(gram);
    // Strongest first; each mode's sign fixed by its largest entry (any sign is valid).
    out.modes = es.eigenvectors().rowwise().reverse();
    out.energy = es.eigenvalues().reverse().cwiseMax(0.0);
    for (int u = 0; u < m; ++u) {
        Eigen::Index at = 0;
        out.modes.col(u).cwiseAbs().maxCoeff(&at);
        if (out.modes(at, u) < 0)
            out.modes.col(u) *= -1;
    }
    return out;
}

std::vector<uint8_t> writeLightBasis(const LightModes& lm, double base, Eigen::MatrixXd& basis) {
    const int m = int(lm.modes.rows());
    ByteWriter w;
    w.u16(uint16_t(m));
    // A mode whose columns hold energy E over J columns carries about a = sqrt(E / J) per column.
    // Entries quantised with step d turn it by about d sqrt(m) (m entries, each off by up to
    // d / 2), which leaks about a d sqrt(m) of every column into the other modes: keep that well
    // under the coefficients' own step. Measured on the door (60 lights): a quarter of it gives
    // 38.3 KB of coefficients + 1.7 KB of basis; a whole step 44.8 + 0.9 KB; 1/16 37.9 + 2.5 KB.
    std::vector<int> exps(static_cast<size_t>(m));
    for (int u = 0; u < m; ++u) {
        const double perColumn = std::sqrt(lm.energy[u] / std::max(1, lm.columns));
        const double step =
            perColumn > 0 ? kStepScale * base / (perColumn * std::sqrt(double(m))) : 1.0;
        const int e = int(std::lround(-std::log2(std::max(step, 1e-30))));
        exps[size_t(u)] = std::clamp(e, kMinExp, kMaxExp);
        w.u8(uint8_t(exps[size_t(u)]));
    }
    RangeEncoder enc;
    SignedIndexCoder coder(SignedIndexCoder::kMaxAbs, kBands);
    Eigen::MatrixXd q(m, m);
    for (int u = 0; u < m; ++u) {
        const double scale = std::ldexp(1.0, exps[size_t(u)]);
        for (int i = 0; i < m; ++i) {
            const int v = int(std::lround(std::clamp(lm.modes(i, u), -1.0, 1.0) * scale));
            coder.encode(enc, v, band(u));
            q(i, u) = v / scale;
        }
    }
    w.blob(enc.finish());
    basis = orthonormalise(std::move(q));
    return w.take();
}

Status readLightBasis(std::span<const uint8_t> payload, int m, Eigen::MatrixXd& basis) {
    ByteReader r(payload);
    const int n = r.u16();
    if (r.failed() || n != m)
        return corrupt("basis for " + std::to_string(n) + " light samples, the bundle has " +
                       std::to_string(m));
    std::vector<int> exps(static_cast<size_t>(m));
    for (int u = 0; u < m; ++u) {
        exps[size_t(u)] = r.u8();
        if (!r.failed() && (exps[size_t(u)] < kMinExp || exps[size_t(u)] > kMaxExp))
            return corrupt("step exponent " + std::to_string(exps[size_t(u)]) + " out of range");
    }
    const std::span<const uint8_t> stream = r.blob();
    if (r.failed())
        return corrupt("truncated");
    if (r.remaining() != 0)
        return corrupt("trailing bytes");
    RangeDecoder dec(stream.data(), stream.size());
    SignedIndexCoder coder(SignedIndexCoder::kMaxAbs, kBands);
    Eigen::MatrixXd q(m, m);
    for (int u = 0; u < m; ++u) {
        const double scale = std::ldexp(1.0, exps[size_t(u)]);
        for (int i = 0; i < m; ++i) {
            int v = 0;
            if (!coder.decode(dec, band(u), v) || std::abs(v) > (1 << exps[size_t(u)]))
                return corrupt("coded basis is corrupt or truncated");
            q(i, u) = v / scale;
        }
    }
    if (dec.failed())
        return corrupt("coded basis is corrupt or truncated");
    basis = orthonormalise(std::move(q));
    return Status::ok();
}

} // namespace relume::detail
