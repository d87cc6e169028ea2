// The batched Jacobi PCG on its Eigen reference backend: manufactured solutions whose residuals the tests recompute,
// per-column independence, warm starts, breakdowns, the preconditioner's effect, and shape errors.
#include <Eigen/Cholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "morphcl/solvers/batched_pcg.hpp"
#include "morphcl/solvers/eigen_backend.hpp"
#include "morphcl/solvers/ldlt_solve.hpp"
#include "morphcl/solvers/reorder.hpp"
#include "test_spd.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

using Matrix = EigenBackend::Matrix;
using Block = EigenBackend::Block;

// What the solver is asked for: relative residual per column.
constexpr double kSolveTol = 1e-10;
// The recurrence's residual drifts from the true one by rounding (about cond · eps); a tenfold margin covers it.
constexpr double kTrueResidualTol = 10 * kSolveTol;
// Forward error on the ill-conditioned grids: cond reaches about 1e4 there, so cond · kTrueResidualTol is 1e-5.
constexpr double kLooseForwardError = 1e-5;
// Solving a column inside a block or alone takes the same arithmetic, up to the order of threaded partial sums.
constexpr double kIndependence = 1e-12;

Block random_block(std::mt19937& rng, Eigen::Index n, Eigen::Index m) { return random_matrix(rng, n, m, -1, 1); }

// Column j's true relative residual ‖B_j - A X_j‖ / ‖B_j‖, by Eigen's own sparse × dense product.
std::vector<double> true_residuals(const Matrix& A, const Block& B, const Block& X) {
  const Eigen::MatrixXd R = Eigen::MatrixXd(B) - A * Eigen::MatrixXd(X);
  std::vector<double> out;
  for (Eigen::Index j = 0; j < B.cols(); ++j) {
    const double b = B.col(j).norm();
    out.push_back(b == 0 ? R.col(j).norm() : R.col(j).norm() / b);
  }
  return out;
}

struct Worst {
  double value = 0;
  Eigen::Index column = -1;
};

Worst worst_of(const std::vector<double>& v) {
  Worst w;
  for (std::size_t j = 0; j < v.size(); ++j)
    if (w.column < 0 || !(v[j] <= w.value)) w = {v[j], static_cast<Eigen::Index>(j)};
  return w;
}

std::vector<double> relative_errors(const Block& X, const Eigen::MatrixXd& X_true) {
  std::vector<double> out;
  for (Eigen::Index j = 0; j < X.cols(); ++j) {
    const double t = X_true.col(j).norm();
    const double e = (Eigen::MatrixXd(X.col(j)) - X_true.col(j)).norm();
    out.push_back(t == 0 ? e : e / t);
  }
  return out;
}

// Gershgorin bounds of an SPD matrix's spectrum give an upper bound on its condition number.
double gershgorin_condition(const Matrix& A) {
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (Eigen::Index i = 0; i < A.outerSize(); ++i) {
    double diag = 0, off = 0;
    for (Matrix::InnerIterator it(A, i); it; ++it) {
      if (it.col() == i)
        diag += it.value();
      else
        off += std::abs(it.value());
    }
    lo = std::min(lo, diag - off);
    hi = std::max(hi, diag + off);
  }
  return lo > 0 ? hi / lo : std::numeric_limits<double>::infinity();
}

int total_iterations(const PcgResult& r) {
  int s = 0;
  for (const auto& c : r.columns) s += c.iterations;
  return s;
}

}  // namespace

