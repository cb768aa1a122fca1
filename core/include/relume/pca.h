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

struct PcaOptions {
    PcaSolver solver = PcaSolver::Randomized;
    int oversampling = 8;   // randomized only
    int powerIterations = 2; // randomized only
    uint64_t seed = 0x5eed; // randomized only: the output is a function of the input and seed
};

struct PcaResult {
    Eigen::MatrixXd A; // m x k' (k' = min(k, rank-limited size); columns beyond the rank are 0)
    Eigen::MatrixXd B; // k' x n
    Eigen::VectorXd singular;  // the leading singular values found (>= k' of them), descending
    double totalEnergy = 0;    // ||M||_F^2
    double discardedEnergy = 0; // ||M||_F^2 - sum_{i<k'} s_i^2, clamped to >= 0
};

// k' = min(k, m, n). Sign convention: each column of A has a non-negative sum (ties: its entry
// of largest magnitude is positive), so the output does not depend on the solver's internals.
// Constant or zero M gives zero A and B and no NaN.
PcaResult computePca(const Eigen::MatrixXd& M, int k, const PcaOptions& options = {});

} // namespace relume
