#include "relume/pca.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <thread>
#include <vector>

using namespace relume;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

const PcaSolver kSolvers[] = {PcaSolver::Exact, PcaSolver::Gram, PcaSolver::Randomized};

PcaOptions withSolver(PcaSolver s) {
    PcaOptions o;
    o.solver = s;
    return o;
}

// Uniform [-1, 1] entries from mt19937_64, whose output sequence the standard fixes.
MatrixXd uniformMatrix(int rows, int cols, std::mt19937_64& rng) {
    MatrixXd X(rows, cols);
    for (int j = 0; j < cols; ++j)
        for (int i = 0; i < rows; ++i)
            X(i, j) = static_cast<double>(rng() >> 11) * 0x1.0p-52 - 1.0;
    return X;
}

// Sum_j sigma_j x_j y_j^T with sigma_j = decay^j, plus uniform noise of the given amplitude.
MatrixXd lowRankPlusNoise(int m, int n, int rank, double decay, double noise, uint64_t seed) {
    std::mt19937_64 rng(seed);
    MatrixXd X = uniformMatrix(m, rank, rng);
    MatrixXd Y = uniformMatrix(n, rank, rng);
    VectorXd sigma(rank);
    for (int j = 0; j < rank; ++j)
        sigma(j) = std::pow(decay, j);
    MatrixXd M = X * sigma.asDiagonal() * Y.transpose();
    if (noise > 0)
        M += noise * uniformMatrix(m, n, rng);
    return M;
}

double residual(const MatrixXd& M, const PcaResult& r) {
    return (M - r.A * r.B).squaredNorm();
}

bool finite(const PcaResult& r) {
    return r.A.allFinite() && r.B.allFinite() && r.singular.allFinite() &&
           std::isfinite(r.totalEnergy) && std::isfinite(r.discardedEnergy);
}

void expectEnergyConsistent(const MatrixXd& M, const PcaResult& r, const char* what) {
    ASSERT_TRUE(finite(r)) << what;
    EXPECT_NEAR(r.totalEnergy, M.squaredNorm(), 1e-12 * M.squaredNorm()) << what;
    EXPECT_NEAR(residual(M, r), r.discardedEnergy, 1e-6 * r.discardedEnergy + 1e-13 * r.totalEnergy)
        << what;
}

} // namespace

TEST(PcaSolverName, RoundTripsAndRejectsUnknown) {
    for (PcaSolver s : kSolvers) {
        PcaSolver parsed = PcaSolver::Exact;
        ASSERT_TRUE(parsePcaSolver(pcaSolverName(s), parsed));
        EXPECT_EQ(parsed, s);
    }
    EXPECT_STREQ(pcaSolverName(PcaSolver::Randomized), "randomized");
    PcaSolver untouched = PcaSolver::Gram;
    EXPECT_FALSE(parsePcaSolver("fast", untouched));
    EXPECT_FALSE(parsePcaSolver("", untouched));
    EXPECT_EQ(untouched, PcaSolver::Gram);
}

TEST(Pca, ReconstructionErrorEqualsDiscardedEnergy) {
    const MatrixXd tall = lowRankPlusNoise(120, 40, 12, 0.7, 1e-3, 1);
    const MatrixXd wide = lowRankPlusNoise(30, 90, 12, 0.7, 1e-3, 2);
    for (PcaSolver s : kSolvers) {
        for (const MatrixXd* M : {&tall, &wide}) {
            for (int k : {1, 5, 9}) {
                const PcaResult r = computePca(*M, k, withSolver(s));
                const std::string what = std::string(pcaSolverName(s)) + " k=" + std::to_string(k) +
                                         " rows=" + std::to_string(M->rows());
                ASSERT_EQ(r.A.rows(), M->rows());
                ASSERT_EQ(r.A.cols(), k);
                ASSERT_EQ(r.B.rows(), k);
                ASSERT_EQ(r.B.cols(), M->cols());
                expectEnergyConsistent(*M, r, what.c_str());
                EXPECT_GT(r.discardedEnergy, 0) << what; // noise keeps the tail non-zero
                EXPECT_LT(r.discardedEnergy, r.totalEnergy) << what;
            }
        }
    }
}

