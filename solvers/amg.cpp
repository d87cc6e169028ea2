// The host setup of the smoothed-aggregation hierarchy (see morphcl/amg.hpp).
#include "morphcl/solvers/amg.hpp"

#include <Eigen/Cholesky>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "morphcl/error.hpp"
#include "morphcl/parallel_rows.hpp"

namespace morphcl {

// The coarsest level factored densely up to kDenseCoarseRows rows, sparsely beyond: a level that aggregation could
// not shrink (a strength under which no connection is strong, say) may be the whole system, whose dense factor
// would take #n^2 doubles and #n^3 / 3 operations (5 GB and hours at 26 000 rows).
constexpr Eigen::Index kDenseCoarseRows = 1000;

struct AmgCoarseSolver {
  Eigen::LLT<Eigen::MatrixXd> llt;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
  Eigen::Index rows = 0;
  bool sparse() const { return rows > kDenseCoarseRows; }
};

namespace {

using Matrix = AmgLevel::Matrix;

// A B by ranges of A's rows on the host's threads (Eigen's sparse product runs on one), stitched in row order: each
// row of the product depends on its row of A alone, so the result is A * B's, entry for entry.
Matrix product(const Matrix& A, const Matrix& B) {
  const int threads = host_threads();
  std::vector<Matrix> parts(static_cast<std::size_t>(threads));
  parallel_rows(A.rows(), std::max<Eigen::Index>(1, A.nonZeros() / std::max<Eigen::Index>(1, A.rows())), threads,
                [&](Eigen::Index begin, Eigen::Index end, int part) {
                  parts[static_cast<std::size_t>(part)] = A.middleRows(begin, end - begin) * B;
                });
  // One part: the whole product (parallel_rows ran it alone, on this thread).
  if (parts[0].rows() == A.rows()) {
    Matrix C;
    C.swap(parts[0]);  // not std::move: a copy for Eigen's sparse matrices
    return C;
  }
  Eigen::Index nnz = 0;
  for (const Matrix& p : parts) nnz += p.nonZeros();
  Matrix C(A.rows(), B.cols());
  C.resizeNonZeros(nnz);
  Eigen::Index row = 0, at = 0;
  C.outerIndexPtr()[0] = 0;
  for (Matrix& p : parts) {
    p.makeCompressed();
    std::copy(p.innerIndexPtr(), p.innerIndexPtr() + p.nonZeros(), C.innerIndexPtr() + at);
    std::copy(p.valuePtr(), p.valuePtr() + p.nonZeros(), C.valuePtr() + at);
    for (Eigen::Index i = 0; i < p.rows(); ++i)
      C.outerIndexPtr()[row + i + 1] = static_cast<int>(at + p.outerIndexPtr()[i + 1]);
    row += p.rows();
    at += p.nonZeros();
  }
  return C;
}

// The smoothed prolongator P = (I - diag(scale) A) T for the tentative T whose row j holds t(j) in column agg[j]
// (no entry where has_t[j] is 0), row by row on the host's threads: row i sums a_ij t(j) per aggregate over its
// neighbours j, in A's order (the sums of the sparse product A T), and entries that are exactly zero are dropped,
// as prune(0) drops them. One pass over A, without A T, T - diag(scale) A T and their copies.
Matrix smoothed_prolongator(const Matrix& A, const std::vector<int>& agg, const Eigen::VectorXd& t,
                            const std::vector<char>& has_t, const Eigen::VectorXd& scale, Eigen::Index n_coarse) {
  struct Part {
    std::vector<int> ptr{0}, col;
    std::vector<double> value;
  };
  const int threads = host_threads();
  std::vector<Part> parts(static_cast<std::size_t>(threads));
  parallel_rows(A.rows(), std::max<Eigen::Index>(1, A.nonZeros() / std::max<Eigen::Index>(1, A.rows())), threads,
                [&](Eigen::Index begin, Eigen::Index end, int part) {
                  Part& out = parts[static_cast<std::size_t>(part)];
                  std::vector<std::pair<int, double>> row;  // (aggregate, sum of a_ij t(j))
                  for (Eigen::Index i = begin; i < end; ++i) {
                    row.clear();
                    for (Matrix::InnerIterator it(A, i); it; ++it) {
                      const auto j = static_cast<std::size_t>(it.col());
                      if (!has_t[j]) continue;
                      const int a = agg[j];
                      auto at = std::find_if(row.begin(), row.end(), [a](const auto& e) { return e.first == a; });
                      if (at == row.end()) {
                        row.emplace_back(a, 0.0);
                        at = row.end() - 1;
                      }
                      at->second += it.value() * t(static_cast<Eigen::Index>(j));
                    }
                    const auto own = static_cast<std::size_t>(i);
                    if (has_t[own] && std::none_of(row.begin(), row.end(),
                                                   [&](const auto& e) { return e.first == agg[own]; }))
                      row.emplace_back(agg[own], 0.0);  // t(i) alone: a row of A without its diagonal
                    std::sort(row.begin(), row.end());
                    for (const auto& [a, sum] : row) {
                      const double tentative = has_t[own] && a == agg[own] ? t(i) : 0.0;
                      const double value = tentative - scale(i) * sum;
                      if (value == 0) continue;
                      out.col.push_back(a);
                      out.value.push_back(value);
                    }
                    out.ptr.push_back(static_cast<int>(out.col.size()));
                  }
                });
  Eigen::Index nnz = 0;
  for (const Part& p : parts) nnz += static_cast<Eigen::Index>(p.col.size());
  Matrix P(A.rows(), n_coarse);
  P.resizeNonZeros(nnz);
  P.outerIndexPtr()[0] = 0;
  Eigen::Index row = 0, at = 0;
  for (const Part& p : parts) {
    std::copy(p.col.begin(), p.col.end(), P.innerIndexPtr() + at);
    std::copy(p.value.begin(), p.value.end(), P.valuePtr() + at);
    for (std::size_t k = 1; k < p.ptr.size(); ++k)
      P.outerIndexPtr()[row + static_cast<Eigen::Index>(k)] = static_cast<int>(at + p.ptr[k]);
    row += static_cast<Eigen::Index>(p.ptr.size()) - 1;
    at += static_cast<Eigen::Index>(p.col.size());
  }
  return P;
}

// rho(D^-1 A) from below by 20 steps of the power method on the symmetric D^-1/2 A D^-1/2 (the same spectrum),
// with a 5% margin, capped by Gershgorin's bound max_i sum_j |a_ij| / a_ii, which can never be too small.
double spectral_radius(const Matrix& A, const Eigen::VectorXd& diagonal) {
  const Eigen::Index n = A.rows();
  double gershgorin = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    double sum = 0;
    for (Matrix::InnerIterator it(A, i); it; ++it) sum += std::abs(it.value());
    gershgorin = std::max(gershgorin, sum / diagonal(i));
  }
  if (n == 0) return 1;
  const Eigen::VectorXd s = diagonal.cwiseSqrt().cwiseInverse();
  // A fixed, irregular start: no eigenvector of a mesh Laplacian is orthogonal to it in practice.
  Eigen::VectorXd v(n);
  for (Eigen::Index i = 0; i < n; ++i) v(i) = 1.0 + 0.5 * std::sin(0.7 * static_cast<double>(i) + 0.3);
  v.normalize();
  double lambda = 0;
  Eigen::VectorXd u(n), w(n);
  for (int k = 0; k < 20; ++k) {
    // w = S A S v, by row ranges on the host's threads (each row's sum as Eigen's, in its order).
    u = s.cwiseProduct(v);
    parallel_rows(n, std::max<Eigen::Index>(1, A.nonZeros() / n), host_threads(),
                  [&](Eigen::Index begin, Eigen::Index end, int) {
                    for (Eigen::Index i = begin; i < end; ++i) {
                      double sum = 0;
                      for (Matrix::InnerIterator it(A, i); it; ++it) sum += it.value() * u(it.col());
                      w(i) = s(i) * sum;
                    }
                  });
    lambda = v.dot(w);
    const double norm = w.norm();
    if (!(norm > 0)) break;
    v = w / norm;
  }
  return std::min(gershgorin, 1.05 * lambda > 0 ? 1.05 * lambda : gershgorin);
}

// The aggregate of every row (PyAMG's standard aggregation): first, every row whose strong neighbours are all
// free forms an aggregate with them; then the rows left join the aggregate of their strongest neighbour placed in
// the first pass; then what is still left forms aggregates with its free strong neighbours (a row without strong
// neighbours alone). Returns the number of aggregates.
int aggregate(const Matrix& A, const Eigen::VectorXd& diagonal, double theta, std::vector<int>& agg) {
  const Eigen::Index n = A.rows();
  // The strong neighbours of every row, in compressed rows: row i's are links[begin[i], begin[i + 1]).
  std::vector<std::pair<int, double>> links;
  links.reserve(static_cast<std::size_t>(A.nonZeros()));
  std::vector<std::size_t> begin(static_cast<std::size_t>(n) + 1, 0);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Matrix::InnerIterator it(A, i); it; ++it) {
      const Eigen::Index j = it.col();
      if (j == i) continue;
      const double s = std::abs(it.value());
      if (s >= theta * std::sqrt(diagonal(i) * diagonal(j))) links.push_back({static_cast<int>(j), s});
    }
    begin[static_cast<std::size_t>(i) + 1] = links.size();
  }
  struct Row {
    const std::pair<int, double>* from;
    const std::pair<int, double>* to;
    const std::pair<int, double>* begin() const { return from; }
    const std::pair<int, double>* end() const { return to; }
    bool empty() const { return from == to; }
  };
  const auto strong = [&](Eigen::Index i) {
    const auto* base = links.data();
    return Row{base + begin[static_cast<std::size_t>(i)], base + begin[static_cast<std::size_t>(i) + 1]};
  };
  agg.assign(static_cast<std::size_t>(n), -1);
  int count = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Row nb = strong(i);
    if (agg[static_cast<std::size_t>(i)] >= 0 || nb.empty()) continue;
    bool free = true;
    for (const auto& [j, s] : nb) free = free && agg[static_cast<std::size_t>(j)] < 0;
    if (!free) continue;
    agg[static_cast<std::size_t>(i)] = count;
    for (const auto& [j, s] : nb) agg[static_cast<std::size_t>(j)] = count;
    ++count;
  }
  const std::vector<int> first = agg;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (agg[static_cast<std::size_t>(i)] >= 0) continue;
    double best = -1;
    for (const auto& [j, s] : strong(i))
      if (first[static_cast<std::size_t>(j)] >= 0 && s > best) {
        best = s;
        agg[static_cast<std::size_t>(i)] = first[static_cast<std::size_t>(j)];
      }
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    if (agg[static_cast<std::size_t>(i)] >= 0) continue;
    agg[static_cast<std::size_t>(i)] = count;
    for (const auto& [j, s] : strong(i))
      if (agg[static_cast<std::size_t>(j)] < 0) agg[static_cast<std::size_t>(j)] = count;
    ++count;
  }
  return count;
}

