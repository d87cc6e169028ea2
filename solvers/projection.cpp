// The K-orthonormal basis of solved frames (see morphcl/projection.hpp).
#include "morphcl/solvers/projection.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "morphcl/error.hpp"
#include "morphcl/parallel_rows.hpp"

namespace morphcl {

namespace {
// A direction whose K-norm after orthogonalisation is below this fraction of the largest column's is in the span
// already, to rounding: the Gram matrix's eigenvalues are squared norms, hence the square.
constexpr double kKeep = 1e-6;

// The thin dense products, by row ranges on the host's threads (Eigen's own products run on one): A^T B as the sum
// of the ranges' products, added in their order; and A C (or out -= A C), one range of rows each.
template <class MA, class MB>
Eigen::MatrixXd transpose_times(const MA& A, const MB& B) {
  const int threads = host_threads();
  std::vector<Eigen::MatrixXd> partial(static_cast<std::size_t>(threads));
  parallel_rows(A.rows(), A.cols() + B.cols(), threads,
                [&](Eigen::Index begin, Eigen::Index end, int part) {
                  partial[static_cast<std::size_t>(part)].noalias() =
                      A.middleRows(begin, end - begin).transpose() * B.middleRows(begin, end - begin);
                });
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(A.cols(), B.cols());
  for (const auto& p : partial)
    if (p.size() > 0) sum += p;
  return sum;
}

enum class Into { assign, add, subtract };
template <class MA, class Out>
void times_into(const MA& A, const Eigen::MatrixXd& C, Out&& out, Into into) {
  parallel_rows(A.rows(), A.cols() + C.cols(), host_threads(), [&](Eigen::Index begin, Eigen::Index end, int) {
    auto rows = out.middleRows(begin, end - begin);
    if (into == Into::subtract)
      rows.noalias() -= A.middleRows(begin, end - begin) * C;
    else if (into == Into::add)
      rows.noalias() += A.middleRows(begin, end - begin) * C;
    else
      rows.noalias() = A.middleRows(begin, end - begin) * C;
  });
}
// K X for a row-major X, by row ranges: a row-major sparse product reads each row of X whole.
KProjection::Block sparse_times(const KProjection::Matrix& K, const Eigen::Ref<const KProjection::Block>& X) {
  KProjection::Block Y(K.rows(), X.cols());
  parallel_rows(K.rows(), X.cols(), host_threads(), [&](Eigen::Index begin, Eigen::Index end, int) {
    Y.middleRows(begin, end - begin).noalias() = K.middleRows(begin, end - begin) * X;
  });
  return Y;
}
}  // namespace

KProjection::KProjection(const Matrix& K, int max_vectors, Storage storage)
    : K_(K), max_vectors_(std::max(0, max_vectors)), storage_(std::move(storage)) {
  if (K.rows() != K.cols()) throw Error(Exit::data, "KProjection: K is not square");
}

int KProjection::add(const Eigen::Ref<const Block>& X) {
  if (X.rows() != K_.rows())
    throw Error(Exit::software, "KProjection::add: " + std::to_string(X.rows()) + " rows, K has " +
                                    std::to_string(K_.rows()));
  const int room = max_vectors_ - size();
  if (room <= 0 || X.cols() == 0) return 0;
  Eigen::MatrixXd Y = X;
  // K times the row-major block, then to columns: a row-major sparse product reads each row of X whole (3x faster
  // than K times the column-major copy at 50 624 rows by 62).
  Eigen::MatrixXd KY = sparse_times(K_, X);
  double largest = 0;
  for (Eigen::Index j = 0; j < Y.cols(); ++j) largest = std::max(largest, Y.col(j).dot(KY.col(j)));
  if (!(largest > 0) || !std::isfinite(largest)) return 0;
  // Twice is enough (Kahan, Parlett): the second pass removes what rounding left of the first.
  for (int pass = 0; pass < 2 && size() > 0; ++pass) {
    const Eigen::MatrixXd C = transpose_times(KW(), Y);  // W^T K Y
    times_into(W(), C, Y, Into::subtract);
    times_into(KW(), C, KY, Into::subtract);
  }
  Eigen::MatrixXd G = transpose_times(Y, KY);
  G = 0.5 * (G + G.transpose()).eval();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(G);
  if (eig.info() != Eigen::Success) return 0;
  // The largest eigenvalues first, as many as there is room for: their eigenvectors, scaled to K-norm 1, map Y and
  // KY to the new directions in one product each.
  int added = 0;
  const Eigen::Index s = G.rows();
  while (added < room && added < s && eig.eigenvalues()(s - 1 - added) > kKeep * kKeep * largest) ++added;
  if (added == 0) return 0;
  Eigen::MatrixXd V(s, added);
  for (int k = 0; k < added; ++k)
    V.col(k) = eig.eigenvectors().col(s - 1 - k) / std::sqrt(eig.eigenvalues()(s - 1 - k));
  // The basis's storage is made whole at the first addition, so that growing it never moves it (its pages are
  // touched only as columns are written).
  if (!basis_) {
    const std::size_t values = 2 * static_cast<std::size_t>(K_.rows()) * static_cast<std::size_t>(max_vectors_);
    if (storage_) {
      basis_ = storage_(values);
    } else {
      own_.resize(static_cast<Eigen::Index>(values));
      basis_ = own_.data();
    }
  }
  times_into(Y, V, block(0).middleCols(size_, added), Into::assign);
  times_into(KY, V, block(1).middleCols(size_, added), Into::assign);
  size_ += added;
  return added;
}

KProjection::Block KProjection::guess(const Block& B, const Block& L) const {
  if (L.size() > 0 && (L.rows() != B.rows() || L.cols() != B.cols()))
    throw Error(Exit::software, "KProjection::guess: blocks of the wrong shape");
  Block X0 = L.size() > 0 ? L : Block::Zero(B.rows(), B.cols());
  improve(B, X0);
  return X0;
}

void KProjection::improve(const Eigen::Ref<const Block>& B, Eigen::Ref<Block> X) const {
  if (B.rows() != K_.rows() || X.rows() != B.rows() || X.cols() != B.cols())
    throw Error(Exit::software, "KProjection::improve: blocks of the wrong shape");
  if (size() == 0) return;
  // X += W W^T (B - K X), with W^T K X = (K W)^T X since K is symmetric: two thin products with the stored K W
  // and no block for B - K X (rounding in C is eps |W^T B|, which moves X by eps |X|, below what any solve resolves).
  Eigen::MatrixXd C = transpose_times(W(), B);
  C -= transpose_times(KW(), X);
  times_into(W(), C, X, Into::add);
}

}  // namespace morphcl
