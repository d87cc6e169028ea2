// Resident solves: blocks kept on the device in double (Residency::device). The conversions between precisions and
// pitches against the host's arithmetic, exactly; the projection's products against Eigen; and the refinement and
// the projection start on resident blocks against their host counterparts, promotion to double included.
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "methods/frame_solve.hpp"
#include "morphcl/check.hpp"
#include "morphcl/runtime/pcg_device.hpp"
#include "morphcl/solvers/refinement.hpp"
#include "runtime/cl_runtime.hpp"
#include "runtime/pcg_buffer.hpp"
#include "test_skip.hpp"
#include "test_spd.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

using HostBlock = OpenclPcgBackend::HostBlock;
using HostMatrix = OpenclPcgBackend::HostMatrix;
using Layout = OpenclPcgBackend::Layout;

const char* layout_name(Layout layout) { return layout == Layout::rows ? "rows" : "entries"; }

// A block's stored values as they lie on the device, its padding included (rows of X.pitch values).
template <class T>
std::vector<T> stored(const OpenclPcgBackend::Block& X) {
  std::vector<T> out(static_cast<std::size_t>(X.rows * X.pitch));
  if (!out.empty())
    test_device().impl().queue.enqueueReadBuffer(device_buffer(X), CL_TRUE, 0, out.size() * sizeof(T), out.data());
  return out;
}

// `values` in a new buffer of the test device.
template <class T>
std::shared_ptr<PooledBuffer> buffer_of(const std::vector<T>& values) {
  auto buffer = test_device().impl().take_buffer(std::max<std::size_t>(1, values.size() * sizeof(T)));
  if (!values.empty())
    test_device().impl().queue.enqueueWriteBuffer(buffer->buffer, CL_TRUE, 0, values.size() * sizeof(T),
                                                  values.data());
  return buffer;
}

// Rows of `pitch` values of type T on the device: X's entries, the padding filled with `pad`.
template <class T>
std::shared_ptr<PooledBuffer> rows_buffer(const HostBlock& X, Eigen::Index pitch, T pad) {
  std::vector<T> values(static_cast<std::size_t>(X.rows() * pitch), pad);
  for (Eigen::Index i = 0; i < X.rows(); ++i)
    for (Eigen::Index j = 0; j < X.cols(); ++j) values[static_cast<std::size_t>(i * pitch + j)] = static_cast<T>(X(i, j));
  return buffer_of(values);
}

bool require_fp64() {
  if (test_device().info().fp64) return true;
  skip("the test device has no fp64: resident blocks are double");
  return false;
}

}  // namespace

