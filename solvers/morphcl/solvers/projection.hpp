#pragma once
// Warm starts for successive right-hand sides (Fischer 1998; PETSc's KSPFischerGuess, its K-norm form): a
// K-orthonormal basis W of the solutions found so far (W^T K W = I), and for new right-hand sides B the start
// X0 = L + W W^T (B - K L), which is the point of L + span(W) closest to the solution in the K-norm (L: any other
// start, such as the frames' linear blends). The frames of a morph vary smoothly in t and span a small space, so a
// few solved frames leave the rest a few iterations, or none. On the host, in double (solvers/projection.cpp).
#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace morphcl {

class KProjection {
 public:
  using Matrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;
  using Block = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  /// K: #n by #n symmetric positive definite, kept by reference; at most max_vectors basis vectors.
  explicit KProjection(const Matrix& K, int max_vectors = 96);

  /// Adds the directions of X's columns (#n by #s, solutions K X = B) that the basis lacks: K-orthogonalised
  /// against it twice, then K-orthonormalised by the eigenvectors of their Gram matrix, dropping directions whose
  /// K-norm falls below 1e-6 of the largest column's (already in the span, to rounding); while the basis is full
  /// it adds nothing. Returns how many vectors were added.
  int add(const Eigen::Ref<const Block>& X);
  /// X0 = L + W W^T (B - K L), #n by #m (L = zero when it is empty).
  Block guess(const Block& B, const Block& L) const;
  /// X += W W^T (B - K X) in place: guess with L = X, without a block of its own.
  void improve(const Eigen::Ref<const Block>& B, Eigen::Ref<Block> X) const;
  /// Number of basis vectors.
  int size() const { return static_cast<int>(size_); }
  int capacity() const { return max_vectors_; }

 private:
  const Matrix& K_;
  int max_vectors_;
  // #n by capacity() once the first vectors are added, of which the first size() columns are the basis and K times
  // it.
  Eigen::MatrixXd W_, KW_;
  Eigen::Index size_ = 0;
  auto W() const { return W_.leftCols(size_); }
  auto KW() const { return KW_.leftCols(size_); }
};

}  // namespace morphcl
