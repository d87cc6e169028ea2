// The batched Jacobi PCG on the OpenCL backend: each kernel against Eigen with masks, manufactured solutions whose
// residuals are recomputed on the host, and agreement with the Eigen reference backend.
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include "morphcl/solvers/batched_pcg.hpp"
#include "morphcl/solvers/eigen_backend.hpp"
#include "methods/frame_solve.hpp"
#include "morphcl/runtime/pcg_device.hpp"
#include "test_spd.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

using HostMatrix = OpenclPcgBackend::HostMatrix;
using HostBlock = OpenclPcgBackend::HostBlock;

// Solver tolerance per precision: float cannot reach a residual of 1e-10.
double pcg_tolerance(Precision p) { return p == Precision::f64 ? 1e-10 : 1e-4; }
// The recurrence's residual drifts from the true one by rounding (check.hpp's kTrueResidualMargin covers it).
double true_residual_tolerance(Precision p) { return kTrueResidualMargin * pcg_tolerance(p); }
// Summing in another order changes the iteration at which a column crosses the tolerance by a step or two.
constexpr int kIterationSlack = 2;
// One pass of a kernel rounds once per entry (a CSR row sums a handful of products).
double kernel_tolerance(Precision p) { return p == Precision::f64 ? 1e-13 : 1e-5; }

HostBlock random_block(std::mt19937& rng, Eigen::Index n, Eigen::Index m) { return random_matrix(rng, n, m, -1, 1); }

// The largest over columns of ‖B_j - A X_j‖ / ‖B_j‖, by Eigen's sparse × dense product.
double worst_true_residual(const HostMatrix& A, const HostBlock& B, const HostBlock& X) {
  const Eigen::MatrixXd R = Eigen::MatrixXd(B) - A * Eigen::MatrixXd(X);
  double worst = 0;
  for (Eigen::Index j = 0; j < B.cols(); ++j) worst = std::max(worst, R.col(j).norm() / B.col(j).norm());
  return worst;
}

// The largest over columns of ‖X_j - Y_j‖ as a fraction of solution_difference_bound (check.hpp) for true relative
// residuals of at most rho_x and rho_y: (rho_x + rho_y) ‖B_j‖ / lambda_min(A). At most 1 whenever both residual
// bounds hold; it is the forward error that the residuals leave, whatever the conditioning.
double worst_difference_over_bound(const HostBlock& X, const HostBlock& Y, const HostBlock& B, double rho_x,
                                   double rho_y, double lambda_min) {
  double worst = 0;
  for (Eigen::Index j = 0; j < X.cols(); ++j) {
    const double bound = solution_difference_bound(rho_x * B.col(j).norm(), rho_y * B.col(j).norm(), lambda_min);
    const double difference = (X.col(j) - Y.col(j)).norm();
    worst = std::max(worst, bound > 0 ? difference / bound : (difference > 0 ? HUGE_VAL : 0.0));
  }
  return worst;
}

double max_abs(const Eigen::MatrixXd& M) { return M.size() == 0 ? 0 : M.cwiseAbs().maxCoeff(); }

}  // namespace