TEST(Pca, FactorsAreOrthogonalWithSingularValuesOnTheDiagonals) {
    const MatrixXd M = lowRankPlusNoise(80, 60, 10, 0.6, 1e-2, 3);
    for (PcaSolver s : kSolvers) {
        const PcaResult r = computePca(M, 6, withSolver(s));
        ASSERT_GE(r.singular.size(), 6) << pcaSolverName(s);
        const MatrixXd ata = r.A.transpose() * r.A;
        const MatrixXd bbt = r.B * r.B.transpose();
        const double s0 = r.singular(0);
        for (int i = 0; i < 6; ++i) {
            EXPECT_NEAR(ata(i, i), r.singular(i), 1e-10 * s0) << pcaSolverName(s);
            EXPECT_NEAR(bbt(i, i), r.singular(i), 1e-10 * s0) << pcaSolverName(s);
            for (int j = 0; j < 6; ++j) {
                if (i == j)
                    continue;
                EXPECT_NEAR(ata(i, j), 0, 1e-10 * s0) << pcaSolverName(s) << " " << i << j;
                EXPECT_NEAR(bbt(i, j), 0, 1e-10 * s0) << pcaSolverName(s) << " " << i << j;
            }
        }
        for (int i = 1; i < r.singular.size(); ++i)
            EXPECT_LE(r.singular(i), r.singular(i - 1)) << pcaSolverName(s);
    }
}

TEST(Pca, SolversAgreeOnADecayingSpectrum) {
    const MatrixXd M = lowRankPlusNoise(150, 100, 40, 0.6, 1e-4, 4);
    const int k = 9;
    const PcaResult exact = computePca(M, k, withSolver(PcaSolver::Exact));
    const PcaResult gram = computePca(M, k, withSolver(PcaSolver::Gram));
    const PcaResult rnd = computePca(M, k, withSolver(PcaSolver::Randomized));
    ASSERT_EQ(exact.singular.size(), 100);
    ASSERT_EQ(gram.singular.size(), 100);
    ASSERT_GE(rnd.singular.size(), k);
    const double s0 = exact.singular(0);
    for (int i = 0; i < k; ++i) {
        EXPECT_NEAR(gram.singular(i), exact.singular(i), 1e-10 * s0) << i;
        EXPECT_NEAR(rnd.singular(i), exact.singular(i), 1e-6 * exact.singular(i)) << i;
    }
    // Same factors, not only the same values: the sign rule removes the solvers' freedom.
    EXPECT_LT((gram.A - exact.A).norm(), 1e-7 * exact.A.norm());
    EXPECT_LT((gram.B - exact.B).norm(), 1e-7 * exact.B.norm());
    EXPECT_LT((rnd.A - exact.A).norm(), 1e-4 * exact.A.norm());
    EXPECT_LT((rnd.B - exact.B).norm(), 1e-4 * exact.B.norm());
    // Exact is optimal; the others lose at most a hair of captured energy.
    EXPECT_NEAR(gram.discardedEnergy, exact.discardedEnergy, 1e-8 * exact.discardedEnergy);
    EXPECT_GE(rnd.discardedEnergy, exact.discardedEnergy * (1 - 1e-9));
    EXPECT_LE(rnd.discardedEnergy, exact.discardedEnergy * 1.001);
}

TEST(Pca, RandomizedWithoutPowerIterationsStillConsistent) {
    const MatrixXd M = lowRankPlusNoise(90, 70, 30, 0.8, 1e-2, 5);
    PcaOptions o = withSolver(PcaSolver::Randomized);
    o.powerIterations = 0;
    o.oversampling = 0;
    const PcaResult r = computePca(M, 5, o);
    expectEnergyConsistent(M, r, "q=0 p=0");
    const PcaResult exact = computePca(M, 5, withSolver(PcaSolver::Exact));
    EXPECT_GE(r.discardedEnergy, exact.discardedEnergy * (1 - 1e-9));
    o.powerIterations = -3; // clamped, not a crash or a hang
    o.oversampling = -7;
    expectEnergyConsistent(M, computePca(M, 5, o), "negative options");
}

TEST(Pca, ColumnSumsOfAAreNonNegative) {
    for (uint64_t seed = 10; seed < 16; ++seed) {
        const MatrixXd M = lowRankPlusNoise(50, 40, 8, 0.7, 1e-2, seed);
        for (PcaSolver s : kSolvers) {
            const PcaResult r = computePca(M, 8, withSolver(s));
            for (int j = 0; j < r.A.cols(); ++j)
                EXPECT_GE(r.A.col(j).sum(), 0) << pcaSolverName(s) << " seed " << seed;
        }
    }
}

TEST(Pca, SignTieMakesTheLargestEntryPositive) {
    // u sums to zero, so the sign is decided by its largest entry (index 1).
    VectorXd u(3), v(5);
    u << 1, -2, 1;
    v << 0.5, -1, 2, 0.25, 1;
    const MatrixXd M = u * v.transpose();
    for (PcaSolver s : kSolvers) {
        const PcaResult r = computePca(M, 1, withSolver(s));
        ASSERT_TRUE(finite(r));
        EXPECT_GT(r.A(1, 0), 0) << pcaSolverName(s);
        EXPECT_LT((r.A * r.B - M).norm(), 1e-12 * M.norm()) << pcaSolverName(s);
        // Flipping the input flips B, not A.
        const PcaResult flipped = computePca(-M, 1, withSolver(s));
        EXPECT_GT(flipped.A(1, 0), 0) << pcaSolverName(s);
        EXPECT_LT((flipped.B + r.B).norm(), 1e-12 * r.B.norm()) << pcaSolverName(s);
    }
}

