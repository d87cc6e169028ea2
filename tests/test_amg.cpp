// The smoothed-aggregation hierarchy and its V-cycle on the Eigen reference backend: what the setup must produce
// (prolongators that reproduce constants, symmetric positive semidefinite coarse operators), a symmetric
// preconditioner, and iteration counts that do not grow with the mesh.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "morphcl/solvers/amg.hpp"
#include "morphcl/solvers/batched_pcg.hpp"
#include "morphcl/check.hpp"
#include "morphcl/solvers/eigen_backend.hpp"
#include "test_amg_systems.hpp"
#include "test_spd.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

using Matrix = EigenBackend::Matrix;
using Block = EigenBackend::Block;

// One product of sparse rows sums a handful of terms: double rounds it to a few ulps.
constexpr double kRounding = 1e-12;
// What the goal of the solver issue asks of a zero-start AMG-PCG to 1e-5, whatever the size.
constexpr int kMaxColdIterations = 25;

}  // namespace

TEST_CASE("amg: every prolongator reproduces its near-null vector where A annihilates it, the constant first",
          "[amg]") {
  for (const int side : {20, 40, 90}) {
    INFO("grid " << side << " by " << side << " with one anchor");
    const Matrix A = one_anchor_grid(side);
    const AmgHierarchy h = amg_setup(A);
    REQUIRE(h.n_levels() >= 2);
    for (int l = 0; l + 1 < h.n_levels(); ++l) {
      const AmgLevel& level = h.levels[static_cast<std::size_t>(l)];
      INFO("level " << l);
      const Eigen::Index nc = level.P.cols();
      REQUIRE(static_cast<Eigen::Index>(level.aggregate.size()) == level.A.rows());
      // The near-null vector b: the constant on the finest level, then the aggregates' norms of the level above.
      const Eigen::VectorXd& b = level.near_null;
      REQUIRE(b.size() == level.A.rows());
      if (l == 0) CHECK((b.array() == 1.0).all());
      // The tentative prolongator's column k is b on aggregate k over its norm: c_k = |b on aggregate k| maps to b.
      Eigen::VectorXd c = Eigen::VectorXd::Zero(nc);
      for (Eigen::Index i = 0; i < b.size(); ++i) c(level.aggregate[static_cast<std::size_t>(i)]) += b(i) * b(i);
      c = c.cwiseSqrt();
      CHECK((c - h.levels[static_cast<std::size_t>(l + 1)].near_null).norm() <= kRounding * c.norm());
      const Eigen::VectorXd Pc = level.P * c;
      // The Jacobi smoothing keeps b exactly where (A b)_i = 0 (on the finest level: rows away from the anchor).
      const Eigen::VectorXd Ab = level.A * b;
      int interior = 0;
      for (Eigen::Index i = 0; i < level.A.rows(); ++i) {
        if (std::abs(Ab(i)) > kRounding * level.A.coeff(i, i) * b.cwiseAbs().maxCoeff()) continue;
        ++interior;
        CHECK(std::abs(Pc(i) - b(i)) <= 1e-10 * std::abs(b(i)));
      }
      CHECK(interior > 0);
      // R is P's transpose.
      CHECK((Matrix(level.P.transpose()) - level.R).norm() == 0);
    }
  }
}