Eigen::VectorXd checked_diagonal(const Matrix& A) {
  Eigen::VectorXd d = A.diagonal();
  for (Eigen::Index i = 0; i < d.size(); ++i)
    if (!(d(i) > 0) || !std::isfinite(d(i)))
      throw Error(Exit::data, "amg_setup: diagonal entry " + std::to_string(i) + " is " + pcg_ops::number(d(i)) +
                                  ", not positive: the matrix is not SPD");
  return d;
}

}  // namespace

double AmgHierarchy::operator_complexity() const {
  if (levels.empty() || levels.front().A.nonZeros() == 0) return 1;
  double total = 0;
  for (const auto& l : levels) total += static_cast<double>(l.A.nonZeros());
  return total / static_cast<double>(levels.front().A.nonZeros());
}

Eigen::MatrixXd AmgHierarchy::coarse_solve(const Eigen::MatrixXd& B) const {
  if (!coarse || B.rows() != coarse->rows)
    throw Error(Exit::software, "AmgHierarchy::coarse_solve: " + std::to_string(B.rows()) + " rows, the coarsest level has " +
                                    std::to_string(coarse ? coarse->rows : 0));
  if (B.rows() == 0) return B;
  if (coarse->sparse()) return coarse->ldlt.solve(B);
  return coarse->llt.solve(B);
}

