#pragma once
// Warm starts for successive right-hand sides (Fischer 1998; PETSc's KSPFischerGuess, its K-norm form): a
// K-orthonormal basis W of the solutions found so far (W^T K W = I), and for new right-hand sides B the start
// X0 = L + W W^T (B - K L), which is the point of L + span(W) closest to the solution in the K-norm (L: any other
// start, such as the frames' linear blends). The frames of a morph vary smoothly in t and span a small space, so a
// few solved frames leave the rest a few iterations, or none. On the host, in double (solvers/projection.cpp).
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cstddef>
#include <functional>

namespace morphcl {

class KProjection {
 public:
  using Matrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;
  using Block = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  /// Where the basis lies: storage(n) returns n doubles (uninitialised) that stay valid while the projection
  /// lives; asked once, at the first addition. Empty: the projection's own memory.
  using Storage = std::function<double*(std::size_t)>;

  /// K: #n by #n symmetric positive definite, kept by reference; at most max_vectors basis vectors.
  explicit KProjection(const Matrix& K, int max_vectors = 96, Storage storage = {});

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
  /// The basis W and K W: #n by size() each, column-major (their columns never move once added).
  Eigen::Map<const Eigen::MatrixXd> basis() const { return {basis_, K_.rows(), size_}; }
  Eigen::Map<const Eigen::MatrixXd> k_basis() const {
    return {basis_ ? basis_ + K_.rows() * max_vectors_ : nullptr, K_.rows(), size_};
  }
  int capacity() const { return max_vectors_; }

 private:
  const Matrix& K_;
  int max_vectors_;
  Storage storage_;
  Eigen::VectorXd own_;  // the basis's values without a storage
  // Two #n by capacity() blocks once the first vectors are added, of which the first size() columns are the basis
  // (which = 0) and K times it (which = 1).
  double* basis_ = nullptr;
  Eigen::Index size_ = 0;
  Eigen::Map<Eigen::MatrixXd> block(int which) const {
    const Eigen::Index n = K_.rows(), cols = basis_ ? max_vectors_ : 0;
    return {basis_ ? basis_ + which * n * cols : nullptr, n, cols};
  }
  auto W() const { return block(0).leftCols(size_); }
  auto KW() const { return block(1).leftCols(size_); }
};

}  // namespace morphcl
