// Block PCA: three solvers that produce the same truncated factorisation M ~ A B.
#include "relume/pca.h"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace relume {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

// s_i <= kRankTolerance * s_0 is beyond the numerical rank: the component is output as zero.
constexpr double kRankTolerance = 1e-12;
// A column sum this small relative to the column's 1-norm counts as a tie in the sign rule.
constexpr double kSignTieTolerance = 1e-12;
// Entries within this relative distance of the largest magnitude count as equally large.
constexpr double kMagnitudeTieTolerance = 1e-9;
constexpr int kMaxPowerIterations = 64;
// The randomized solver's small problem goes through its Gram while every kept singular value
// is at least this fraction of the largest.
constexpr double kGramResolved = 1e-6;

// The leading k' singular triplets a solver found, before scaling and sign fixing.
struct Triplets {
    MatrixXd U;   // m x k'
    MatrixXd V;   // n x k'
    VectorXd all; // every singular value found, descending; the first k' belong to U, V
};

// SplitMix64: a tiny generator with a fixed, documented output sequence.
class NormalSource {
public:
    explicit NormalSource(uint64_t seed) : state_(seed) {}

    double next() {
        if (hasSpare_) {
            hasSpare_ = false;
            return spare_;
        }
        // Box-Muller: u1 in (0, 1] keeps the logarithm finite, u2 in [0, 1).
        const double u1 = static_cast<double>((nextBits() >> 11) + 1) * 0x1.0p-53;
        const double u2 = static_cast<double>(nextBits() >> 11) * 0x1.0p-53;
        const double r = std::sqrt(-2.0 * std::log(u1));
        const double angle = 2.0 * 3.14159265358979323846 * u2;
        spare_ = r * std::sin(angle);
        hasSpare_ = true;
        return r * std::cos(angle);
    }

private:
    uint64_t nextBits() {
        uint64_t z = (state_ += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }

    uint64_t state_;
    bool hasSpare_ = false;
    double spare_ = 0;
};

Triplets solveExact(const MatrixXd& M, Index kk) {
    Eigen::BDCSVD<MatrixXd> svd(M, Eigen::ComputeThinU | Eigen::ComputeThinV);
    return {svd.matrixU().leftCols(kk), svd.matrixV().leftCols(kk), svd.singularValues()};
}

// Gram solver on X (M or M^T) with X having the fewer rows: eigenvectors of X X^T are the left
// singular vectors P; the right ones are X^T p / ||X^T p||. Returns (P, Q) for the kept part.
template <class Mat>
void gramFromLeft(const Mat& X, Index kk, MatrixXd& P, MatrixXd& Q, VectorXd& all) {
    const Index dim = X.rows();
    MatrixXd G = MatrixXd::Zero(dim, dim);
    G.template selfadjointView<Eigen::Lower>().rankUpdate(X);
    Eigen::SelfAdjointEigenSolver<MatrixXd> eig(G, Eigen::ComputeEigenvectors);
    const VectorXd& lambda = eig.eigenvalues(); // ascending
    const double lambdaMax = std::max(lambda(dim - 1), 0.0);
    // Eigenvalues below the rounding level of G carry no direction: treat them as zero.
    const double lambdaFloor =
        lambdaMax * static_cast<double>(dim) * std::numeric_limits<double>::epsilon();
    const double sMax = std::sqrt(lambdaMax);

    P.resize(dim, kk);
    Q.resize(X.cols(), kk);
    VectorXd kept(kk);
    for (Index i = 0; i < kk; ++i)
        P.col(i) = eig.eigenvectors().col(dim - 1 - i);
    Q.noalias() =
        X.transpose() * P; // one blocked product (kk matrix-vector ones cost 4% of an encode)
    for (Index i = 0; i < kk; ++i) {
        // ||X^T p|| is the Rayleigh quotient of the computed vector: it makes the reported
        // energy match the reconstruction exactly, and it is ~0 for a null-space vector.
        const double s = Q.col(i).norm();
        if (lambda(dim - 1 - i) > lambdaFloor && s > kRankTolerance * sMax) {
            Q.col(i) /= s;
            kept(i) = s;
        } else {
            Q.col(i).setZero();
            kept(i) = 0;
        }
    }
    // The norms may reorder near-ties by rounding: restore the descending order.
    std::vector<Index> order(kk);
    std::iota(order.begin(), order.end(), Index{0});
    std::stable_sort(order.begin(), order.end(),
                     [&](Index a, Index b) { return kept(a) > kept(b); });
    MatrixXd Ps(dim, kk), Qs(X.cols(), kk);
    all.resize(dim);
    for (Index i = 0; i < kk; ++i) {
        Ps.col(i) = P.col(order[i]);
        Qs.col(i) = Q.col(order[i]);
        all(i) = kept(order[i]);
    }
    P.swap(Ps);
    Q.swap(Qs);
    for (Index i = kk; i < dim; ++i) {
        const double l = lambda(dim - 1 - i);
        const double s = l > lambdaFloor ? std::sqrt(l) : 0.0;
        all(i) = i > 0 ? std::min(s, all(i - 1)) : s;
    }
}

Triplets solveGram(const MatrixXd& M, Index kk) {
    Triplets t;
    if (M.rows() <= M.cols())
        gramFromLeft(M, kk, t.U, t.V, t.all);
    else
        gramFromLeft(M.transpose(), kk, t.V, t.U, t.all);
    return t;
}

// Orthonormal basis of Y's columns (thin Householder Q), in place.
void orthonormalise(MatrixXd& Y, Eigen::HouseholderQR<MatrixXd>& qr) {
    qr.compute(Y);
    Y.setIdentity();
    Y.applyOnTheLeft(qr.householderQ());
}

// The Gaussian test matrix (n x l) of a seed: the same for every block of an encode, so each
// thread keeps the last one (its Box-Muller draws cost ~5% of a block's solve).
const MatrixXd& testMatrix(Index n, Index l, uint64_t seed) {
    struct Cached {
        Index n = -1, l = -1;
        uint64_t seed = 0;
        MatrixXd omega;
    };
    thread_local Cached cached;
    if (cached.n != n || cached.l != l || cached.seed != seed) {
        cached.omega.resize(n, l);
        NormalSource normal(seed);
        for (Index j = 0; j < l; ++j)
            for (Index i = 0; i < n; ++i)
                cached.omega(i, j) = normal.next();
        cached.n = n;
        cached.l = l;
        cached.seed = seed;
    }
    return cached.omega;
}

// Orthonormal basis of a float Y's columns (thin Householder Q), in place.
void orthonormaliseFloat(Eigen::MatrixXf& Y) {
    Eigen::HouseholderQR<Eigen::MatrixXf> qr(Y);
    Y.setIdentity();
    Y.applyOnTheLeft(qr.householderQ());
}

// Subspace iteration: Q = orth(M Z), Z = orth(M^T Q), starting from M omega. The power passes
// only steer the subspace, so they run in float (half the products' cost; the subspace they
// find is within ~1e-7 of the double one's). The last product M Z, its orthonormal basis and
// everything after are double: Q spans M's range to double precision, so exact ranks stay
// exact and the factors orthogonal. The small l x n problem Q^T M is solved through its l x l
// Gram (gramFromLeft, a third of JacobiSVD's cost) while that resolves every kept value.
Triplets solveRandomized(const MatrixXd& M, Index kk, const PcaOptions& options) {
    const Index m = M.rows(), n = M.cols();
    const Index over = std::max(options.oversampling, 0);
    const Index l = std::min(kk + over, std::min(m, n));
    const int passes = std::clamp(options.powerIterations, 0, kMaxPowerIterations);

    const MatrixXd& omega = testMatrix(n, l, options.seed);
    Eigen::HouseholderQR<MatrixXd> qrLeft(m, l);
    MatrixXd Q(m, l);
    if (passes > 0) {
        thread_local Eigen::MatrixXf Mf; // reused: fresh pages fault on every block
        Mf = M.cast<float>();
        Eigen::MatrixXf Qf = Mf * omega.cast<float>();
        orthonormaliseFloat(Qf);
        Eigen::MatrixXf Zf(n, l);
        for (int pass = 0; pass < passes; ++pass) {
            Zf.noalias() = Mf.transpose() * Qf;
            orthonormaliseFloat(Zf);
            if (pass + 1 < passes) {
                Qf.noalias() = Mf * Zf;
                orthonormaliseFloat(Qf);
            }
        }
        Q.noalias() = M * Zf.cast<double>();
    } else {
        Q.noalias() = M * omega;
    }
    orthonormalise(Q, qrLeft);
    const MatrixXd small = Q.transpose() * M; // l x n
    Triplets t;
    MatrixXd P;
    gramFromLeft(small, kk, P, t.V, t.all);
    // The Gram resolves s_i to ~eps s_0^2 / s_i: where a kept value lies below 1e-6 s_0 (a
    // range of 1e12 in energy: HDR blocks, a bright pixel on a faint texture, an exact rank
    // below k), JacobiSVD on the l x n matrix itself.
    if (!(t.all(kk - 1) >= kGramResolved * t.all(0))) {
        Eigen::JacobiSVD<MatrixXd> svd(small, Eigen::ComputeThinU | Eigen::ComputeThinV);
        t.U.noalias() = Q * svd.matrixU().leftCols(kk);
        t.V = svd.matrixV().leftCols(kk);
        t.all = svd.singularValues();
        return t;
    }
    t.U.noalias() = Q * P;
    return t;
}

// Index of the first entry whose magnitude is (within rounding) the largest.
Index firstLargest(const Eigen::Ref<const VectorXd>& v) {
    const double largest = v.cwiseAbs().maxCoeff();
    for (Index i = 0; i < v.size(); ++i)
        if (std::abs(v(i)) >= largest * (1.0 - kMagnitudeTieTolerance))
            return i;
    return 0;
}

} // namespace

