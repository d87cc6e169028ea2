#pragma once
// ViennaCL's conjugate gradients on the same OpenCL device, one right-hand side at a time (as ViennaCL solves).
// Kept apart from the other benchmarks: ViennaCL's headers are heavy and not warning-clean.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <vector>

namespace morphcl::bench {

struct ViennaclRun {
  double seconds_per_rhs = 0;  ///< wall time of one solve (the matrix and vectors already on the device)
  int iterations = 0;          ///< the most any column took
  double worst_error = 0;      ///< ViennaCL's estimate of the relative residual, worst column
  double worst_true_residual = 0;  ///< ||b - K x|| / ||b|| of its answers, recomputed in double, worst column
};

/// Solves K x_j = B_j for the columns `columns` of B with ViennaCL's CG and Jacobi preconditioner, in float,
/// from X0, to a relative residual of `tolerance`; on ViennaCL's default OpenCL device (the first platform's
/// first device: PoCL here).
ViennaclRun viennacl_cg(const Eigen::SparseMatrix<double, Eigen::RowMajor>& K, const Eigen::MatrixXd& B,
                        const Eigen::MatrixXd& X0, const std::vector<int>& columns, double tolerance);

}  // namespace morphcl::bench
