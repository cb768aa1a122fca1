// PCA of one block position: the m x n data matrix M (mean already subtracted), M = U S V^T,
// A = U sqrt(S) (m x k, relighting coefficients), B = sqrt(S) V^T (k x n, eigenimages).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

namespace relume {

enum class PcaSolver : uint8_t {
    Exact = 0,      // full thin SVD of M (Eigen BDCSVD), the reference
    Gram = 1,       // eigen-decomposition of the smaller Gram matrix (M M^T or M^T M), in double
    Randomized = 2, // randomized subspace iteration (Halko et al.), k + oversampling, q passes
};

const char* pcaSolverName(PcaSolver s);
bool parsePcaSolver(const std::string& name, PcaSolver& out);

// Defaults measured with tests/bench/pca_solvers.cpp on 1200 x 768 blocks, k = 4, 9, 16: the
// cheapest (oversampling, powerIterations) whose PSNR loss against Exact stays < 0.01 dB
// (q = 2, p = 8: <= 0.001 dB, ~30x faster than Exact).
struct PcaOptions {
    PcaSolver solver = PcaSolver::Randomized;
    int oversampling = 8;    // randomized only; negative counts as 0
    int powerIterations = 2; // randomized only; clamped to [0, 64]
    uint64_t seed = 0x5eed;  // randomized only: the output is a function of the input and seed
};

struct PcaResult {
    Eigen::MatrixXd A; // m x k' (k' = min(k, m, n)); columns beyond the numerical rank are 0
    Eigen::MatrixXd B; // k' x n; rows beyond the numerical rank are 0
    // The singular values found, descending: min(m, n) of them for Exact and Gram,
    // min(k' + oversampling, m, n) for Randomized (k' zeros for a zero or non-finite M).
    // Values beyond the numerical rank are 0.
    Eigen::VectorXd singular;
    double totalEnergy = 0;     // ||M||_F^2
    double discardedEnergy = 0; // ||M||_F^2 - sum_{i<k'} s_i^2 = ||M - A B||_F^2, clamped >= 0
};

// k' = min(k, m, n), 0 for k <= 0. A^T A = B B^T = diag(s_0 .. s_{k'-1}).
// Numerical rank: s_i <= 1e-12 s_0 counts as zero (for Gram also s_i^2 <= dim * eps * s_0^2,
// what the squared matrix can resolve); such components are exactly zero in A and B.
// Sign convention: each column of A has a non-negative sum (ties, |sum| <= 1e-12 of the
// column's 1-norm: its first entry of largest magnitude is positive), applied to A's column and
// B's row together, so the output does not depend on the solver's internals.
// Zero M (e.g. a constant block after mean subtraction) gives zero A and B and no NaN.
// M with NaN or infinite entries, or whose energy overflows: zero A and B, zero singular values,
// totalEnergy = discardedEnergy = +infinity. Thread-safe; deterministic for the same input.
PcaResult computePca(const Eigen::MatrixXd& M, int k, const PcaOptions& options = {});

} // namespace relume
