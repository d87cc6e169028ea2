#pragma once
// The Eigen (double) backend of batched_pcg: the reference every other backend is checked against.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "morphcl/solvers/batched_pcg.hpp"
#include "morphcl/parallel_rows.hpp"

namespace morphcl {

class EigenBackend {
 public:
  using Index = Eigen::Index;
  /// #n by #n, compressed rows: one pass over A's rows serves every column of the block.
  using Matrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;
  /// #n by #m, row-major: row i's #m values are contiguous.
  using Block = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  /// #n inverse diagonal.
  using Vector = Eigen::VectorXd;
  using Columns = std::vector<double>;
  using Mask = std::vector<unsigned char>;
  using HostMatrix = Matrix;
  using HostBlock = Block;

  /// threads: how many std::threads share a large operation (1 = serial).
  explicit EigenBackend(int threads = 2) : threads_(std::max(1, threads)) {}

  Index rows(const Matrix& A) const {
    if (A.rows() != A.cols())
      throw Error(Exit::data,
                  "batched_pcg: A is " + std::to_string(A.rows()) + " by " + std::to_string(A.cols()) + ", not square");
    return A.rows();
  }
  Index rows(const Block& X) const { return X.rows(); }
  Index cols(const Block& X) const { return X.cols(); }
  Block make_block(Index n, Index m) const { return Block::Zero(n, m); }
  /// Zero-filled as make_block: the host's fill is cheap beside its products, and a reference stays deterministic.
  Block scratch_block(Index n, Index m) const { return make_block(n, m); }

  Vector inverse_diagonal(const Matrix& A) const {
    Vector d = A.diagonal();
    Vector dinv(d.size());
    for (Index i = 0; i < d.size(); ++i)
      dinv(i) = d(i) > 0 ? 1.0 / d(i) : (d(i) == 0 ? std::numeric_limits<double>::infinity() : -1.0);
    return dinv;
  }
  Index first_bad_diagonal(const Vector& dinv) const {
    for (Index i = 0; i < dinv.size(); ++i)
      if (!(dinv(i) > 0) || !std::isfinite(dinv(i))) return i;
    return -1;
  }

  /// Y_j = A X_j for the active columns.
  void spmm(const Matrix& A, const Block& X, Block& Y, const Mask& active) { product(A, X, Y, active, nullptr); }

  /// Q_j = A P_j and pq_j = P_jᵀ Q_j in one pass: each row of Q is dotted while it is still in cache.
  void spmm_dots(const Matrix& A, const Block& P, Block& Q, Columns& pq, const Mask& active) {
    product(A, P, Q, active, &pq);
  }

  /// X_j += alpha_j P_j, R_j -= alpha_j Q_j and rr_j = R_jᵀ R_j in one pass.
  void update_solution(const Columns& alpha, const Block& P, const Block& Q, Block& X, Block& R, Columns& rr,
                       const Mask& active) {
    auto partial = partial_sums(X.cols());
    for_each_entry(R, active, partial, [&](Index i, Index j, double* s) {
      const double a = alpha[static_cast<std::size_t>(j)];
      X(i, j) += a * P(i, j);
      const double r = R(i, j) - a * Q(i, j);
      R(i, j) = r;
      s[j] += r * r;
    });
    reduce(partial, rr);
  }

  /// Z_j = dinv ∘ R_j and rz_j = R_jᵀ Z_j in one pass.
  void precondition_dots(const Vector& dinv, const Block& R, Block& Z, Columns& rz, const Mask& active) {
    auto partial = partial_sums(R.cols());
    for_each_entry(Z, active, partial, [&](Index i, Index j, double* s) {
      const double z = dinv(i) * R(i, j);
      Z(i, j) = z;
      s[j] += R(i, j) * z;
    });
    reduce(partial, rz);
  }

  /// R = B - A X for every column.
  void residual(const Matrix& A, const Block& B, const Block& X, Block& R) {
    spmm(A, X, R, Mask(static_cast<std::size_t>(X.cols()), 1));
    R = B - R;
  }

  /// out_j = X_jᵀ Y_j for the active columns.
  void dots(const Block& X, const Block& Y, Columns& out, const Mask& active) {
    const auto cols = active_columns(active);
    const Index m = X.cols();
    auto partial = partial_sums(m);
    const double* x = X.data();
    const double* y = Y.data();
    const auto row_range = [&](Index begin, Index end, int part) {
      double* s = partial[static_cast<std::size_t>(part)].data();
      for (Index i = begin; i < end; ++i) {
        const double* xi = x + i * m;
        const double* yi = y + i * m;
        if (cols.all)
          for (Index j = 0; j < m; ++j) s[j] += xi[j] * yi[j];
        else
          for (Index j : cols.list) s[j] += xi[j] * yi[j];
      }
    };
    parallel_rows(X.rows(), cols.count, row_range);
    reduce(partial, out);
  }