TEST_CASE("pcg_device: each operation matches Eigen and leaves masked columns alone", "[kernel][solver]") {
  const unsigned seed = test_seed(601);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const auto layout : {OpenclPcgBackend::Layout::rows, OpenclPcgBackend::Layout::entries}) {
  OpenclPcgBackend device(test_device(), test_device().info().fp64 ? Precision::f64 : Precision::f32, layout);
  const Precision p = device.precision();
  INFO("precision " << device.precision_name() << ", layout "
                    << (layout == OpenclPcgBackend::Layout::rows ? "rows" : "entries"));
  const double tol = kernel_tolerance(p);
  for (int n : {1, 7, 93, 1000}) {
    for (int m : {1, 3, 17}) {
      INFO("n " << n << ", m " << m);
      const HostMatrix A = grid_laplacian(rng, n);
      const HostBlock X = random_block(rng, n, m), Y0 = random_block(rng, n, m);
      OpenclPcgBackend::Mask mask(static_cast<std::size_t>(m), 1);
      // Every third column off (column 0 stays on so m = 1 still checks something).
      for (std::size_t j = 1; j < mask.size(); j += 3) mask[j] = 0;
      const auto dA = device.upload_matrix(A);
      const auto dX = device.upload_block(X);
      const auto expect = [&](const HostBlock& on, const HostBlock& got) {
        for (Eigen::Index j = 0; j < m; ++j) {
          if (mask[static_cast<std::size_t>(j)])
            CHECK(max_abs(got.col(j) - on.col(j)) <= tol * std::max(1.0, max_abs(on.col(j))));
          else
            CHECK(max_abs(got.col(j) - Y0.col(j)) == 0);
        }
      };

      // A block scaled by rows as it is uploaded: diag(s) X, each entry rounded once.
      const Eigen::VectorXd row_scale = Eigen::VectorXd::Random(n).cwiseAbs().array() + 0.5;
      const HostBlock scaled = device.download_block(device.upload_block(X, row_scale));
      CHECK(max_abs(scaled - row_scale.asDiagonal() * X) <= tol * max_abs(row_scale.asDiagonal() * X));
      CHECK_THROWS_AS(device.upload_block(X, Eigen::VectorXd::Ones(n + 1)), Error);

      auto dY = device.upload_block(Y0);
      device.spmm(dA, dX, dY, mask);
      expect(A * Eigen::MatrixXd(X), device.download_block(dY));

      std::vector<double> alpha(static_cast<std::size_t>(m));
      for (auto& a : alpha) a = std::uniform_real_distribution<double>(-2, 2)(rng);
      const Eigen::Map<const Eigen::RowVectorXd> a_row(alpha.data(), m);
      dY = device.upload_block(Y0);
      device.axpy_columns(alpha, dX, dY, mask);
      expect(Y0 + X * a_row.asDiagonal(), device.download_block(dY));

      dY = device.upload_block(Y0);
      device.xpay_columns(dX, alpha, dY, mask);
      expect(X + Y0 * a_row.asDiagonal(), device.download_block(dY));

      const auto dinv = device.inverse_diagonal(dA);
      CHECK(device.first_bad_diagonal(dinv) == -1);
      dY = device.upload_block(Y0);
      device.apply_jacobi(dinv, dX, dY, mask);
      const Eigen::VectorXd d = Eigen::VectorXd(A.diagonal()).cwiseInverse();
      expect(d.asDiagonal() * Eigen::MatrixXd(X), device.download_block(dY));

      dY = device.upload_block(Y0);
      device.copy_columns(dX, dY, mask);
      expect(X, device.download_block(dY));

      dY = device.upload_block(Y0);
      device.zero_columns(dY, mask);
      expect(HostBlock::Zero(n, m), device.download_block(dY));

      const auto dY0 = device.upload_block(Y0);
      std::vector<double> dots;
      device.dots(dX, dY0, dots, mask);
      REQUIRE(dots.size() == static_cast<std::size_t>(m));
      for (Eigen::Index j = 0; j < m; ++j) {
        if (!mask[static_cast<std::size_t>(j)]) continue;
        const double exact = X.col(j).dot(Y0.col(j));
        const double scale = X.col(j).norm() * Y0.col(j).norm();
        CHECK(std::abs(dots[static_cast<std::size_t>(j)] - exact) <= tol * std::max(1.0, scale) * 10);
      }

      // The fused operations against their compositions on the host.
      const HostBlock P = random_block(rng, n, m), Q = random_block(rng, n, m);
      auto dR = device.upload_block(Y0);
      dY = device.upload_block(Y0);
      std::vector<double> sums;
      device.update_solution(alpha, device.upload_block(P), device.upload_block(Q), dY, dR, sums, mask);
      const HostBlock R_expected = Y0 - Q * a_row.asDiagonal();
      expect(Y0 + P * a_row.asDiagonal(), device.download_block(dY));
      expect(R_expected, device.download_block(dR));
      for (Eigen::Index j = 0; j < m; ++j)
        if (mask[static_cast<std::size_t>(j)])
          CHECK(std::abs(sums[static_cast<std::size_t>(j)] - R_expected.col(j).squaredNorm()) <=
                tol * 10 * std::max(1.0, R_expected.col(j).squaredNorm()));

      dY = device.upload_block(Y0);
      device.precondition_dots(dinv, dX, dY, sums, mask);
      const HostBlock Z_expected = d.asDiagonal() * Eigen::MatrixXd(X);
      expect(Z_expected, device.download_block(dY));
      for (Eigen::Index j = 0; j < m; ++j)
        if (mask[static_cast<std::size_t>(j)]) {
          const double exact = X.col(j).dot(Z_expected.col(j));
          CHECK(std::abs(sums[static_cast<std::size_t>(j)] - exact) <= tol * 10 * std::max(1.0, std::abs(exact)));
        }

      // The fused Jacobi operations: the product with its dots, the update with rr and rz, the new direction.
      const auto check_sums = [&](const std::vector<double>& got, const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
        REQUIRE(got.size() == static_cast<std::size_t>(m));
        for (Eigen::Index j = 0; j < m; ++j)
          if (mask[static_cast<std::size_t>(j)]) {
            const double exact = a.col(j).dot(b.col(j));
            CHECK(std::abs(got[static_cast<std::size_t>(j)] - exact) <=
                  tol * 10 * std::max(1.0, a.col(j).norm() * b.col(j).norm()));
          }
      };
      dY = device.upload_block(Y0);
      device.spmm_dots(dA, dX, dY, sums, mask);
      const Eigen::MatrixXd AX = A * Eigen::MatrixXd(X);
      expect(AX, device.download_block(dY));
      check_sums(sums, X, AX);

      dY = device.upload_block(Y0);
      dR = device.upload_block(Y0);
      std::vector<double> rz;
      device.update_precondition(alpha, device.upload_block(P), device.upload_block(Q), dY, dR, dinv, sums, rz, mask);
      expect(Y0 + P * a_row.asDiagonal(), device.download_block(dY));
      expect(R_expected, device.download_block(dR));
      check_sums(sums, R_expected, R_expected);
      check_sums(rz, R_expected, d.asDiagonal() * Eigen::MatrixXd(R_expected));

      dY = device.upload_block(Y0);
      device.precondition_xpay(dinv, dX, alpha, dY, mask);
      expect(d.asDiagonal() * Eigen::MatrixXd(X) + Y0 * a_row.asDiagonal(), device.download_block(dY));
    }
  }
  }
}