TEST_CASE("batched_pcg: manufactured solutions for every size and column count", "[solver]") {
  const unsigned seed = test_seed(501);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  EigenBackend backend;
  for (int n : {1, 7, 93, 1000, 100003}) {
    const Matrix A = grid_laplacian(rng, n);
    for (int m : {1, 3, 17, 192}) {
      if (n > 1000 && m > 3) continue;
      INFO("n " << n << ", m " << m);
      const Eigen::MatrixXd X_true = random_block(rng, n, m);
      const Block B = A * X_true;
      Block X = Block::Zero(n, m);
      PcgOptions options;
      options.tolerance = kSolveTol;
      options.max_iterations = 5000;
      const PcgResult result = batched_pcg(backend, A, B, X, options);
      INFO("iterations " << result.iterations << ", products " << result.spmm_count);
      for (const auto& c : result.columns) {
        CHECK(c.status == PcgStatus::converged);
        CHECK(c.relative_residual <= kSolveTol);
      }
      CHECK(result.spmm_count == result.iterations + 1);
      const Worst residual = worst_of(true_residuals(A, B, X));
      INFO("worst true residual " << residual.value << " in column " << residual.column);
      CHECK(residual.value <= kTrueResidualTol);
      const Worst error = worst_of(relative_errors(X, X_true));
      INFO("worst forward error " << error.value << " in column " << error.column);
      CHECK(error.value <= kLooseForwardError);
      if (n <= 1000) {
        const Eigen::MatrixXd X_direct = ldlt_solve(A, B);
        const Worst direct = worst_of(relative_errors(X, X_direct));
        INFO("worst distance to LDLT " << direct.value << " in column " << direct.column);
        CHECK(direct.value <= kLooseForwardError);
      }
    }
  }
}

TEST_CASE("batched_pcg: well-conditioned systems give x_true within cond times the residual", "[solver]") {
  const unsigned seed = test_seed(502);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  EigenBackend backend;
  for (int n : {7, 93, 1000}) {
    INFO("n " << n);
    Matrix I(n, n);
    I.setIdentity();
    const Matrix A = grid_laplacian(rng, n) + Matrix(4.0 * I);
    const double cond = gershgorin_condition(A);
    INFO("Gershgorin condition bound " << cond);
    REQUIRE(cond < 10);
    const Eigen::MatrixXd X_true = random_block(rng, n, 17);
    const Block B = A * X_true;
    Block X = Block::Zero(n, 17);
    PcgOptions options;
    options.tolerance = kSolveTol;
    const PcgResult result = batched_pcg(backend, A, B, X, options);
    CHECK(result.all_converged());
    const Worst residual = worst_of(true_residuals(A, B, X));
    CHECK(residual.value <= kTrueResidualTol);
    const Worst error = worst_of(relative_errors(X, X_true));
    INFO("worst forward error " << error.value << " in column " << error.column);
    CHECK(error.value <= cond * kTrueResidualTol);
  }
}

TEST_CASE("batched_pcg: columns are independent, zero and huge columns included", "[solver]") {
  const unsigned seed = test_seed(503);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  EigenBackend backend;
  const int n = 1000, m = 17;
  const Matrix A = grid_laplacian(rng, n);
  const Eigen::MatrixXd X_true = random_block(rng, n, m);
  Block B = A * X_true;
  const Eigen::Index zero = 5, huge = 9;
  B.col(zero).setZero();
  B.col(huge) = 1e12 * B.col(0);
  PcgOptions options;
  options.tolerance = kSolveTol;
  // A nonzero guess in the zero column must still come back as exactly zero.
  Block X = random_block(rng, n, m);
  X.col(huge) = 1e12 * X.col(0);
  const Block X0 = X;
  const PcgResult block = batched_pcg(backend, A, B, X, options);

  CHECK(block.columns[zero].status == PcgStatus::zero_rhs);
  CHECK(block.columns[zero].iterations == 0);
  CHECK(X.col(zero).cwiseAbs().maxCoeff() == 0);
  CHECK(block.columns[huge].status == PcgStatus::converged);
  CHECK(block.columns[huge].iterations == block.columns[0].iterations);
  CHECK((X.col(huge) - 1e12 * X.col(0)).norm() <= kIndependence * X.col(huge).norm());
  // The zero column left the products at once, so fewer columns than products times m were multiplied.
  CHECK(block.spmm_columns < block.spmm_count * m);

  double worst = 0;
  Eigen::Index worst_column = -1;
  for (Eigen::Index j = 0; j < m; ++j) {
    Block bj = B.col(j), xj = X0.col(j);
    const PcgResult alone = batched_pcg(backend, A, bj, xj, options);
    CHECK(alone.columns[0].status == block.columns[static_cast<std::size_t>(j)].status);
    CHECK(alone.columns[0].iterations == block.columns[static_cast<std::size_t>(j)].iterations);
    const double scale = std::max(xj.norm(), std::numeric_limits<double>::min());
    const double d = (Eigen::VectorXd(X.col(j)) - Eigen::VectorXd(xj.col(0))).norm() / scale;
    if (d > worst || worst_column < 0) worst = d, worst_column = j;
  }
  INFO("worst block-versus-alone difference " << worst << " in column " << worst_column);
  CHECK(worst <= kIndependence);
  const Worst residual = worst_of(true_residuals(A, B, X));
  CHECK(residual.value <= kTrueResidualTol);
}