  /// Y_j += alpha_j X_j for the active columns.
  void axpy_columns(const Columns& alpha, const Block& X, Block& Y, const Mask& active) {
    for_each_entry(Y, active, no_sums_,
                   [&](Index i, Index j, double*) { Y(i, j) += alpha[static_cast<std::size_t>(j)] * X(i, j); });
  }

  /// Y_j = X_j + beta_j Y_j for the active columns.
  void xpay_columns(const Block& X, const Columns& beta, Block& Y, const Mask& active) {
    for_each_entry(Y, active, no_sums_,
                   [&](Index i, Index j, double*) { Y(i, j) = X(i, j) + beta[static_cast<std::size_t>(j)] * Y(i, j); });
  }

  /// Z_j = dinv ∘ R_j for the active columns.
  void apply_jacobi(const Vector& dinv, const Block& R, Block& Z, const Mask& active) {
    for_each_entry(Z, active, no_sums_, [&](Index i, Index j, double*) { Z(i, j) = dinv(i) * R(i, j); });
  }

  void copy_columns(const Block& X, Block& Y, const Mask& active) {
    for_each_entry(Y, active, no_sums_, [&](Index i, Index j, double*) { Y(i, j) = X(i, j); });
  }

  void zero_columns(Block& X, const Mask& which) {
    for_each_entry(X, which, no_sums_, [&](Index i, Index j, double*) { X(i, j) = 0; });
  }

  // ---- The operations of the multigrid cycle (amg.hpp) ----

  Matrix upload_matrix(const HostMatrix& A) const { return A; }
  Vector upload_vector(const std::vector<double>& v) const {
    return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Index>(v.size()));
  }
  HostBlock download_block(const Block& X) const { return X; }
  void write_block(const HostBlock& X, Block& Y) const { Y = X; }

  /// R_j = B_j - A X_j for the active columns.
  void residual_columns(const Matrix& A, const Block& B, const Block& X, Block& R, const Mask& active) {
    product(A, X, R, active, nullptr);
    for_each_entry(R, active, no_sums_, [&](Index i, Index j, double*) { R(i, j) = B(i, j) - R(i, j); });
  }
  /// Y_j = X_j + w ∘ (B_j - A X_j) for the active columns (Y must not be X).
  void jacobi_sweep(const Matrix& A, const Vector& w, const Block& B, const Block& X, Block& Y, const Mask& active) {
    product(A, X, Y, active, nullptr);
    for_each_entry(Y, active, no_sums_,
                   [&](Index i, Index j, double*) { Y(i, j) = X(i, j) + w(i) * (B(i, j) - Y(i, j)); });
  }
  /// Y_j = R X_j for the active columns, R rectangular.
  void restrict_columns(const Matrix& R, const Block& X, Block& Y, const Mask& active) {
    product(R, X, Y, active, nullptr);
  }
  /// X_j += P Xc_j for the active columns, P rectangular.
  void prolong_add(const Matrix& P, const Block& Xc, Block& X, const Mask& active) {
    Block T = Block::Zero(P.rows(), Xc.cols());
    product(P, Xc, T, active, nullptr);
    for_each_entry(X, active, no_sums_, [&](Index i, Index j, double*) { X(i, j) += T(i, j); });
  }
  /// R_j = B_j - A (w ∘ B_j) for the active columns: the residual of one damped Jacobi sweep from zero.
  void jacobi_residual(const Matrix& A, const Vector& w, const Block& B, Block& R, const Mask& active) {
    const Block start = w.asDiagonal() * B;
    product(A, start, R, active, nullptr);
    for_each_entry(R, active, no_sums_, [&](Index i, Index j, double*) { R(i, j) = B(i, j) - R(i, j); });
  }
  /// X_j = w ∘ B_j + P Xc_j for the active columns, P rectangular: that sweep's iterate, corrected.
  void prolong_jacobi(const Matrix& P, const Block& Xc, const Vector& w, const Block& B, Block& X,
                      const Mask& active) {
    Block T = Block::Zero(P.rows(), Xc.cols());
    product(P, Xc, T, active, nullptr);
    for_each_entry(X, active, no_sums_, [&](Index i, Index j, double*) { X(i, j) = w(i) * B(i, j) + T(i, j); });
  }
  /// jacobi_sweep, and by_j = B_jᵀ Y_j.
  void jacobi_sweep_dots(const Matrix& A, const Vector& w, const Block& B, const Block& X, Block& Y, Columns& by,
                         const Mask& active) {
    jacobi_sweep(A, w, B, X, Y, active);
    dots(B, Y, by, active);
  }

 private:
  struct ActiveColumns {
    bool all = true;
    Index count = 0;
    std::vector<Index> list;
  };

  static ActiveColumns active_columns(const Mask& active) {
    ActiveColumns c;
    for (std::size_t j = 0; j < active.size(); ++j)
      if (active[j]) c.list.push_back(static_cast<Index>(j));
    c.count = static_cast<Index>(c.list.size());
    c.all = c.list.size() == active.size();
    return c;
  }