TEST_CASE("amg: every prolongator is its tentative one after one damped Jacobi step, entry for entry", "[amg]") {
  const unsigned seed = test_seed(931);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  // A grid with one anchor, and a scaled system whose near-null vector is not the constant.
  for (const int side : {7, 40, 90}) {
    const Matrix A = one_anchor_grid(side);
    std::uniform_real_distribution<double> unit(0.5, 2.0);
    Eigen::VectorXd s(A.rows());
    for (Eigen::Index i = 0; i < s.size(); ++i) s(i) = unit(rng);
    const Matrix S = Matrix(s.asDiagonal() * A * s.asDiagonal());
    for (const bool scaled : {false, true}) {
      INFO("grid " << side << (scaled ? ", scaled" : ""));
      const AmgOptions options;
      const AmgHierarchy h = scaled ? amg_setup(S, options, s.cwiseInverse()) : amg_setup(A, options);
      for (int l = 0; l + 1 < h.n_levels(); ++l) {
        INFO("level " << l);
        const AmgLevel& level = h.levels[static_cast<std::size_t>(l)];
        const Eigen::Index n = level.A.rows(), nc = level.P.cols();
        // T: the near-null vector on each aggregate over its norm there.
        Eigen::VectorXd norm2 = Eigen::VectorXd::Zero(nc);
        for (Eigen::Index i = 0; i < n; ++i)
          norm2(level.aggregate[static_cast<std::size_t>(i)]) += level.near_null(i) * level.near_null(i);
        std::vector<Eigen::Triplet<double>> entries;
        for (Eigen::Index i = 0; i < n; ++i) {
          const int a = level.aggregate[static_cast<std::size_t>(i)];
          entries.emplace_back(static_cast<int>(i), a, level.near_null(i) / std::sqrt(norm2(a)));
        }
        Matrix T(n, nc);
        T.setFromTriplets(entries.begin(), entries.end());
        const Eigen::VectorXd scale = options.prolongator_weight / level.rho * level.A.diagonal().cwiseInverse();
        const Matrix expected = Matrix(T - Matrix(scale.asDiagonal() * Matrix(level.A * T)));
        CHECK((Matrix(level.P - expected)).norm() <= kRounding * expected.norm());
        // No stored zeros.
        int zeros = 0;
        for (Eigen::Index k = 0; k < level.P.nonZeros(); ++k) zeros += level.P.valuePtr()[k] == 0;
        CHECK(zeros == 0);
      }
    }
  }
}

TEST_CASE("amg: coarse operators are symmetric and positive semidefinite, and coarsening shrinks", "[amg]") {
  const unsigned seed = test_seed(901);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const Matrix& A : {grid_laplacian(rng, 1500), one_anchor_grid(40)}) {
    const AmgHierarchy h = amg_setup(A);
    INFO(h.describe());
    CHECK(h.n_levels() >= 2);
    CHECK(h.levels.back().A.rows() <= AmgOptions{}.coarse_rows);
    CHECK(h.operator_complexity() < 2.0);
    for (int l = 1; l < h.n_levels(); ++l) {
      const Eigen::MatrixXd Ac(h.levels[static_cast<std::size_t>(l)].A);
      INFO("level " << l << ": " << Ac.rows() << " rows");
      CHECK(Ac.rows() < h.levels[static_cast<std::size_t>(l - 1)].A.rows());
      CHECK((Ac - Ac.transpose()).cwiseAbs().maxCoeff() == 0);
      const Eigen::VectorXd lambda = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Ac).eigenvalues();
      CHECK(lambda.minCoeff() >= -kRounding * lambda.maxCoeff());
    }
  }
}

TEST_CASE("amg: the V-cycle is a symmetric positive definite operator", "[amg]") {
  const unsigned seed = test_seed(902);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const int sweeps : {1, 2}) {
    INFO("sweeps " << sweeps);
    const Matrix A = one_anchor_grid(50);
    AmgOptions options;
    options.sweeps = sweeps;
    const AmgHierarchy h = amg_setup(A, options);
    EigenBackend backend(1);
    AmgPreconditioner<EigenBackend> M(backend, h, options);
    const Eigen::Index n = A.rows(), m = 5;
    const Block X = random_matrix(rng, n, m, -1, 1), Y = random_matrix(rng, n, m, -1, 1);
    Block MX = backend.make_block(n, m), MY = backend.make_block(n, m);
    const EigenBackend::Mask all(static_cast<std::size_t>(m), 1);
    M.apply(X, MX, all);
    M.apply(Y, MY, all);
    for (Eigen::Index j = 0; j < m; ++j) {
      const double xy = X.col(j).dot(MY.col(j)), yx = Y.col(j).dot(MX.col(j));
      const double scale = std::sqrt(X.col(j).dot(MX.col(j)) * Y.col(j).dot(MY.col(j)));
      // xᵀ M⁻¹ y = yᵀ M⁻¹ x to rounding, relative to the M⁻¹-norms of x and y.
      CHECK(std::abs(xy - yx) <= 1e-10 * scale);
      CHECK(X.col(j).dot(MX.col(j)) > 0);
    }
  }
}