std::string AmgHierarchy::describe() const {
  std::string rows;
  for (std::size_t l = 0; l < levels.size(); ++l)
    rows += (l ? ", " : "") + std::to_string(levels[l].A.rows());
  char text[160];
  std::snprintf(text, sizeof text, "%d level%s (%s rows), operator complexity %.2f, setup %.3f s", n_levels(),
                n_levels() == 1 ? "" : "s", rows.c_str(), operator_complexity(), setup_seconds);
  return text;
}

AmgHierarchy amg_setup(const Matrix& A0, const AmgOptions& options, const Eigen::VectorXd& near_null) {
  const auto start = std::chrono::steady_clock::now();
  if (A0.rows() != A0.cols())
    throw Error(Exit::data, "amg_setup: the matrix is " + std::to_string(A0.rows()) + " by " +
                                std::to_string(A0.cols()) + ", not square");
  if (!(options.strength >= 0) || options.coarse_rows < 1 || options.max_levels < 1)
    throw Error(Exit::usage, "amg_setup: strength must be non-negative, coarse_rows and max_levels positive");
  if (near_null.size() != 0 && near_null.size() != A0.rows())
    throw Error(Exit::data, "amg_setup: a near-null vector of " + std::to_string(near_null.size()) + " values for " +
                                std::to_string(A0.rows()) + " rows");
  AmgHierarchy h;
  // Eigen 3.4's sparse matrices have no move constructor: std::move copies them. So the levels are filled where
  // they lie (room for any likely depth: a vector that grew would copy every level), and matrices change hands by
  // swap.
  h.levels.reserve(static_cast<std::size_t>(std::min(options.max_levels, 64)));
  Matrix A = A0;
  A.makeCompressed();
  Eigen::VectorXd b = near_null.size() ? near_null : Eigen::VectorXd::Ones(A0.rows());
  for (;;) {
    h.levels.emplace_back();
    AmgLevel& level = h.levels.back();
    const Eigen::VectorXd d = checked_diagonal(A);
    level.rho = spectral_radius(A, d);
    const double omega = options.smoother_weight / level.rho;
    level.smoother.resize(static_cast<std::size_t>(A.rows()));
    for (Eigen::Index i = 0; i < A.rows(); ++i) level.smoother[static_cast<std::size_t>(i)] = omega / d(i);
    const bool last = A.rows() <= options.coarse_rows || h.n_levels() + 1 >= options.max_levels;
    std::vector<int> agg;
    const int n_coarse = last ? 0 : aggregate(A, d, options.strength, agg);
    // Coarsening that no longer shrinks the level (below 90%) would only add levels: factor this one instead.
    level.near_null = b;
    if (last || n_coarse == 0 || n_coarse > 0.9 * static_cast<double>(A.rows())) {
      level.A.swap(A);
      break;
    }
    // The tentative prolongator: the near-null vector on each aggregate, normalised (for the constant,
    // 1 / sqrt(|aggregate|)); the coarse level's near-null vector is the aggregates' norms.
    Eigen::VectorXd norm2 = Eigen::VectorXd::Zero(n_coarse);
    for (std::size_t i = 0; i < agg.size(); ++i) norm2(agg[i]) += b(static_cast<Eigen::Index>(i)) * b(static_cast<Eigen::Index>(i));
    const Eigen::VectorXd coarse_b = norm2.cwiseSqrt();
    Eigen::VectorXd t(A.rows());
    std::vector<char> has_t(agg.size());
    for (std::size_t i = 0; i < agg.size(); ++i) {
      has_t[i] = coarse_b(agg[i]) > 0;
      t(static_cast<Eigen::Index>(i)) = has_t[i] ? b(static_cast<Eigen::Index>(i)) / coarse_b(agg[i]) : 0.0;
    }
    // One damped Jacobi step smooths it: P = (I - omega_p D^-1 A) T.
    const double omega_p = options.prolongator_weight / level.rho;
    const Eigen::VectorXd scale = (omega_p * d.cwiseInverse()).eval();
    Matrix P = smoothed_prolongator(A, agg, t, has_t, scale, n_coarse);
    Matrix R = P.transpose();
    R.makeCompressed();
    Matrix AP = product(A, P);
    Matrix Ac = product(R, AP);
    // The Galerkin product is symmetric in exact arithmetic; make it so in floating point too.
    Matrix Act = Ac.transpose();
    Ac = 0.5 * (Ac + Act);
    Ac.prune(0.0);
    Ac.makeCompressed();
    level.A.swap(A);
    level.P.swap(P);
    level.R.swap(R);
    level.aggregate = std::move(agg);
    A.swap(Ac);
    b = coarse_b;
  }
  auto coarse = std::make_shared<AmgCoarseSolver>();
  const Matrix& Ac = h.levels.back().A;
  coarse->rows = Ac.rows();
  bool factored = true;
  if (coarse->sparse()) {
    coarse->ldlt.compute(Eigen::SparseMatrix<double>(Ac));
    // LDLT factors a symmetric indefinite matrix too: positive definite means every pivot is positive.
    factored = coarse->ldlt.info() == Eigen::Success && (coarse->ldlt.vectorD().array() > 0).all();
  } else if (coarse->rows > 0) {
    coarse->llt.compute(Eigen::MatrixXd(Ac));
    factored = coarse->llt.info() == Eigen::Success;
  }
  if (!factored)
    throw Error(Exit::software, "amg_setup: the coarsest operator (" + std::to_string(Ac.rows()) +
                                    " rows) is not positive definite: the matrix is not SPD");
  h.coarse = std::move(coarse);
  h.setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return h;
}

}  // namespace morphcl
