#pragma once
// The host's double-precision steps of a refined float solve (ARAP's device path refines float corrections against
// the true residual in double): residuals with their column norms, and the undoing of corrections that made
// columns worse. Blocks are row-major (#rows by #columns), the layout the device blocks are read into; every loop
// runs by rows on the host's threads (parallel_rows), its partial sums added in a fixed order.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <vector>

#include "morphcl/error.hpp"
#include "morphcl/parallel_rows.hpp"

namespace morphcl {

using RowBlock = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowSparse = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;
/// A row-major block or a map of one (a work space reused from pass to pass), its rows `outerStride()` apart.
using RowRef = Eigen::Ref<RowBlock>;
using ConstRowRef = Eigen::Ref<const RowBlock>;

/// ||X_j|| for every column, in one pass over the rows (a column at a time would stride through the whole block
/// once per column).
inline std::vector<double> column_norms(const ConstRowRef& X) {
  std::vector<double> sums(static_cast<std::size_t>(X.cols()), 0.0);
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    const double* row = X.data() + i * X.outerStride();
    for (std::size_t j = 0; j < sums.size(); ++j) sums[j] += row[j] * row[j];
  }
  for (double& s : sums) s = std::sqrt(s);
  return sums;
}

/// R = B - K X (all of B's shape), and the column norms of R, in one pass over the rows.
inline std::vector<double> residual_into(const RowSparse& K, const ConstRowRef& B, const ConstRowRef& X, RowRef R) {
  const Eigen::Index m = B.cols();
  if (X.rows() != B.rows() || X.cols() != m || R.rows() != B.rows() || R.cols() != m || K.rows() != B.rows() ||
      K.cols() != X.rows())
    throw Error(Exit::software, "residual_into: blocks of different shapes");
  const int threads = host_threads();
  std::vector<std::vector<double>> partial(static_cast<std::size_t>(threads), std::vector<double>(m, 0.0));
  parallel_rows(B.rows(), m, threads, [&](Eigen::Index begin, Eigen::Index end, int part) {
    double* sums = partial[static_cast<std::size_t>(part)].data();
    for (Eigen::Index i = begin; i < end; ++i) {
      double* r = R.data() + i * R.outerStride();
      const double* b = B.data() + i * B.outerStride();
      std::copy(b, b + m, r);
      for (RowSparse::InnerIterator it(K, i); it; ++it) {
        const double v = it.value();
        const double* x = X.data() + static_cast<Eigen::Index>(it.col()) * X.outerStride();
        for (Eigen::Index j = 0; j < m; ++j) r[j] -= v * x[j];
      }
      for (Eigen::Index j = 0; j < m; ++j) sums[j] += r[j] * r[j];
    }
  });
  std::vector<double> norms(static_cast<std::size_t>(m), 0.0);
  for (const auto& sums : partial)
    for (std::size_t j = 0; j < norms.size(); ++j) norms[j] += sums[j];
  for (double& n : norms) n = std::sqrt(n);
  return norms;
}

/// Undoes the last correction dx of the columns `worse`, where X (= X_old + dx) and R (= B - K X) hold the corrected
/// iterate and its residual: X_j -= dx_j and R_j += K dx_j, which is B - K X_old to rounding; the columns of
/// `zeroed` get R_j = 0 (finished columns, which the next solve then skips). No copy of X or R is kept for it.
inline void undo_corrections(const RowSparse& K, const ConstRowRef& dx, const std::vector<Eigen::Index>& worse,
                             const std::vector<unsigned char>& zeroed, RowRef X, RowRef R) {
  const Eigen::Index m = X.cols();
  parallel_rows(X.rows(), m, host_threads(), [&](Eigen::Index begin, Eigen::Index end, int) {
    for (Eigen::Index i = begin; i < end; ++i) {
      for (const Eigen::Index j : worse) X(i, j) -= dx(i, j);
      if (!worse.empty())
        for (RowSparse::InnerIterator it(K, i); it; ++it)
          for (const Eigen::Index j : worse) R(i, j) += it.value() * dx(it.col(), j);
      for (Eigen::Index j = 0; j < m; ++j)
        if (zeroed[static_cast<std::size_t>(j)]) R(i, j) = 0.0;
    }
  });
}

}  // namespace morphcl