TEST_CASE("batched_pcg: warm starts", "[solver]") {
  const unsigned seed = test_seed(504);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  EigenBackend backend;
  const int n = 1000, m = 3;
  const Matrix A = grid_laplacian(rng, n);
  const Eigen::MatrixXd X_true = random_block(rng, n, m);
  const Block B = A * X_true;
  PcgOptions options;
  options.tolerance = kSolveTol;

  Block X = X_true;
  const PcgResult exact = batched_pcg(backend, A, B, X, options);
  CHECK(exact.all_converged());
  CHECK(exact.iterations == 0);
  CHECK(exact.spmm_count == 1);

  Block X_cold = Block::Zero(n, m);
  const PcgResult cold = batched_pcg(backend, A, B, X_cold, options);
  Block X_warm = X_true + 0.01 * Eigen::MatrixXd(X_true.cwiseProduct(random_block(rng, n, m)));
  const PcgResult warm = batched_pcg(backend, A, B, X_warm, options);
  INFO("cold " << cold.iterations << " iterations, warm " << warm.iterations);
  CHECK(cold.all_converged());
  CHECK(warm.all_converged());
  for (std::size_t j = 0; j < static_cast<std::size_t>(m); ++j)
    CHECK(warm.columns[j].iterations < cold.columns[j].iterations);
  CHECK(worst_of(true_residuals(A, B, X_warm)).value <= kTrueResidualTol);
}

TEST_CASE("batched_pcg: a zero start declared as such takes B as its first residual, one product fewer, the same "
          "iterates", "[solver]") {
  const unsigned seed = test_seed(505);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  EigenBackend backend;
  for (const int n : {1, 7, 93, 1000})
    for (const int m : {1, 3, 17}) {
      INFO("n " << n << ", m " << m);
      const Matrix A = grid_laplacian(rng, n);
      Block B = A * random_block(rng, n, m);
      if (m > 1) B.col(1).setZero();  // a zero column stays zero_rhs
      PcgOptions options;
      options.tolerance = kSolveTol;
      Block X_plain = Block::Zero(n, m), X_declared = Block::Zero(n, m);
      const PcgResult plain = batched_pcg(backend, A, B, X_plain, options);
      options.zero_start = true;
      const PcgResult declared = batched_pcg(backend, A, B, X_declared, options);
      CHECK(declared.all_converged());
      CHECK(declared.spmm_count == plain.spmm_count - 1);
      for (std::size_t j = 0; j < static_cast<std::size_t>(m); ++j) {
        CHECK(declared.columns[j].status == plain.columns[j].status);
        CHECK(std::abs(declared.columns[j].iterations - plain.columns[j].iterations) <= 1);
      }
      CHECK((X_declared - X_plain).cwiseAbs().maxCoeff() <= 1e-6 * (1 + X_plain.cwiseAbs().maxCoeff()));
      CHECK(worst_of(true_residuals(A, B, X_declared)).value <= kTrueResidualTol);
    }
}

TEST_CASE("batched_pcg: a singular Laplacian with right-hand sides in its range still converges", "[solver]") {
  const unsigned seed = test_seed(511);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  EigenBackend backend;
  const int n = 1000, m = 3;
  // Without anchors K is only semi-definite, but CG never leaves the range when b is in it.
  const Matrix L = grid_laplacian(rng, n, false);
  const Block B = L * random_block(rng, n, m);
  Block X = Block::Zero(n, m);
  PcgOptions options;
  options.tolerance = kSolveTol;
  const PcgResult r = batched_pcg(backend, L, B, X, options);
  INFO("iterations " << r.iterations);
  CHECK(r.all_converged());
  CHECK(worst_of(true_residuals(L, B, X)).value <= kTrueResidualTol);
}