TEST_CASE("resident blocks: conversions between precisions and pitches are the host's arithmetic exactly",
          "[kernel][solver]") {
  if (!require_fp64()) return;
  const unsigned seed = test_seed(1101);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const Layout layout : {Layout::rows, Layout::entries}) {
    OpenclPcgBackend r64(test_device(), Precision::f64, layout);
    OpenclPcgBackend r32(test_device(), Precision::f32, layout);
    for (const int n : {1, 7, 93, 100003}) {
      for (const int m : {1, 3, 17}) {
        INFO("layout " << layout_name(layout) << ", n " << n << ", m " << m);
        const HostBlock X = random_matrix(rng, n, m, -3, 3);
        const Eigen::VectorXd s = Eigen::VectorXd::Random(n).cwiseAbs().array() + 0.25;
        const auto scale = r64.upload_vector(std::vector<double>(s.data(), s.data() + n));
        // A method's buffer of rows m + 2 values apart, its padding not zero (the kernels must not read it).
        const Eigen::Index x_pitch = m + 2;
        for (const bool scaled : {false, true}) {
          INFO((scaled ? "scaled" : "unscaled"));
          const double* sv = s.data();
          const auto factor = [&](Eigen::Index i) { return scaled ? sv[i] : 1.0; };
          // float rows into double: s_i times the float value, in double.
          OpenclPcgBackend::Block Y = r64.scratch_block(n, m);
          r64.import_block(*rows_buffer<float>(X, x_pitch, 7.0f), Precision::f32, x_pitch, scaled ? &scale : nullptr,
                           Y);
          std::vector<double> got = stored<double>(Y);
          long wrong = 0, padding = 0;
          for (Eigen::Index i = 0; i < n; ++i)
            for (Eigen::Index j = 0; j < Y.pitch; ++j) {
              const double v = got[static_cast<std::size_t>(i * Y.pitch + j)];
              if (j < m)
                wrong += v != factor(i) * static_cast<double>(static_cast<float>(X(i, j)));
              else
                padding += v != 0.0;
            }
          CHECK(wrong == 0);
          CHECK(padding == 0);
          // double rows into double.
          r64.import_block(*rows_buffer<double>(X, x_pitch, 7.0), Precision::f64, x_pitch, scaled ? &scale : nullptr,
                           Y);
          got = stored<double>(Y);
          wrong = 0;
          for (Eigen::Index i = 0; i < n; ++i)
            for (Eigen::Index j = 0; j < m; ++j) wrong += got[static_cast<std::size_t>(i * Y.pitch + j)] != factor(i) * X(i, j);
          CHECK(wrong == 0);
          // double out to a float block of the float backend's pitch, padding zeroed.
          OpenclPcgBackend::Block F = r32.scratch_block(n, m);
          r64.export_block(Y, scaled ? &scale : nullptr, Precision::f32, *F.data, F.pitch);
          const std::vector<float> out = stored<float>(F);
          wrong = 0;
          padding = 0;
          for (Eigen::Index i = 0; i < n; ++i)
            for (Eigen::Index j = 0; j < F.pitch; ++j) {
              const float v = out[static_cast<std::size_t>(i * F.pitch + j)];
              if (j < m)
                wrong += v != static_cast<float>(factor(i) * got[static_cast<std::size_t>(i * Y.pitch + j)]);
              else
                padding += v != 0.0f;
            }
          CHECK(wrong == 0);
          CHECK(padding == 0);
          // A float correction added in double: dX = s D, X += dX.
          const HostBlock D = random_matrix(rng, n, m, -1, 1), X0 = random_matrix(rng, n, m, -5, 5);
          OpenclPcgBackend::Block Xd = r64.upload_block(X0), dX = r64.scratch_block(n, m);
          const OpenclPcgBackend::Block Df = r32.upload_block(D);
          r64.add_scaled(*Df.data, Precision::f32, Df.pitch, scaled ? &scale : nullptr, dX, Xd);
          const HostBlock x_after = r64.download_block(Xd), dx_after = r64.download_block(dX);
          wrong = 0;
          for (Eigen::Index i = 0; i < n; ++i)
            for (Eigen::Index j = 0; j < m; ++j) {
              const double d = factor(i) * static_cast<double>(static_cast<float>(D(i, j)));
              wrong += dx_after(i, j) != d || x_after(i, j) != X0(i, j) + d;
            }
          CHECK(wrong == 0);
        }
        // Pitches too short for the columns are refused.
        OpenclPcgBackend::Block Y = r64.scratch_block(n, m);
        CHECK_THROWS_AS(r64.import_block(*Y.data, Precision::f64, m - 1, nullptr, Y), Error);
      }
    }
    // The conversions are the double backend's alone.
    OpenclPcgBackend::Block F = r32.scratch_block(3, 2);
    CHECK_THROWS_AS(r32.import_block(*F.data, Precision::f32, 2, nullptr, F), Error);
  }
}

