// ViennaCL's CG on the OpenCL device (see viennacl_peer.hpp).
#define VIENNACL_WITH_OPENCL
#include "viennacl_peer.hpp"

// ViennaCL's own order: containers, then the operations on them.
#include <viennacl/vector.hpp>
#include <viennacl/compressed_matrix.hpp>
#include <viennacl/linalg/prod.hpp>
#include <viennacl/linalg/cg.hpp>
#include <viennacl/linalg/jacobi_precond.hpp>

#include <algorithm>
#include <chrono>
#include <map>
#include <vector>

namespace morphcl::bench {

ViennaclRun viennacl_cg(const Eigen::SparseMatrix<double, Eigen::RowMajor>& K, const Eigen::MatrixXd& B,
                        const Eigen::MatrixXd& X0, const std::vector<int>& columns, double tolerance) {
  const auto n = static_cast<std::size_t>(K.rows());
  std::vector<std::map<unsigned int, float>> rows(n);
  for (Eigen::Index i = 0; i < K.outerSize(); ++i)
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(K, i); it; ++it)
      rows[static_cast<std::size_t>(i)][static_cast<unsigned int>(it.col())] = static_cast<float>(it.value());
  viennacl::compressed_matrix<float> A(n, n);
  viennacl::copy(rows, A);
  viennacl::linalg::jacobi_precond<viennacl::compressed_matrix<float>> jacobi(A, viennacl::linalg::jacobi_tag());
  ViennaclRun run;
  double seconds = 0;
  for (const int j : columns) {
    std::vector<float> b(n), x0(n);
    for (std::size_t i = 0; i < n; ++i) {
      b[i] = static_cast<float>(B(static_cast<Eigen::Index>(i), j));
      x0[i] = static_cast<float>(X0(static_cast<Eigen::Index>(i), j));
    }
    viennacl::vector<float> vb(n), vx(n);
    viennacl::copy(b, vb);
    viennacl::copy(x0, vx);
    viennacl::backend::finish();
    // Its tolerance is relative to that correction's right-hand side: scale it so that ||b - A x|| <= tol ||b||.
    const double b_norm = B.col(j).norm(), r_norm = (B.col(j) - K * X0.col(j)).norm();
    viennacl::linalg::cg_tag tag(r_norm > 0 ? std::min(1.0, tolerance * b_norm / r_norm) : tolerance, 10000);
    const auto start = std::chrono::steady_clock::now();
    // ViennaCL's CG solves for the correction from the guess: A d = b - A x0.
    viennacl::vector<float> product = viennacl::linalg::prod(A, vx);
    viennacl::vector<float> residual = vb - product;
    viennacl::vector<float> d = viennacl::linalg::solve(A, residual, tag, jacobi);
    vx += d;
    viennacl::backend::finish();
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::vector<float> x(n);
    viennacl::copy(vx, x);
    Eigen::VectorXd xd(static_cast<Eigen::Index>(n));
    for (std::size_t i = 0; i < n; ++i) xd(static_cast<Eigen::Index>(i)) = x[i];
    run.worst_true_residual = std::max(run.worst_true_residual, (B.col(j) - K * xd).norm() / b_norm);
    run.iterations = std::max(run.iterations, static_cast<int>(tag.iters()));
    run.worst_error = std::max(run.worst_error, tag.error());
  }
  run.seconds_per_rhs = seconds / static_cast<double>(std::max<std::size_t>(1, columns.size()));
  return run;
}

}  // namespace morphcl::bench