TEST_CASE("batched_pcg: matrices that are not SPD and data that is not finite break down with a reason", "[solver]") {
  const unsigned seed = test_seed(505);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  EigenBackend backend;
  const int n = 93, m = 3;
  PcgOptions options;
  options.tolerance = kSolveTol;
  const auto failed_loudly = [](const PcgColumnResult& c) {
    INFO("status " << to_string(c.status) << ": " << c.reason);
    CHECK((c.status == PcgStatus::breakdown || c.status == PcgStatus::stagnated));
    CHECK(!c.reason.empty());
  };

  SECTION("a singular Laplacian and a right-hand side outside its range") {
    const Matrix L = grid_laplacian(rng, n, false);
    // A random block has a nonzero mean per column: a component along the null vector of ones.
    const Block B = random_block(rng, n, m) + Block::Constant(n, m, 0.5);
    Block X = Block::Zero(n, m);
    const PcgResult r = batched_pcg(backend, L, B, X, options);
    for (const auto& c : r.columns) failed_loudly(c);
  }
  SECTION("a negative diagonal entry, with Jacobi: stopped before the first iteration") {
    Matrix A = grid_laplacian(rng, n);
    A.coeffRef(40, 40) = -A.coeff(40, 40);
    const Block B = random_block(rng, n, m);
    Block X = Block::Zero(n, m);
    const PcgResult r = batched_pcg(backend, A, B, X, options);
    for (const auto& c : r.columns) {
      failed_loudly(c);
      CHECK(c.iterations == 0);
      CHECK(c.reason.find("diagonal entry 40") != std::string::npos);
    }
  }
  SECTION("a negative diagonal entry, without a preconditioner: p^T A p turns negative") {
    Matrix A = grid_laplacian(rng, n);
    A.coeffRef(40, 40) = -A.coeff(40, 40);
    const Block B = random_block(rng, n, m);
    Block X = Block::Zero(n, m);
    options.jacobi = false;
    const PcgResult r = batched_pcg(backend, A, B, X, options);
    for (const auto& c : r.columns) failed_loudly(c);
  }
  SECTION("NaN and Inf in the right-hand side break only their columns") {
    const Matrix A = grid_laplacian(rng, n);
    Block B = A * random_block(rng, n, m);
    B(7, 0) = std::numeric_limits<double>::quiet_NaN();
    B(8, 2) = std::numeric_limits<double>::infinity();
    Block X = Block::Zero(n, m);
    const PcgResult r = batched_pcg(backend, A, B, X, options);
    failed_loudly(r.columns[0]);
    CHECK(r.columns[0].status == PcgStatus::breakdown);
    CHECK(r.columns[1].status == PcgStatus::converged);
    failed_loudly(r.columns[2]);
  }
  SECTION("NaN in the initial guess") {
    const Matrix A = grid_laplacian(rng, n);
    const Block B = A * random_block(rng, n, m);
    Block X = Block::Zero(n, m);
    X(3, 1) = std::numeric_limits<double>::quiet_NaN();
    const PcgResult r = batched_pcg(backend, A, B, X, options);
    failed_loudly(r.columns[1]);
    CHECK(r.columns[0].status == PcgStatus::converged);
    CHECK(r.columns[2].status == PcgStatus::converged);
  }
}

TEST_CASE("batched_pcg: Jacobi preconditioning fixes a badly scaled diagonal", "[solver]") {
  const unsigned seed = test_seed(506);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  EigenBackend backend;
  const int n = 1000, m = 3;
  // S K S with S spanning six decades: the same graph, rows scaled far apart.
  const Matrix K = grid_laplacian(rng, n);
  std::uniform_real_distribution<double> decade(-3, 3);
  Eigen::VectorXd s(n);
  for (int i = 0; i < n; ++i) s(i) = std::pow(10.0, decade(rng));
  const Matrix A = s.asDiagonal() * K * s.asDiagonal();
  const Eigen::MatrixXd X_true = random_block(rng, n, m);
  const Block B = A * X_true;
  PcgOptions options;
  options.tolerance = 1e-8;
  options.max_iterations = 3000;

  Block X_jacobi = Block::Zero(n, m);
  const PcgResult jacobi = batched_pcg(backend, A, B, X_jacobi, options);
  options.jacobi = false;
  Block X_plain = Block::Zero(n, m);
  const PcgResult plain = batched_pcg(backend, A, B, X_plain, options);
  INFO("Jacobi " << jacobi.iterations << " iterations, plain " << plain.iterations << " ("
                 << to_string(plain.columns[0].status) << ")");
  CHECK(jacobi.all_converged());
  CHECK(worst_of(true_residuals(A, B, X_jacobi)).value <= 10 * options.tolerance);
  CHECK(2 * total_iterations(jacobi) < total_iterations(plain));
}