TEST_CASE("resident blocks: the projection's coefficients, its update and K W match Eigen's", "[kernel][solver]") {
  if (!require_fp64()) return;
  const unsigned seed = test_seed(1102);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const Layout layout : {Layout::rows, Layout::entries}) {
    OpenclPcgBackend r64(test_device(), Precision::f64, layout);
    for (const int n : {1, 7, 93, 100003}) {
      for (const int m : {1, 3, 17}) {
        for (const int k : {1, 5}) {
          INFO("layout " << layout_name(layout) << ", n " << n << ", m " << m << ", k " << k);
          // Column-major bases of capacity k + 2, of which the first k columns are used.
          const Eigen::MatrixXd W = random_matrix(rng, n, k + 2, -1, 1), V = random_matrix(rng, n, k + 2, -1, 1);
          const auto upload = [](const Eigen::MatrixXd& M) {
            return buffer_of(std::vector<double>(M.data(), M.data() + M.size()));
          };
          const auto dW = upload(W), dV = upload(V);
          const HostBlock B = random_matrix(rng, n, m, -2, 2), X = random_matrix(rng, n, m, -2, 2);
          OpenclPcgBackend::Block dB = r64.upload_block(B), dX = r64.upload_block(X);
          const Eigen::MatrixXd C = r64.basis_coefficients(*dW, *dV, k, dB, dX);
          const Eigen::MatrixXd expected =
              W.leftCols(k).transpose() * Eigen::MatrixXd(B) - V.leftCols(k).transpose() * Eigen::MatrixXd(X);
          // Sums of n products of values below 2 in magnitude, in another order: rounding of n eps 4 at most.
          CHECK((C - expected).cwiseAbs().maxCoeff() <= 4.0 * n * 1.2e-16 * 4);
          // K W on the device, for the columns from 1 on (column 0 left as it was).
          const HostMatrix K = grid_laplacian(rng, n);
          auto dKW = upload(V);
          r64.basis_times(r64.upload_matrix(K), *dW, 1, k + 1, *dKW);
          Eigen::MatrixXd KW(n, k + 2);
          test_device().impl().queue.enqueueReadBuffer(dKW->buffer, CL_TRUE, 0,
                                                       static_cast<std::size_t>(KW.size()) * sizeof(double),
                                                       KW.data());
          CHECK((KW.col(0) - V.col(0)).cwiseAbs().maxCoeff() == 0);
          const Eigen::MatrixXd want_kw = K * W.rightCols(k + 1);
          CHECK((KW.rightCols(k + 1) - want_kw).cwiseAbs().maxCoeff() <=
                1e-14 * std::max(1.0, want_kw.cwiseAbs().maxCoeff()));
          r64.basis_add(*dW, C, dX);
          const HostBlock after = r64.download_block(dX);
          const Eigen::MatrixXd want = Eigen::MatrixXd(X) + W.leftCols(k) * C;
          CHECK((Eigen::MatrixXd(after) - want).cwiseAbs().maxCoeff() <=
                1e-14 * std::max(1.0, want.cwiseAbs().maxCoeff()));
        }
      }
    }
  }
}

