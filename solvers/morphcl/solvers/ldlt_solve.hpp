#pragma once
// The direct reference for the iterative solvers: factor once with Eigen's SimplicialLDLT, solve every column.
#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <string>

#include "morphcl/error.hpp"

namespace morphcl {

/// Solves A X = B by a sparse LDLᵀ factorization.
///   @param[in] A  #n by #n sparse symmetric positive definite matrix (either storage order)
///   @param[in] B  #n by #m right-hand sides
///   @return  #n by #m solution, one column per column of B
/// Throws morphcl::Error (Exit::data) when the shapes differ or A cannot be factored.
template <class SparseMatrix, class DenseB>
Eigen::MatrixXd ldlt_solve(const SparseMatrix& A, const Eigen::MatrixBase<DenseB>& B) {
  if (A.rows() != A.cols() || B.rows() != A.rows())
    throw Error(Exit::data, "ldlt_solve: A is " + std::to_string(A.rows()) + " by " + std::to_string(A.cols()) +
                                ", B has " + std::to_string(B.rows()) + " rows");
  const Eigen::SparseMatrix<double> Ac = A;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(Ac);
  if (ldlt.info() != Eigen::Success) throw Error(Exit::data, "ldlt_solve: the factorization failed");
  const Eigen::MatrixXd Bc = B;
  Eigen::MatrixXd X = ldlt.solve(Bc);
  if (ldlt.info() != Eigen::Success) throw Error(Exit::data, "ldlt_solve: the solve failed");
  return X;
}

}  // namespace morphcl