TEST_CASE("amg: zero-start AMG-PCG needs at most 25 iterations at every size, one anchor included", "[amg][solver]") {
  const unsigned seed = test_seed(903);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  std::vector<std::pair<std::string, Matrix>> systems;
  for (const int side : {16, 45, 130, 260}) systems.emplace_back("one-anchor grid " + std::to_string(side), one_anchor_grid(side));
  for (const int n : {500, 5000, 50000}) systems.emplace_back("weighted grid " + std::to_string(n), grid_laplacian(rng, n));
  int previous = 0;
  for (const auto& [name, A] : systems) {
    const AmgHierarchy h = amg_setup(A);
    INFO(name << ": " << h.describe());
    EigenBackend backend(2);
    AmgPreconditioner<EigenBackend> M(backend, h);
    const Eigen::Index m = 3;
    const Block B = random_matrix(rng, A.rows(), m, -1, 1);
    Block X = backend.make_block(A.rows(), m);
    PcgOptions options;
    options.tolerance = 1e-5;
    const PcgResult r = batched_pcg(backend, A, B, X, options, &M);
    CHECK(r.all_converged());
    CHECK(r.iterations <= kMaxColdIterations);
    UNSCOPED_INFO(name << ": " << r.iterations << " iterations");
    // Independent of the solver's recurrence: the residual recomputed.
    for (Eigen::Index j = 0; j < m; ++j)
      CHECK((B.col(j) - A * X.col(j)).norm() <= kTrueResidualMargin * 1e-5 * B.col(j).norm());
    previous = std::max(previous, r.iterations);
  }
  INFO("the most iterations: " << previous);
  CHECK(previous > 0);
}

TEST_CASE("amg: AMG-PCG and Jacobi-PCG reach the same solution", "[amg][solver]") {
  const unsigned seed = test_seed(904);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Matrix A = grid_laplacian(rng, 3000);
  const AmgHierarchy h = amg_setup(A);
  EigenBackend backend(1);
  AmgPreconditioner<EigenBackend> M(backend, h);
  const Block B = random_matrix(rng, A.rows(), 4, -1, 1);
  Block X1 = backend.make_block(A.rows(), 4), X2 = X1;
  PcgOptions options;
  options.tolerance = 1e-10;
  const PcgResult amg = batched_pcg(backend, A, B, X1, options, &M);
  const PcgResult jacobi = batched_pcg(backend, A, B, X2, options);
  REQUIRE(amg.all_converged());
  REQUIRE(jacobi.all_converged());
  CHECK(amg.iterations * 4 < jacobi.iterations);
  const double lambda_min = smallest_eigenvalue(A);
  for (Eigen::Index j = 0; j < 4; ++j)
    CHECK((X1.col(j) - X2.col(j)).norm() <=
          solution_difference_bound(kTrueResidualMargin * 1e-10 * B.col(j).norm(),
                                    kTrueResidualMargin * 1e-10 * B.col(j).norm(), lambda_min));
}

