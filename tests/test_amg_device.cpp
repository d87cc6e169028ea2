// The V-cycle on the OpenCL backend against the same cycle on the Eigen reference backend, in both layouts, and
// AMG-PCG solves on the device whose residuals are recomputed on the host in double.
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "morphcl/solvers/amg.hpp"
#include "morphcl/solvers/batched_pcg.hpp"
#include "morphcl/check.hpp"
#include "morphcl/solvers/eigen_backend.hpp"
#include "morphcl/runtime/pcg_device.hpp"
#include "test_amg_systems.hpp"
#include "test_spd.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

using Layout = OpenclPcgBackend::Layout;

const char* layout_name(Layout l) { return l == Layout::rows ? "rows" : "entries"; }
const char* precision_name(Precision p) { return p == Precision::f64 ? "double" : "float"; }

// m columns, every third one off (column 0 on).
EigenBackend::Mask every_third_off(int m) {
  EigenBackend::Mask mask(static_cast<std::size_t>(m), 1);
  for (std::size_t j = 1; j < mask.size(); j += 3) mask[j] = 0;
  return mask;
}

// A V-cycle is a few dozen sparse products deep; each rounds once per entry in the device precision, and the
// coarse correction amplifies that by at most cond(A_c) of a well-conditioned system.
double cycle_tolerance(Precision p) { return p == Precision::f64 ? 1e-11 : 2e-4; }

std::vector<Precision> precisions() {
  std::vector<Precision> p{Precision::f32};
  if (test_device().info().fp64) p.push_back(Precision::f64);
  return p;
}

}  // namespace

TEST_CASE("amg_device: the device V-cycle equals the host V-cycle on random blocks", "[amg][kernel]") {
  const unsigned seed = test_seed(911);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const int n : {1, 7, 93, 100003}) {
    const auto A = grid_laplacian(rng, n);
    AmgOptions options;
    options.coarse_rows = n < 1000 ? 4 : 300;  // several levels even for the small systems
    const AmgHierarchy h = amg_setup(A, options);
    for (const int m : {1, 3, 17}) {
      const EigenBackend::Block R = random_matrix(rng, n, m, -1, 1);
      EigenBackend host(2);
      AmgPreconditioner<EigenBackend> reference(host, h, options);
      EigenBackend::Block expected = host.make_block(n, m);
      const EigenBackend::Mask mask = every_third_off(m);
      reference.apply(R, expected, mask);
      const double scale = std::max(1e-300, expected.cwiseAbs().maxCoeff());
      for (const Precision p : precisions())
        for (const Layout layout : {Layout::rows, Layout::entries}) {
          INFO("n " << n << ", m " << m << ", " << precision_name(p) << ", layout "
                    << layout_name(layout) << ", " << h.describe());
          OpenclPcgBackend device(test_device(), p, layout);
          AmgPreconditioner<OpenclPcgBackend> M(device, h, options);
          auto z = device.make_block(n, m);
          M.apply(device.upload_block(R), z, mask);
          // Twice: the blocks kept between calls must not carry anything over.
          M.apply(device.upload_block(R), z, mask);
          const auto got = device.download_block(z);
          double worst = 0;
          for (Eigen::Index j = 0; j < m; ++j)
            if (mask[static_cast<std::size_t>(j)])
              worst = std::max(worst, (got.col(j) - expected.col(j)).cwiseAbs().maxCoeff());
          CHECK(worst <= cycle_tolerance(p) * scale);
        }
    }
  }
}

TEST_CASE("amg_device: AMG-PCG on the device solves a one-anchor grid in few iterations", "[amg][solver]") {
  const unsigned seed = test_seed(912);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const auto A = one_anchor_grid(160);
  const AmgHierarchy h = amg_setup(A);
  const Eigen::Index n = A.rows();
  for (const Precision p : precisions())
    for (const Layout layout : {Layout::rows, Layout::entries}) {
      // Float's rounding floor on this system lies near 1e-5 (see arap_device.cpp): ask for 1e-4 there.
      const double tolerance = p == Precision::f64 ? 1e-8 : 1e-4;
      INFO(precision_name(p) << ", layout " << layout_name(layout) << ", "
                                                       << h.describe() << ", tolerance " << tolerance);
      OpenclPcgBackend device(test_device(), p, layout);
      AmgPreconditioner<OpenclPcgBackend> M(device, h);
      const Eigen::MatrixXd X_true = random_matrix(rng, n, 17, -1, 1);
      const OpenclPcgBackend::HostBlock B = A * X_true;
      auto x = device.make_block(n, 17);
      PcgOptions options;
      options.tolerance = tolerance;
      const PcgResult r = batched_pcg(device, device.upload_matrix(A), device.upload_block(B), x, options, &M);
      CHECK(r.all_converged());
      CHECK(r.iterations <= 25);
      const auto X = device.download_block(x);
      for (Eigen::Index j = 0; j < 17; ++j)
        CHECK((B.col(j) - A * X.col(j)).norm() <= kTrueResidualMargin * tolerance * B.col(j).norm());
    }
}