TEST_CASE("pcg_device: freed blocks' buffers are reused, zeroed where a block is made, and transfers keep values",
          "[kernel][solver]") {
  const unsigned seed = test_seed(607);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  OpenclPcgBackend device(test_device(), Precision::f32);
  // Rows of whole vectors in the rows layout (17 columns stored as 32 with 16-wide vectors).
  const auto pitch = device.pitch_of(17);
  CHECK(pitch >= 17);
  if (device.layout() == OpenclPcgBackend::Layout::rows)
    CHECK(static_cast<std::size_t>(pitch) * sizeof(float) %
              static_cast<std::size_t>(test_device().info().vector_bytes) ==
          0);
  else
    CHECK(pitch == 17);
  const std::size_t bytes = 93 * static_cast<std::size_t>(pitch) * sizeof(float);
  const std::size_t before = test_device().kept_bytes();
  device.reserve_blocks(93, 17, 3);
  CHECK(test_device().kept_bytes() == before + 3 * bytes);
  {
    // A block as wide or narrower takes a freed buffer (the pool shrinks) and still reads back as written.
    const HostBlock X = random_block(rng, 93, 17);
    const auto dX = device.upload_block(X);
    CHECK(test_device().kept_bytes() == before + 2 * bytes);
    CHECK(max_abs(Eigen::MatrixXd(device.download_block(dX) - X)) <= 1e-7);
    // make_block in a recycled buffer that held X: zeros.
    const HostBlock Y = random_block(rng, 93, 17);
    { const auto dY = device.upload_block(Y); }
    const auto dZ = device.make_block(7, 3);
    CHECK(test_device().kept_bytes() == before + 1 * bytes);
    CHECK(max_abs(Eigen::MatrixXd(device.download_block(dZ))) == 0);
    // A block wider than any freed buffer gets a new one.
    const auto dW = device.make_block(93, pitch + 1);
    CHECK(test_device().kept_bytes() == before + 1 * bytes);
  }
  CHECK(test_device().kept_bytes() >= before + 3 * bytes);
  // Views: a block uploaded from part of a larger matrix (strided rows) and downloaded into one.
  const HostBlock big = random_block(rng, 20, 9);
  const auto d = device.upload_block(big.block(3, 2, 11, 5));
  HostBlock back = HostBlock::Zero(20, 9);
  device.download_into(d, back.block(3, 2, 11, 5));
  CHECK(max_abs(Eigen::MatrixXd(back.block(3, 2, 11, 5) - big.block(3, 2, 11, 5))) <= 1e-7);
  CHECK(max_abs(Eigen::MatrixXd(back.block(0, 0, 3, 9))) == 0);
  HostBlock wrong(11, 4);
  CHECK_THROWS_WITH(device.download_into(d, wrong), Catch::Contains("the block is 11 by 5, the destination 11 by 4"));
}