TEST(Pca, RankOneGivesExactZerosBeyondTheRank) {
    std::mt19937_64 rng(20);
    const MatrixXd M = uniformMatrix(40, 1, rng) * uniformMatrix(1, 30, rng);
    for (PcaSolver s : kSolvers) {
        const PcaResult r = computePca(M, 4, withSolver(s));
        ASSERT_TRUE(finite(r)) << pcaSolverName(s);
        EXPECT_GT(r.A.col(0).norm(), 0) << pcaSolverName(s);
        for (int j = 1; j < 4; ++j) {
            EXPECT_TRUE((r.A.col(j).array() == 0).all()) << pcaSolverName(s) << " col " << j;
            EXPECT_TRUE((r.B.row(j).array() == 0).all()) << pcaSolverName(s) << " row " << j;
            EXPECT_EQ(r.singular(j), 0) << pcaSolverName(s);
        }
        EXPECT_LT((M - r.A * r.B).norm(), 1e-12 * M.norm()) << pcaSolverName(s);
        EXPECT_LE(r.discardedEnergy, 1e-13 * r.totalEnergy) << pcaSolverName(s);
    }
}

TEST(Pca, KBeyondRankKeepsOnlyTheRank) {
    const MatrixXd M = lowRankPlusNoise(40, 30, 3, 0.5, 0, 21);
    for (PcaSolver s : kSolvers) {
        const PcaResult r = computePca(M, 10, withSolver(s));
        ASSERT_EQ(r.A.cols(), 10);
        ASSERT_TRUE(finite(r));
        for (int j = 0; j < 3; ++j)
            EXPECT_GT(r.singular(j), 0) << pcaSolverName(s);
        for (int j = 3; j < 10; ++j) {
            EXPECT_TRUE((r.A.col(j).array() == 0).all()) << pcaSolverName(s) << " col " << j;
            EXPECT_TRUE((r.B.row(j).array() == 0).all()) << pcaSolverName(s) << " row " << j;
        }
        EXPECT_LT((M - r.A * r.B).norm(), 1e-12 * M.norm()) << pcaSolverName(s);
    }
}

TEST(Pca, KBeyondTheSmallerDimensionIsClamped) {
    const MatrixXd wide = lowRankPlusNoise(6, 20, 6, 0.8, 1e-2, 22);
    const MatrixXd tall = wide.transpose();
    for (PcaSolver s : kSolvers) {
        const PcaResult w = computePca(wide, 9, withSolver(s));
        EXPECT_EQ(w.A.rows(), 6);
        EXPECT_EQ(w.A.cols(), 6);
        EXPECT_EQ(w.B.rows(), 6);
        EXPECT_EQ(w.B.cols(), 20);
        expectEnergyConsistent(wide, w, pcaSolverName(s));
        EXPECT_LE(w.discardedEnergy, 1e-13 * w.totalEnergy) << pcaSolverName(s);
        const PcaResult t = computePca(tall, 9, withSolver(s));
        EXPECT_EQ(t.A.rows(), 20);
        EXPECT_EQ(t.A.cols(), 6);
        EXPECT_EQ(t.B.cols(), 6);
        EXPECT_LT((tall - t.A * t.B).norm(), 1e-12 * tall.norm()) << pcaSolverName(s);
    }
}

TEST(Pca, SingleRowAndSingleColumn) {
    std::mt19937_64 rng(23);
    const MatrixXd row = uniformMatrix(1, 50, rng);
    const MatrixXd col = uniformMatrix(50, 1, rng);
    for (PcaSolver s : kSolvers) {
        for (const MatrixXd* M : {&row, &col}) {
            const PcaResult r = computePca(*M, 4, withSolver(s));
            ASSERT_EQ(r.A.cols(), 1);
            ASSERT_EQ(r.B.rows(), 1);
            ASSERT_TRUE(finite(r));
            EXPECT_NEAR(r.singular(0), M->norm(), 1e-12 * M->norm()) << pcaSolverName(s);
            EXPECT_LT((*M - r.A * r.B).norm(), 1e-12 * M->norm()) << pcaSolverName(s);
            EXPECT_GE(r.A.sum(), 0) << pcaSolverName(s);
        }
    }
}