namespace {

// The reference backend without its fused operations: the solver must compose them from the primitives.
class PrimitiveBackend : private EigenBackend {
 public:
  using EigenBackend::apply_jacobi;
  using EigenBackend::axpy_columns;
  using EigenBackend::Block;
  using EigenBackend::cols;
  using EigenBackend::Columns;
  using EigenBackend::copy_columns;
  using EigenBackend::dots;
  using EigenBackend::EigenBackend;
  using EigenBackend::first_bad_diagonal;
  using EigenBackend::Index;
  using EigenBackend::inverse_diagonal;
  using EigenBackend::make_block;
  using EigenBackend::scratch_block;
  using EigenBackend::Mask;
  using EigenBackend::Matrix;
  using EigenBackend::residual;
  using EigenBackend::rows;
  using EigenBackend::spmm;
  using EigenBackend::Vector;
  using EigenBackend::xpay_columns;
  using EigenBackend::zero_columns;
};
static_assert(pcg_ops::HasSpmmDots<EigenBackend>::value && pcg_ops::HasUpdateSolution<EigenBackend>::value &&
              pcg_ops::HasPreconditionDots<EigenBackend>::value);
static_assert(!pcg_ops::HasSpmmDots<PrimitiveBackend>::value && !pcg_ops::HasUpdateSolution<PrimitiveBackend>::value &&
              !pcg_ops::HasPreconditionDots<PrimitiveBackend>::value);

}  // namespace

TEST_CASE("batched_pcg: fused operations agree with their composition from primitives", "[solver]") {
  const unsigned seed = test_seed(509);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int threads : {1, 2}) {
    INFO("threads " << threads);
    EigenBackend fused(threads);
    PrimitiveBackend primitive(threads);
    // 4000 rows by 64 columns are enough work for the backend to start its threads.
    const int n = 4000, m = 64;
    const Matrix A = grid_laplacian(rng, n);
    Block B = A * random_block(rng, n, m);
    B.col(3).setZero();
    for (bool jacobi : {true, false}) {
      INFO("jacobi " << jacobi);
      PcgOptions options;
      options.tolerance = kSolveTol;
      options.jacobi = jacobi;
      Block X_fused = Block::Zero(n, m), X_primitive = Block::Zero(n, m);
      const PcgResult a = batched_pcg(fused, A, B, X_fused, options);
      const PcgResult b = batched_pcg(primitive, A, B, X_primitive, options);
      CHECK(a.all_converged());
      CHECK(a.spmm_count == b.spmm_count);
      CHECK(a.spmm_columns == b.spmm_columns);
      for (std::size_t j = 0; j < static_cast<std::size_t>(m); ++j)
        CHECK(a.columns[j].iterations == b.columns[j].iterations);
      const double d = (X_fused - X_primitive).norm() / X_primitive.norm();
      CHECK(d <= kIndependence);
    }
  }
}