TEST_CASE("pcg_device: the device keeps freed buffers for later backends until they are released",
          "[kernel][solver]") {
  const unsigned seed = test_seed(608);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Device& dev = test_device();
  dev.release_kept_buffers();
  CHECK(dev.kept_bytes() == 0);
  std::size_t bytes = 0;
  {
    OpenclPcgBackend first(dev, Precision::f32);
    bytes = 1001 * static_cast<std::size_t>(first.pitch_of(17)) * sizeof(float);
    first.reserve_blocks(1001, 17, 2);
    CHECK(dev.kept_bytes() >= 2 * bytes);
  }
  // The backend is gone; its blocks' buffers stay with the device, and the next backend's blocks take them.
  const std::size_t kept = dev.kept_bytes();
  CHECK(kept >= 2 * bytes);
  {
    OpenclPcgBackend second(dev, Precision::f32);
    const HostBlock X = random_block(rng, 1001, 17);
    const auto dX = second.upload_block(X);
    CHECK(dev.kept_bytes() == kept - bytes);
    CHECK(max_abs(Eigen::MatrixXd(second.download_block(dX) - X)) <= 1e-7);
    const auto dZ = second.make_block(1001, 17);  // the other kept buffer, zeroed
    CHECK(dev.kept_bytes() == kept - 2 * bytes);
    CHECK(max_abs(Eigen::MatrixXd(second.download_block(dZ))) == 0);
  }
  CHECK(dev.kept_bytes() >= 2 * bytes);
  dev.release_kept_buffers();
  CHECK(dev.kept_bytes() == 0);
}