TEST_CASE("resident solves: refinement on the device reaches the host's solutions, promotion to double included",
          "[kernel][solver]") {
  if (!require_fp64()) return;
  const unsigned seed = test_seed(1103);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  PcgOptions options;
  options.max_iterations = 4000;
  options.stagnation_window = 50;
  const double tolerance = 1e-7;
  for (const Layout layout : {Layout::rows, Layout::entries})
  for (const bool equilibrate : {true, false}) {
    for (const int n : {1, 7, 93, 2000}) {
      // Without equilibration, a spring a billion times stiffer than the others leaves float corrections unable
      // to gain (as next to a tiny triangle): the refinement goes on in double (promotion), with AMG.
      HostMatrix K = grid_laplacian(rng, n);
      const bool stiff = n == 2000 && !equilibrate;
      if (stiff) {
        const double w = 1e9 * K.coeff(0, 0);
        K.coeffRef(0, 0) += w;
        K.coeffRef(1, 1) += w;
        K.coeffRef(0, 1) -= w;
        K.coeffRef(1, 0) -= w;
      }
      const Preconditioner preconditioner = stiff ? Preconditioner::amg : Preconditioner::jacobi;
      for (const int m : {1, 3, 17}) {
        INFO("layout " << layout_name(layout) << ", n " << n << ", m " << m << (equilibrate ? ", equilibrated" : ""));
        const HostBlock B = random_matrix(rng, n, m, -1, 1);
        const HostBlock start = random_matrix(rng, n, m, -1, 1);
        const auto fail = [](Eigen::Index j, const std::string& what) {
          throw Error(Exit::software, "column " + std::to_string(j) + ": " + what);
        };
        FrameSolver host_solver(test_device(), Precision::f32, K, preconditioner, 0, equilibrate, layout);
        HostBlock X_host = start;
        Space r_space, dx_space;
        const Refinement on_host = refine(host_solver, K, B, X_host, options, tolerance, r_space, dx_space, fail);

        FrameSolver device_solver(test_device(), Precision::f32, K, preconditioner, 0, equilibrate, layout);
        OpenclPcgBackend& r64 = device_solver.resident();
        CHECK(r64.precision() == Precision::f64);
        const OpenclPcgBackend::Block dB = r64.upload_block(B);
        OpenclPcgBackend::Block dX = r64.upload_block(start);
        const Refinement on_device = refine_resident(device_solver, dB, dX, options, tolerance, fail);
        const HostBlock X_device = r64.download_block(dX);

        INFO("host: " << on_host.corrections << " corrections" << (on_host.promoted ? ", promoted" : "")
                      << "; device: " << on_device.corrections << " corrections"
                      << (on_device.promoted ? ", promoted" : ""));
        // Each reports its true residuals, and they are: recomputed here in double, to the rounding of K x's sums
        // in another order (a few products a row of |K| |x|: large beside the stiff spring).
        for (std::size_t j = 0; j < on_device.relative.size(); ++j) {
          const Eigen::Index c = static_cast<Eigen::Index>(j);
          const double b = B.col(c).norm();
          if (!(b > 0)) continue;
          const Eigen::VectorXd x_device = X_device.col(c), x_host = X_host.col(c);
          const double rounding = 16 * 1.2e-16 * (K.cwiseAbs() * x_device.cwiseAbs()).norm() / b;
          const double r_device = (Eigen::VectorXd(B.col(c)) - K * x_device).norm() / b;
          const double r_host = (Eigen::VectorXd(B.col(c)) - K * x_host).norm() / b;
          CHECK(r_host <= tolerance * 1.0001 + rounding);
          CHECK(r_device <= tolerance * 1.0001 + rounding);
          CHECK(std::abs(on_device.relative[j] - r_device) <= 1e-3 * tolerance + rounding);
        }
        CHECK(on_host.promoted == on_device.promoted);
        if (stiff) CHECK(on_device.promoted);
        // Both solve the same system to the same residual: their solutions agree within what that leaves.
        const double lambda = smallest_eigenvalue(K);
        for (Eigen::Index j = 0; j < m; ++j)
          CHECK((X_host.col(j) - X_device.col(j)).norm() <=
                solution_difference_bound(tolerance * B.col(j).norm(), tolerance * B.col(j).norm(), lambda) *
                    1.0001);
      }
    }
  }
}

TEST_CASE("resident solves: the device's projection start is the host's, as the basis grows", "[kernel][solver]") {
  if (!require_fp64()) return;
  const unsigned seed = test_seed(1104);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const Layout layout : {Layout::rows, Layout::entries})
  for (const int n : {7, 93, 100003}) {
    INFO("layout " << layout_name(layout) << ", n " << n);
    const HostMatrix K = grid_laplacian(rng, n);
    FrameSolver solver(test_device(), Precision::f32, K, Preconditioner::jacobi, 12, true, layout);
    OpenclPcgBackend& r64 = solver.resident();
    for (int round = 0; round < 3; ++round) {
      // Solutions to learn (any block: the basis spans its columns), then starts for new right-hand sides.
      solver.learn(random_matrix(rng, n, 3, -1, 1));
      INFO("round " << round << ", basis " << solver.basis_size());
      const HostBlock B = random_matrix(rng, n, 5, -1, 1), L = random_matrix(rng, n, 5, -1, 1);
      HostBlock X_host = L;
      solver.start(B, X_host);
      const OpenclPcgBackend::Block dB = r64.upload_block(B);
      OpenclPcgBackend::Block dX = r64.upload_block(L);
      solver.start(dB, dX);
      const HostBlock X_device = r64.download_block(dX);
      CHECK((X_host - L).cwiseAbs().maxCoeff() > 0);  // the start moved
      CHECK((X_device - X_host).cwiseAbs().maxCoeff() <= 1e-10 * std::max(1.0, X_host.cwiseAbs().maxCoeff()));
    }
    CHECK(solver.basis_size() == std::min(9, n));  // the span of 7 rows holds no more than 7
  }
}