const char* pcaSolverName(PcaSolver s) {
    switch (s) {
    case PcaSolver::Exact:
        return "exact";
    case PcaSolver::Gram:
        return "gram";
    case PcaSolver::Randomized:
        return "randomized";
    }
    return "unknown";
}

bool parsePcaSolver(const std::string& name, PcaSolver& out) {
    for (PcaSolver s : {PcaSolver::Exact, PcaSolver::Gram, PcaSolver::Randomized}) {
        if (name == pcaSolverName(s)) {
            out = s;
            return true;
        }
    }
    return false;
}

PcaResult computePca(const Eigen::MatrixXd& M, int k, const PcaOptions& options) {
    const Index m = M.rows(), n = M.cols();
    const Index kk = std::clamp<Index>(k, 0, std::min(m, n));
    PcaResult r;
    r.A = MatrixXd::Zero(m, kk);
    r.B = MatrixXd::Zero(kk, n);
    r.singular = VectorXd::Zero(kk);
    // Per column, then over the columns: one running sum of m*n squares would lose ~1e-13.
    r.totalEnergy = M.colwise().squaredNorm().sum();
    if (!std::isfinite(r.totalEnergy)) {
        // NaN or infinite entries, or an energy that overflows: nothing meaningful to factor.
        r.totalEnergy = r.discardedEnergy = std::numeric_limits<double>::infinity();
        return r;
    }
    r.discardedEnergy = r.totalEnergy;
    if (kk == 0 || r.totalEnergy == 0)
        return r;

    Triplets t;
    switch (options.solver) {
    case PcaSolver::Gram:
        t = solveGram(M, kk);
        break;
    case PcaSolver::Randomized:
        t = solveRandomized(M, kk, options);
        break;
    case PcaSolver::Exact:
    default:
        t = solveExact(M, kk);
        break;
    }

    const double floor = kRankTolerance * t.all(0);
    for (Index i = 0; i < t.all.size(); ++i)
        if (!(t.all(i) > floor))
            t.all(i) = 0; // also catches a NaN the solver should never produce

    double kept = 0;
    for (Index i = 0; i < kk; ++i) {
        const double s = t.all(i);
        if (s == 0)
            continue; // beyond the numerical rank: the zero column and row stay
        auto u = t.U.col(i);
        auto v = t.V.col(i);
        const double sum = u.sum();
        const bool tie = std::abs(sum) <= kSignTieTolerance * u.lpNorm<1>();
        if ((!tie && sum < 0) || (tie && u(firstLargest(u)) < 0)) {
            u = -u;
            v = -v;
        }
        const double root = std::sqrt(s);
        r.A.col(i) = root * u;
        r.B.row(i) = root * v.transpose();
        kept += s * s;
    }
    r.singular = std::move(t.all);
    // ||M||^2 - kept cancels when the discarded part is a tiny fraction of the energy (HDR
    // blocks, near-identical images): its error is ~k eps ||M||^2. Below 1e-6 of the energy,
    // measure the residual itself (one m x k x n product, ~10% of a randomized solve).
    const double difference = r.totalEnergy - kept;
    if (difference > 1e-6 * r.totalEnergy) {
        r.discardedEnergy = difference;
    } else {
        MatrixXd residual = M;
        residual.noalias() -= r.A * r.B; // a blocked product (a lazy one is 30x slower)
        r.discardedEnergy = residual.colwise().squaredNorm().sum();
    }
    return r;
}

} // namespace relume