TEST_CASE("pcg_device: host blocks made for a CPU device lie in its kept buffers, and go back to them",
          "[kernel][solver]") {
  const unsigned seed = test_seed(609);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(-1, 1);
  const Device& dev = test_device();
  dev.release_kept_buffers();
  constexpr std::size_t n = 100003;
  {
    Space space(dev);
    double* values = space.values(n);
    std::vector<double> expected(n);
    for (std::size_t i = 0; i < n; ++i) values[i] = expected[i] = uniform(rng);
    // A block is a map of the space's front, and a smaller request keeps what the space holds.
    const Space::BlockMap B = space.block(7, 3);
    CHECK(B.data() == values);
    CHECK(space.values(93) == values);
    CHECK(std::equal(expected.begin(), expected.end(), values));
    CHECK(dev.kept_bytes() == 0);  // held by the space
    double* grown = space.values(2 * n);
    for (std::size_t i = 0; i < 2 * n; ++i) grown[i] = static_cast<double>(i);
    CHECK(grown[2 * n - 1] == static_cast<double>(2 * n - 1));
    // The smaller buffer went back when the space grew (on a CPU device; elsewhere the space is host memory).
    CHECK(dev.kept_bytes() >= (dev.is_cpu() ? n * sizeof(double) : 0));
    if (!dev.is_cpu()) CHECK(dev.kept_bytes() == 0);
  }
  if (dev.is_cpu()) {
    const std::size_t kept = dev.kept_bytes();
    CHECK(kept >= 3 * n * sizeof(double));
    // The next space of that size takes the larger buffer back, its pages touched already.
    Space again(dev);
    double* values = again.values(2 * n);
    values[2 * n - 1] = 1;
    CHECK(dev.kept_bytes() <= kept - 2 * n * sizeof(double));
    CHECK(dev.kept_bytes() >= n * sizeof(double));
  } else {
    CHECK(dev.kept_bytes() == 0);  // host memory: nothing for the device to keep
  }
  // A space without a device is host memory.
  Space host;
  double* one = host.values(1);
  one[0] = 7;
  CHECK(host.values(1)[0] == 7);
  dev.release_kept_buffers();
  CHECK(dev.kept_bytes() == 0);
}

TEST_CASE("pcg_device: manufactured solutions, and agreement with the Eigen backend", "[kernel][solver]") {
  const unsigned seed = test_seed(602);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const auto layout : {OpenclPcgBackend::Layout::rows, OpenclPcgBackend::Layout::entries}) {
  OpenclPcgBackend device(test_device(), test_device().info().fp64 ? Precision::f64 : Precision::f32, layout);
  EigenBackend reference;
  const Precision p = device.precision();
  INFO("precision " << device.precision_name() << ", layout "
                    << (layout == OpenclPcgBackend::Layout::rows ? "rows" : "entries"));
  for (int n : {1, 7, 93, 1000, 100003}) {
    // The largest size in the default layout of a CPU device only: it alone takes most of the time.
    if (n > 1000 && layout != OpenclPcgBackend::Layout::rows) continue;
    const HostMatrix A = grid_laplacian(rng, n);
    const auto dA = device.upload_matrix(A);
    const double lambda_min = smallest_eigenvalue(A);
    INFO("lambda_min " << lambda_min);
    REQUIRE(lambda_min > 0);
    for (int m : {1, 3, 17}) {
      // The largest size only with a shape's few coordinates: it alone takes most of the time.
      if (n > 1000 && m != 3) continue;
      INFO("n " << n << ", m " << m);
      const HostBlock X_true = random_block(rng, n, m);
      const HostBlock B = A * Eigen::MatrixXd(X_true);
      PcgOptions options;
      options.tolerance = pcg_tolerance(p);
      options.max_iterations = 5000;

      auto dX = device.make_block(n, m);
      const auto t0 = std::chrono::steady_clock::now();
      const PcgResult on_device = batched_pcg(device, dA, device.upload_block(B), dX, options);
      const auto t1 = std::chrono::steady_clock::now();
      const HostBlock X = device.download_block(dX);
      HostBlock X_eigen = HostBlock::Zero(n, m);
      const auto t2 = std::chrono::steady_clock::now();
      const PcgResult on_host = batched_pcg(reference, A, B, X_eigen, options);
      const auto t3 = std::chrono::steady_clock::now();
      const auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
      if (n == 100003)
        WARN("n " << n << ", m " << m << " (" << device.precision_name() << "): device " << on_device.iterations
                  << " iterations in " << ms(t0, t1) << " ms, Eigen " << on_host.iterations << " iterations in "
                  << ms(t2, t3) << " ms");
      INFO("iterations: device " << on_device.iterations << ", Eigen " << on_host.iterations);

      for (const auto& c : on_device.columns) {
        CHECK(c.status == PcgStatus::converged);
        CHECK(c.relative_residual <= options.tolerance);
      }
      CHECK(on_device.spmm_count == on_device.iterations + 1);
      const double residual = worst_true_residual(A, B, X);
      INFO("worst true residual " << residual);
      CHECK(residual <= true_residual_tolerance(p));
      for (std::size_t j = 0; j < static_cast<std::size_t>(m); ++j)
        CHECK(std::abs(on_device.columns[j].iterations - on_host.columns[j].iterations) <= kIterationSlack);
      const double eigen_residual = worst_true_residual(A, B, X_eigen);
      INFO("Eigen's worst true residual " << eigen_residual);
      CHECK(eigen_residual <= true_residual_tolerance(p));
      const double difference = worst_difference_over_bound(X, X_eigen, B, true_residual_tolerance(p),
                                                            true_residual_tolerance(p), lambda_min);
      INFO("worst device-versus-Eigen difference, as a fraction of its bound " << difference);
      CHECK(difference <= 1);
    }
  }
  }
}

