// The K-orthonormal basis of solved frames (see morphcl/projection.hpp).
#include "morphcl/solvers/projection.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>

#include "morphcl/error.hpp"

namespace morphcl {

namespace {
// A direction whose K-norm after orthogonalisation is below this fraction of the largest column's is in the span
// already, to rounding: the Gram matrix's eigenvalues are squared norms, hence the square.
constexpr double kKeep = 1e-6;
}  // namespace

KProjection::KProjection(const Matrix& K, int max_vectors)
    : K_(K), max_vectors_(std::max(0, max_vectors)), W_(K.rows(), 0), KW_(K.rows(), 0) {
  if (K.rows() != K.cols()) throw Error(Exit::data, "KProjection: K is not square");
}

int KProjection::add(const Block& X) {
  if (X.rows() != K_.rows())
    throw Error(Exit::software, "KProjection::add: " + std::to_string(X.rows()) + " rows, K has " +
                                    std::to_string(K_.rows()));
  const int room = max_vectors_ - size();
  if (room <= 0 || X.cols() == 0) return 0;
  Eigen::MatrixXd Y = X;
  // K times the row-major block, then to columns: a row-major sparse product reads each row of X whole (3x faster
  // than K times the column-major copy at 50 624 rows by 62).
  Eigen::MatrixXd KY = Block(K_ * X);
  double largest = 0;
  for (Eigen::Index j = 0; j < Y.cols(); ++j) largest = std::max(largest, Y.col(j).dot(KY.col(j)));
  if (!(largest > 0) || !std::isfinite(largest)) return 0;
  // Twice is enough (Kahan, Parlett): the second pass removes what rounding left of the first.
  for (int pass = 0; pass < 2 && size() > 0; ++pass) {
    const Eigen::MatrixXd C = KW_.transpose() * Y;  // W^T K Y
    Y.noalias() -= W_ * C;
    KY.noalias() -= KW_ * C;
  }
  Eigen::MatrixXd G = Y.transpose() * KY;
  G = 0.5 * (G + G.transpose()).eval();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(G);
  if (eig.info() != Eigen::Success) return 0;
  // The largest eigenvalues first, as many as there is room for.
  int added = 0;
  const Eigen::Index s = G.rows();
  Eigen::MatrixXd newW(Y.rows(), 0), newKW(Y.rows(), 0);
  for (Eigen::Index k = s - 1; k >= 0 && added < room; --k) {
    const double lambda = eig.eigenvalues()(k);
    if (!(lambda > kKeep * kKeep * largest)) break;
    const Eigen::VectorXd v = eig.eigenvectors().col(k) / std::sqrt(lambda);
    newW.conservativeResize(Eigen::NoChange, added + 1);
    newKW.conservativeResize(Eigen::NoChange, added + 1);
    newW.col(added) = Y * v;
    newKW.col(added) = KY * v;
    ++added;
  }
  if (added == 0) return 0;
  const Eigen::Index old = W_.cols();
  W_.conservativeResize(Eigen::NoChange, old + added);
  KW_.conservativeResize(Eigen::NoChange, old + added);
  W_.rightCols(added) = newW;
  KW_.rightCols(added) = newKW;
  return added;
}

KProjection::Block KProjection::guess(const Block& B, const Block& L) const {
  if (B.rows() != K_.rows() || (L.size() > 0 && (L.rows() != B.rows() || L.cols() != B.cols())))
    throw Error(Exit::software, "KProjection::guess: blocks of the wrong shape");
  if (size() == 0) return L.size() > 0 ? L : Block::Zero(B.rows(), B.cols());
  Block r = B;
  if (L.size() > 0) r.noalias() -= K_ * L;  // row-major throughout (see add)
  const Eigen::MatrixXd C = W_.transpose() * r;
  Block X0 = W_ * C;
  if (L.size() > 0) X0 += L;
  return X0;
}

}  // namespace morphcl