TEST_CASE("amg_device: the fused cycle operations equal their definitions", "[amg][kernel]") {
  // jacobi_residual, prolong_jacobi and jacobi_sweep_dots against the sums they fuse, computed here in double;
  // the inactive columns keep what the output block held.
  const unsigned seed = test_seed(913);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const int n : {1, 7, 93, 100003}) {
    const auto A = grid_laplacian(rng, n);
    const int n_coarse = std::max(1, n / 7);
    std::vector<Eigen::Triplet<double>> entries;
    std::uniform_int_distribution<int> coarse(0, n_coarse - 1);
    std::uniform_real_distribution<double> value(-1, 1);
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k) entries.emplace_back(i, coarse(rng), value(rng));
    AmgLevel::Matrix P(n, n_coarse);
    P.setFromTriplets(entries.begin(), entries.end());
    std::vector<double> w(static_cast<std::size_t>(n));
    for (double& x : w) x = 0.5 + 0.5 * (value(rng) + 1);
    const Eigen::Map<const Eigen::VectorXd> wv(w.data(), n);
    for (const int m : {1, 3, 17}) {
      const EigenBackend::Block B = random_matrix(rng, n, m, -1, 1), X = random_matrix(rng, n, m, -1, 1);
      const EigenBackend::Block Xc = random_matrix(rng, n_coarse, m, -1, 1), old = random_matrix(rng, n, m, 5, 6);
      const EigenBackend::Block residual = B - A * EigenBackend::Block(wv.asDiagonal() * B);
      const EigenBackend::Block prolonged = wv.asDiagonal() * B + P * Xc;
      const EigenBackend::Block swept = X + wv.asDiagonal() * EigenBackend::Block(B - A * X);
      const EigenBackend::Mask mask = every_third_off(m);
      for (const Precision p : precisions())
        for (const Layout layout : {Layout::rows, Layout::entries}) {
          INFO("n " << n << ", m " << m << ", " << precision_name(p) << ", layout "
                    << layout_name(layout));
          const double tolerance = p == Precision::f64 ? 1e-12 : 2e-6;
          OpenclPcgBackend device(test_device(), p, layout);
          const auto dA = device.upload_matrix(A), dP = device.upload_matrix(P);
          const auto dw = device.upload_vector(w);
          const auto dB = device.upload_block(B), dX = device.upload_block(X), dXc = device.upload_block(Xc);
          const auto check = [&](const OpenclPcgBackend::Block& got_block, const EigenBackend::Block& expected) {
            const auto got = device.download_block(got_block);
            const double scale = std::max(1.0, expected.cwiseAbs().maxCoeff());
            for (Eigen::Index j = 0; j < m; ++j) {
              const auto& want = mask[static_cast<std::size_t>(j)] ? expected : old;
              CHECK((got.col(j) - want.col(j)).cwiseAbs().maxCoeff() <= tolerance * 10 * scale);
            }
          };
          auto Y = device.upload_block(old);
          device.jacobi_residual(dA, dw, dB, Y, mask);
          check(Y, residual);
          Y = device.upload_block(old);
          device.prolong_jacobi(dP, dXc, dw, dB, Y, mask);
          check(Y, prolonged);
          Y = device.upload_block(old);
          OpenclPcgBackend::Columns by;
          device.jacobi_sweep_dots(dA, dw, dB, dX, Y, by, mask);
          check(Y, swept);
          REQUIRE(by.size() == static_cast<std::size_t>(m));
          for (Eigen::Index j = 0; j < m; ++j) {
            const double want = mask[static_cast<std::size_t>(j)] ? B.col(j).dot(swept.col(j)) : 0.0;
            CHECK(std::abs(by[static_cast<std::size_t>(j)] - want) <=
                  tolerance * 10 * (B.col(j).norm() * swept.col(j).norm() + 1));
          }
        }
    }
  }
}

TEST_CASE("amg_device: the cycle's r^T z from its last sweep equals the dot of its output", "[amg][kernel]") {
  const unsigned seed = test_seed(914);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const int n : {7, 93, 100003}) {
    const auto A = grid_laplacian(rng, n);
    AmgOptions options;
    options.coarse_rows = n < 1000 ? 4 : 300;
    const AmgHierarchy h = amg_setup(A, options);
    for (const int m : {1, 17}) {
      const EigenBackend::Block R = random_matrix(rng, n, m, -1, 1);
      const EigenBackend::Mask mask = every_third_off(m);
      for (const Precision p : precisions())
        for (const Layout layout : {Layout::rows, Layout::entries}) {
          INFO("n " << n << ", m " << m << ", " << precision_name(p) << ", layout "
                    << layout_name(layout) << ", " << h.describe());
          OpenclPcgBackend device(test_device(), p, layout);
          AmgPreconditioner<OpenclPcgBackend> M(device, h, options);
          const auto r = device.upload_block(R);
          auto z = device.make_block(n, m);
          OpenclPcgBackend::Columns rz;
          M.apply_dots(r, z, rz, mask);
          const auto Z = device.download_block(z);
          REQUIRE(rz.size() == static_cast<std::size_t>(m));
          for (Eigen::Index j = 0; j < m; ++j) {
            if (!mask[static_cast<std::size_t>(j)]) continue;
            const double want = R.col(j).dot(Z.col(j));
            // M is positive definite: r^T M^-1 r > 0.
            CHECK(want > 0);
            CHECK(std::abs(rz[static_cast<std::size_t>(j)] - want) <=
                  (p == Precision::f64 ? 1e-12 : 1e-5) * R.col(j).norm() * Z.col(j).norm());
          }
        }
    }
  }
}