namespace {

// A hierarchy of one level (the system factored) is an exact preconditioner: PCG to 1e-10 in one iteration.
void check_one_exact_level(const Matrix& A, const AmgOptions& options = {}) {
  const AmgHierarchy h = amg_setup(A, options);
  CHECK(h.n_levels() == 1);
  EigenBackend backend(1);
  AmgPreconditioner<EigenBackend> M(backend, h, options);
  Block B = Block::Ones(A.rows(), 3), X = backend.make_block(A.rows(), 3);
  PcgOptions pcg;
  pcg.tolerance = 1e-10;
  const PcgResult r = batched_pcg(backend, A, B, X, pcg, &M);
  CHECK(r.all_converged());
  CHECK(r.iterations <= 1);
}

}  // namespace

TEST_CASE("amg: a system at most coarse_rows is solved exactly, in one iteration", "[amg][solver]") {
  for (const int side : {1, 2, 7, 17}) {
    INFO("side " << side);
    check_one_exact_level(side == 1 ? Matrix(Eigen::MatrixXd::Identity(1, 1).sparseView()) : one_anchor_grid(side));
  }
}

TEST_CASE("amg: a level aggregation cannot shrink is factored sparsely and solved exactly", "[amg][solver]") {
  // Under a strength of 10 no connection is strong, so nothing aggregates and the system itself is the coarsest
  // level: 1 599 rows, past the dense factor's 1 000 (a dense factor of a 26 000-row level took gigabytes).
  AmgOptions options;
  options.strength = 10;
  const Matrix A = one_anchor_grid(40);
  REQUIRE(A.rows() > 1000);
  check_one_exact_level(A, options);
  // Indefinite with a positive diagonal (600 blocks [1 -2; -2 1], eigenvalues -1 and 3): refused there too.
  std::vector<Eigen::Triplet<double>> entries;
  for (int k = 0; k < 600; ++k) {
    entries.emplace_back(2 * k, 2 * k, 1.0);
    entries.emplace_back(2 * k + 1, 2 * k + 1, 1.0);
    entries.emplace_back(2 * k, 2 * k + 1, -2.0);
    entries.emplace_back(2 * k + 1, 2 * k, -2.0);
  }
  Matrix C(1200, 1200);
  C.setFromTriplets(entries.begin(), entries.end());
  require_error([&] { amg_setup(C, options); }, Exit::software, {"1200 rows", "not positive definite"});
}

TEST_CASE("amg: a matrix that is not SPD is refused with its reason", "[amg]") {
  Matrix A(3, 3);
  A.insert(0, 0) = 1;
  A.insert(1, 1) = -2;
  A.insert(2, 2) = 1;
  require_error([&] { amg_setup(A); }, Exit::data, {"diagonal entry 1", "not SPD"});
  require_error([&] { amg_setup(Matrix(3, 2)); }, Exit::data, {"not square"});
}

TEST_CASE("amg: a diagonally scaled system keeps its iteration count with the scaled near-null vector",
          "[amg][solver]") {
  const unsigned seed = test_seed(905);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Matrix K = one_anchor_grid(130);
  // S K S with S spread over six orders of magnitude: the near-null vector of S K S is S^-1 1.
  Eigen::VectorXd s(K.rows());
  std::uniform_real_distribution<double> exponent(-3, 3);
  for (Eigen::Index i = 0; i < s.size(); ++i) s(i) = std::pow(10.0, exponent(rng));
  const Matrix A = s.asDiagonal() * K * s.asDiagonal();
  const AmgHierarchy h = amg_setup(A, AmgOptions{}, s.cwiseInverse());
  INFO(h.describe());
  EigenBackend backend(2);
  AmgPreconditioner<EigenBackend> M(backend, h);
  const Block B = random_matrix(rng, A.rows(), 3, -1, 1);
  Block X = backend.make_block(A.rows(), 3);
  PcgOptions options;
  options.tolerance = 1e-5;
  const PcgResult r = batched_pcg(backend, A, B, X, options, &M);
  INFO(r.iterations << " iterations");
  CHECK(r.all_converged());
  CHECK(r.iterations <= kMaxColdIterations);
  require_error([&] { amg_setup(A, AmgOptions{}, Eigen::VectorXd::Ones(3)); }, Exit::data, {"near-null vector"});
}