TEST_CASE("batched_pcg: the iteration limit stops with an honest residual", "[solver]") {
  const unsigned seed = test_seed(510);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  EigenBackend backend;
  const int n = 1000, m = 3;
  const Matrix A = grid_laplacian(rng, n);
  const Block B = A * random_block(rng, n, m);
  Block X = Block::Zero(n, m);
  PcgOptions options;
  options.tolerance = kSolveTol;
  options.max_iterations = 5;
  const PcgResult r = batched_pcg(backend, A, B, X, options);
  CHECK(r.iterations == 5);
  CHECK(r.spmm_count == 6);
  const auto recomputed = true_residuals(A, B, X);
  for (std::size_t j = 0; j < static_cast<std::size_t>(m); ++j) {
    CHECK(r.columns[j].status == PcgStatus::max_iterations);
    CHECK(r.columns[j].iterations == 5);
    CHECK(r.columns[j].relative_residual > kSolveTol);
    // After five iterations the recurrence has not drifted: it is the true residual to many digits.
    CHECK(std::abs(r.columns[j].relative_residual - recomputed[j]) <= 1e-10 * recomputed[j]);
  }
}

TEST_CASE("batched_pcg: shapes that do not correspond are errors", "[solver]") {
  EigenBackend backend;
  const unsigned seed = test_seed(507);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Matrix A = grid_laplacian(rng, 7);
  Block B = Block::Ones(7, 3), X_rows = Block::Zero(6, 3), X_cols = Block::Zero(7, 2);
  require_error([&] { batched_pcg(backend, A, B, X_rows); }, Exit::data, {"batched_pcg", "X is 6 by 3"});
  require_error([&] { batched_pcg(backend, A, B, X_cols); }, Exit::data, {"batched_pcg", "X is 7 by 2"});
  Matrix R(7, 5);
  Block X = Block::Zero(7, 3);
  require_error([&] { batched_pcg(backend, R, B, X); }, Exit::data, {"not square"});
  PcgOptions bad;
  bad.tolerance = -1;
  require_error([&] { batched_pcg(backend, A, B, X, bad); }, Exit::usage, {"tolerance"});
}

TEST_CASE("batched_pcg: n = 100003, m = 3 from zero and from 1% off", "[solver][slow]") {
  const unsigned seed = test_seed(508);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  EigenBackend backend;
  const int n = 100003, m = 3;
  const Matrix A = grid_laplacian(rng, n);
  const Eigen::MatrixXd X_true = random_block(rng, n, m);
  const Block B = A * X_true;
  PcgOptions options;
  options.tolerance = 1e-6;
  Block X = Block::Zero(n, m);
  const PcgResult cold = batched_pcg(backend, A, B, X, options);
  Block X_warm = X_true + 0.01 * Eigen::MatrixXd(X_true.cwiseProduct(random_block(rng, n, m)));
  const PcgResult warm = batched_pcg(backend, A, B, X_warm, options);
  INFO("cold " << cold.iterations << ", warm " << warm.iterations);
  CHECK(cold.all_converged());
  CHECK(warm.all_converged());
  CHECK(warm.iterations < cold.iterations);
  CHECK(worst_of(true_residuals(A, B, X)).value <= 10 * options.tolerance);
  CHECK(worst_of(true_residuals(A, B, X_warm)).value <= 10 * options.tolerance);
}

namespace {
// A with its unknowns in a random order.
template <class Matrix>
Eigen::SparseMatrix<double, Eigen::RowMajor> shuffled(std::mt19937& rng, const Matrix& A) {
  const int n = static_cast<int>(A.rows());
  std::vector<int> shuffle(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) shuffle[static_cast<std::size_t>(i)] = i;
  std::shuffle(shuffle.begin(), shuffle.end(), rng);
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> scramble(n);
  for (int i = 0; i < n; ++i) scramble.indices()(i) = shuffle[static_cast<std::size_t>(i)];
  Eigen::SparseMatrix<double, Eigen::RowMajor> S;
  S = A.twistedBy(scramble);
  S.makeCompressed();
  return S;
}

// Reverse Cuthill-McKee as the textbook states it: adjacency lists, the start of each part a vertex of least degree
// (ties by index), each vertex's unseen neighbours appended in order of degree (ties as listed), then reversed.
std::vector<int> textbook_rcm(const Eigen::SparseMatrix<double, Eigen::RowMajor>& A) {
  const int n = static_cast<int>(A.rows());
  std::vector<std::vector<int>> adjacent(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(A, i); it; ++it)
      if (it.col() != i) adjacent[static_cast<std::size_t>(i)].push_back(static_cast<int>(it.col()));
  const auto degree = [&](int v) { return adjacent[static_cast<std::size_t>(v)].size(); };
  std::vector<int> starts(static_cast<std::size_t>(n));
  for (int v = 0; v < n; ++v) starts[static_cast<std::size_t>(v)] = v;
  std::stable_sort(starts.begin(), starts.end(), [&](int a, int b) { return degree(a) < degree(b); });
  std::vector<bool> seen(static_cast<std::size_t>(n), false);
  std::vector<int> order;
  for (const int s : starts) {
    if (seen[static_cast<std::size_t>(s)]) continue;
    seen[static_cast<std::size_t>(s)] = true;
    std::size_t head = order.size();
    order.push_back(s);
    for (; head < order.size(); ++head) {
      std::vector<int> next;
      for (const int u : adjacent[static_cast<std::size_t>(order[head])])
        if (!seen[static_cast<std::size_t>(u)]) {
          seen[static_cast<std::size_t>(u)] = true;
          next.push_back(u);
        }
      std::stable_sort(next.begin(), next.end(), [&](int a, int b) { return degree(a) < degree(b); });
      order.insert(order.end(), next.begin(), next.end());
    }
  }
  std::reverse(order.begin(), order.end());
  return order;
}
}  // namespace

