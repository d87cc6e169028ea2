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
      EigenBackend::Mask mask(static_cast<std::size_t>(m), 1);
      for (std::size_t j = 1; j < mask.size(); j += 3) mask[j] = 0;  // every third column off, column 0 on
      reference.apply(R, expected, mask);
      const double scale = std::max(1e-300, expected.cwiseAbs().maxCoeff());
      for (const Precision p : precisions())
        for (const Layout layout : {Layout::rows, Layout::entries}) {
          INFO("n " << n << ", m " << m << ", " << (p == Precision::f64 ? "double" : "float") << ", layout "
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
      INFO((p == Precision::f64 ? "double" : "float") << ", layout " << layout_name(layout) << ", "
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