TEST_CASE("pcg_device: a zero right-hand side gives exactly zero, and a bad diagonal stops at once",
          "[kernel][solver]") {
  const unsigned seed = test_seed(603);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  OpenclPcgBackend device(test_device());
  const int n = 93, m = 3;
  HostMatrix A = grid_laplacian(rng, n);
  HostBlock B = A * Eigen::MatrixXd(random_block(rng, n, m));
  B.col(1).setZero();
  PcgOptions options;
  options.tolerance = pcg_tolerance(device.precision());
  auto dX = device.upload_block(random_block(rng, n, m));
  const PcgResult r = batched_pcg(device, device.upload_matrix(A), device.upload_block(B), dX, options);
  CHECK(r.columns[0].status == PcgStatus::converged);
  CHECK(r.columns[1].status == PcgStatus::zero_rhs);
  CHECK(r.columns[2].status == PcgStatus::converged);
  CHECK(max_abs(device.download_block(dX).col(1)) == 0);

  A.coeffRef(40, 40) = -A.coeff(40, 40);
  B = A * Eigen::MatrixXd(random_block(rng, n, m));
  auto dX2 = device.make_block(n, m);
  const PcgResult bad = batched_pcg(device, device.upload_matrix(A), device.upload_block(B), dX2, options);
  for (const auto& c : bad.columns) {
    CHECK(c.status == PcgStatus::breakdown);
    CHECK(c.iterations == 0);
    CHECK(c.reason.find("diagonal entry 40") != std::string::npos);
  }
}

TEST_CASE("pcg_device: the float backend solves to a float tolerance", "[kernel][solver]") {
  const unsigned seed = test_seed(604);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  OpenclPcgBackend device(test_device(), Precision::f32);
  CHECK(device.precision_name() == "float");
  for (int n : {7, 93, 1000}) {
    for (int m : {1, 3, 17}) {
      INFO("n " << n << ", m " << m);
      const HostMatrix A = grid_laplacian(rng, n);
      const double lambda_min = smallest_eigenvalue(A);
      INFO("lambda_min " << lambda_min);
      REQUIRE(lambda_min > 0);
      const HostBlock X_true = random_block(rng, n, m);
      const HostBlock B = A * Eigen::MatrixXd(X_true);
      PcgOptions options;
      options.tolerance = pcg_tolerance(Precision::f32);
      auto dX = device.make_block(n, m);
      const PcgResult r = batched_pcg(device, device.upload_matrix(A), device.upload_block(B), dX, options);
      INFO("iterations " << r.iterations);
      CHECK(r.all_converged());
      const HostBlock X = device.download_block(dX);
      const double residual = worst_true_residual(A, B, X);
      INFO("worst true residual " << residual);
      CHECK(residual <= true_residual_tolerance(Precision::f32));
      // X_true's own residual is the rounding of B = A X_true in double, within kDoubleTolerance.
      const double difference = worst_difference_over_bound(X, X_true, B, true_residual_tolerance(Precision::f32),
                                                            kDoubleTolerance, lambda_min);
      INFO("worst forward error, as a fraction of its bound " << difference);
      CHECK(difference <= 1);
    }
  }
}