TEST(Pca, ZeroMatrixGivesZeroFactors) {
    const MatrixXd M = MatrixXd::Zero(12, 8);
    for (PcaSolver s : kSolvers) {
        const PcaResult r = computePca(M, 3, withSolver(s));
        ASSERT_TRUE(finite(r));
        EXPECT_EQ(r.A.rows(), 12);
        EXPECT_EQ(r.A.cols(), 3);
        EXPECT_TRUE((r.A.array() == 0).all());
        EXPECT_TRUE((r.B.array() == 0).all());
        EXPECT_TRUE((r.singular.array() == 0).all());
        EXPECT_EQ(r.totalEnergy, 0);
        EXPECT_EQ(r.discardedEnergy, 0);
    }
}

TEST(Pca, EmptyMatrixAndNonPositiveK) {
    const MatrixXd M = lowRankPlusNoise(10, 8, 3, 0.5, 1e-2, 24);
    for (PcaSolver s : kSolvers) {
        for (int k : {0, -2}) {
            const PcaResult r = computePca(M, k, withSolver(s));
            EXPECT_EQ(r.A.rows(), 10);
            EXPECT_EQ(r.A.cols(), 0);
            EXPECT_EQ(r.B.cols(), 8);
            EXPECT_DOUBLE_EQ(r.discardedEnergy, r.totalEnergy);
        }
        const PcaResult e = computePca(MatrixXd(0, 5), 3, withSolver(s));
        EXPECT_EQ(e.A.size(), 0);
        EXPECT_EQ(e.B.cols(), 5);
        EXPECT_EQ(e.totalEnergy, 0);
    }
}

TEST(Pca, NonFiniteInputGivesZeroFactorsAndInfiniteEnergy) {
    MatrixXd M = lowRankPlusNoise(10, 8, 3, 0.5, 1e-2, 25);
    M(3, 4) = std::nan("");
    MatrixXd huge = MatrixXd::Constant(4, 4, 1e200); // finite entries, energy overflows
    for (PcaSolver s : kSolvers) {
        for (const MatrixXd* X : {&M, &huge}) {
            const PcaResult r = computePca(*X, 2, withSolver(s));
            EXPECT_TRUE(r.A.allFinite() && r.B.allFinite() && r.singular.allFinite());
            EXPECT_TRUE((r.A.array() == 0).all());
            EXPECT_TRUE(std::isinf(r.totalEnergy));
            EXPECT_TRUE(std::isinf(r.discardedEnergy));
        }
    }
}

TEST(Pca, IllConditionedInputHasNoNaN) {
    // Singular values from 1 down to 1e-18: Gram squares them below double precision.
    const MatrixXd M = lowRankPlusNoise(60, 40, 40, 0.35, 0, 26);
    for (PcaSolver s : kSolvers) {
        const PcaResult r = computePca(M, 16, withSolver(s));
        expectEnergyConsistent(M, r, pcaSolverName(s));
        for (int i = 1; i < r.singular.size(); ++i)
            EXPECT_LE(r.singular(i), r.singular(i - 1)) << pcaSolverName(s);
    }
}

TEST(Pca, DeterministicAndThreadSafe) {
    const MatrixXd M = lowRankPlusNoise(200, 150, 20, 0.8, 1e-3, 27);
    for (PcaSolver s : kSolvers) {
        const PcaResult first = computePca(M, 9, withSolver(s));
        std::vector<PcaResult> results(4);
        std::vector<std::thread> threads;
        for (auto& out : results)
            threads.emplace_back([&M, &out, s] { out = computePca(M, 9, withSolver(s)); });
        for (auto& t : threads)
            t.join();
        for (const PcaResult& r : results) {
            EXPECT_TRUE(r.A == first.A) << pcaSolverName(s);
            EXPECT_TRUE(r.B == first.B) << pcaSolverName(s);
            EXPECT_TRUE(r.singular == first.singular) << pcaSolverName(s);
            EXPECT_EQ(r.discardedEnergy, first.discardedEnergy) << pcaSolverName(s);
        }
    }
}

TEST(Pca, RandomizedDependsOnlyOnInputAndSeed) {
    const MatrixXd M = lowRankPlusNoise(100, 80, 30, 0.9, 1e-2, 28);
    PcaOptions a = withSolver(PcaSolver::Randomized);
    PcaOptions b = a;
    b.seed = a.seed + 1;
    const PcaResult ra = computePca(M, 9, a);
    const PcaResult rb = computePca(M, 9, b);
    EXPECT_TRUE(computePca(M, 9, a).A == ra.A);
    EXPECT_FALSE(rb.A == ra.A); // a different seed draws different test vectors
    EXPECT_NEAR(rb.discardedEnergy, ra.discardedEnergy, 1e-2 * ra.discardedEnergy);
}