TEST_CASE("reorder: reverse Cuthill-McKee gives the textbook order", "[solver][reorder]") {
  const unsigned seed = test_seed(72);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int n : {1, 7, 93, 100003}) {
    INFO("n " << n);
    const Eigen::SparseMatrix<double, Eigen::RowMajor> S = shuffled(rng, grid_laplacian(rng, n));
    const std::vector<int> order = reverse_cuthill_mckee(S);
    CHECK(order == textbook_rcm(S));
    // Two parts (the grid twice, the copy's unknowns interleaved with the first's): each numbered in turn.
    std::vector<Eigen::Triplet<double>> entries;
    for (int i = 0; i < n; ++i)
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(S, i); it; ++it) {
        entries.emplace_back(2 * i, 2 * static_cast<int>(it.col()), it.value());
        entries.emplace_back(2 * i + 1, 2 * static_cast<int>(it.col()) + 1, it.value());
      }
    Eigen::SparseMatrix<double, Eigen::RowMajor> twice(2 * n, 2 * n);
    twice.setFromTriplets(entries.begin(), entries.end());
    CHECK(reverse_cuthill_mckee(twice) == textbook_rcm(twice));
  }
}

TEST_CASE("reorder: reverse Cuthill-McKee is a permutation that narrows a shuffled grid and keeps the solution",
          "[solver][reorder]") {
  const unsigned seed = test_seed(71);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int n : {1, 7, 93, 10000}) {
    // Shuffle the unknowns: a random numbering has a bandwidth of about n.
    const Eigen::SparseMatrix<double, Eigen::RowMajor> S = shuffled(rng, grid_laplacian(rng, n));
    const std::vector<int> order = reverse_cuthill_mckee(S);
    std::vector<int> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    for (int i = 0; i < n; ++i) REQUIRE(sorted[static_cast<std::size_t>(i)] == i);
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> to_new(n);
    for (int k = 0; k < n; ++k) to_new.indices()(order[static_cast<std::size_t>(k)]) = k;
    Eigen::SparseMatrix<double, Eigen::RowMajor> R;
    R = S.twistedBy(to_new);
    INFO("n " << n << ": bandwidth " << bandwidth(S) << " shuffled, " << bandwidth(R) << " renumbered");
    // A grid (with a few random long edges, see test_spd.hpp) renumbered is far narrower than shuffled.
    if (n >= 10000) CHECK(4 * bandwidth(R) <= bandwidth(S));
    // The renumbered system has the renumbered solution (dense solves: small sizes only).
    if (n <= 93) {
      const Eigen::VectorXd b = random_matrix(rng, n, 1, -1, 1);
      const Eigen::VectorXd x = Eigen::MatrixXd(S).ldlt().solve(b);
      const Eigen::VectorXd y = Eigen::MatrixXd(R).ldlt().solve(to_new * b);
      CHECK((y - to_new * x).norm() <= 1e-10 * std::max(1.0, x.norm()));
    }
  }
}