  /// One #m row of zeros per thread, for sums reduced after the threads join.
  std::vector<Columns> partial_sums(Index m) const {
    return std::vector<Columns>(static_cast<std::size_t>(threads_), Columns(static_cast<std::size_t>(m), 0.0));
  }

  static void reduce(const std::vector<Columns>& partial, Columns& out) {
    out.assign(partial.front().size(), 0.0);
    for (const auto& s : partial)
      for (std::size_t j = 0; j < s.size(); ++j) out[j] += s[j];
  }

  /// Calls f(i, j, s) for every row i and active column j, with s the running sums of the thread that runs it
  /// (nullptr when `partial` is empty).
  template <class F>
  void for_each_entry(Block& Y, const Mask& active, std::vector<Columns>& partial, F&& f) {
    const auto cols = active_columns(active);
    const Index m = Y.cols();
    const auto row_range = [&](Index begin, Index end, int part) {
      double* s = partial.empty() ? nullptr : partial[static_cast<std::size_t>(part)].data();
      for (Index i = begin; i < end; ++i) {
        if (cols.all)
          for (Index j = 0; j < m; ++j) f(i, j, s);
        else
          for (Index j : cols.list) f(i, j, s);
      }
    };
    parallel_rows(Y.rows(), cols.count, row_range);
  }

  /// Y_j = A X_j for the active columns, and X_jᵀ Y_j into *dots when it is given.
  void product(const Matrix& A, const Block& X, Block& Y, const Mask& active, Columns* dots) {
    using Row = Eigen::Map<Eigen::Matrix<double, 1, Eigen::Dynamic>>;
    using ConstRow = Eigen::Map<const Eigen::Matrix<double, 1, Eigen::Dynamic>>;
    const auto cols = active_columns(active);
    const Index m = X.cols();
    const int* outer = A.outerIndexPtr();
    const int* inner = A.innerIndexPtr();
    const double* value = A.valuePtr();
    auto partial = dots ? partial_sums(m) : std::vector<Columns>();
    // A few columns (one shape's coordinates) leave too short a row for a dynamic loop: accumulate in registers.
    const auto fixed_width_rows = [&](auto width, Index begin, Index end, double* s) {
      constexpr Index kWidth = decltype(width)::value;
      for (Index i = begin; i < end; ++i) {
        double acc[kWidth] = {};
        for (int k = outer[i]; k < outer[i + 1]; ++k) {
          const double a = value[k];
          const double* xk = X.data() + Index(inner[k]) * kWidth;
          for (Index j = 0; j < kWidth; ++j) acc[j] += a * xk[j];
        }
        double* yi = Y.data() + i * kWidth;
        const double* xi = X.data() + i * kWidth;
        for (Index j = 0; j < kWidth; ++j) {
          yi[j] = acc[j];
          if (s) s[j] += xi[j] * acc[j];
        }
      }
    };
    const auto row_range = [&](Index begin, Index end, int part) {
      double* s = dots ? partial[static_cast<std::size_t>(part)].data() : nullptr;
      if (cols.all && m <= 4) {
        if (m == 1) fixed_width_rows(std::integral_constant<Index, 1>{}, begin, end, s);
        if (m == 2) fixed_width_rows(std::integral_constant<Index, 2>{}, begin, end, s);
        if (m == 3) fixed_width_rows(std::integral_constant<Index, 3>{}, begin, end, s);
        if (m == 4) fixed_width_rows(std::integral_constant<Index, 4>{}, begin, end, s);
        return;
      }
      for (Index i = begin; i < end; ++i) {
        if (cols.all) {
          // Whole rows as Eigen maps: explicitly vectorised, free of the aliasing doubts of raw pointers.
          Row yi(Y.data() + i * m, m);
          yi.setZero();
          for (int k = outer[i]; k < outer[i + 1]; ++k)
            yi.noalias() += value[k] * ConstRow(X.data() + Index(inner[k]) * m, m);
          if (s) Row(s, m) += yi.cwiseProduct(ConstRow(X.data() + i * m, m));
        } else {
          double* yi = Y.data() + i * m;
          for (Index j : cols.list) yi[j] = 0;
          for (int k = outer[i]; k < outer[i + 1]; ++k) {
            const double a = value[k];
            const double* xk = X.data() + Index(inner[k]) * m;
            for (Index j : cols.list) yi[j] += a * xk[j];
          }
          if (s)
            for (Index j : cols.list) s[j] += X(i, j) * yi[j];
        }
      }
    };
    parallel_rows(A.rows(), cols.count, row_range);
    if (dots) reduce(partial, *dots);
  }

  /// Runs body(begin, end, part) over row ranges (parallel_rows.hpp). Every operation decides from the same count, so
  /// a fused operation and its composition from primitives split their sums alike and round alike.
  template <class F>
  void parallel_rows(Index n, Index n_active_columns, const F& body) const {
    morphcl::parallel_rows(n, n_active_columns, threads_, body);
  }

  int threads_;
  std::vector<Columns> no_sums_;
};

}  // namespace morphcl
