#pragma once
// SPD test systems shared by the solver tests.
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace morphcl_test {

// The Laplacian K = D - A of a grid-like graph on free + anchored vertices, with random edge weights in [0.5, 2]
// and a few random long edges; anchors are every 100th vertex, and their rows and columns are removed (Dirichlet),
// which leaves an SPD #n by #n matrix. anchored = false keeps every vertex: a singular (PSD) Laplacian.
inline Eigen::SparseMatrix<double, Eigen::RowMajor> grid_laplacian(std::mt19937& rng, int n, bool anchored = true) {
  int total = n;
  if (anchored)
    while (total - (total + 99) / 100 != n) ++total;
  const auto is_anchor = [&](int v) { return anchored && v % 100 == 0; };
  std::vector<int> index(static_cast<std::size_t>(total), -1);
  for (int v = 0, k = 0; v < total; ++v)
    if (!is_anchor(v)) index[static_cast<std::size_t>(v)] = k++;

  const int width = std::max(1, static_cast<int>(std::ceil(std::sqrt(static_cast<double>(total)))));
  std::uniform_real_distribution<double> weight(0.5, 2.0);
  std::uniform_int_distribution<int> vertex(0, total - 1);
  std::vector<Eigen::Triplet<double>> t;
  std::vector<double> degree(static_cast<std::size_t>(n), 0.0);
  const auto edge = [&](int u, int v) {
    if (u == v) return;
    const double w = weight(rng);
    const int iu = index[static_cast<std::size_t>(u)], iv = index[static_cast<std::size_t>(v)];
    if (iu >= 0) degree[static_cast<std::size_t>(iu)] += w;
    if (iv >= 0) degree[static_cast<std::size_t>(iv)] += w;
    if (iu >= 0 && iv >= 0) {
      t.emplace_back(iu, iv, -w);
      t.emplace_back(iv, iu, -w);
    }
  };
  for (int v = 0; v < total; ++v) {
    if ((v + 1) % width != 0 && v + 1 < total) edge(v, v + 1);
    if (v + width < total) edge(v, v + width);
  }
  for (int e = 0; e < total / 50; ++e) edge(vertex(rng), vertex(rng));
  for (int i = 0; i < n; ++i) t.emplace_back(i, i, degree[static_cast<std::size_t>(i)]);
  Eigen::SparseMatrix<double, Eigen::RowMajor> K(n, n);
  K.setFromTriplets(t.begin(), t.end());
  return K;
}

/// A lower bound on the smallest eigenvalue of an SPD matrix (for morphcl::solution_difference_bound): inverse
/// iteration on its sparse Cholesky factor gives a Rayleigh quotient λ and a residual ‖K v − λ v‖, and some eigenvalue
/// lies within that residual of λ; once the iteration has converged it is the smallest. Returns λ − residual, which
/// errs low (a looser bound) where the iteration has not converged.
template <class Sparse>
double smallest_eigenvalue(const Sparse& K) {
  const Eigen::SparseMatrix<double> A = K;
  Eigen::SimplicialLLT<Eigen::SparseMatrix<double>> llt(A);
  if (llt.info() != Eigen::Success) return 0;
  Eigen::VectorXd v(A.rows());
  for (Eigen::Index i = 0; i < v.size(); ++i) v(i) = 1 + 0.5 * std::sin(0.7 * static_cast<double>(i));
  v.normalize();
  double lambda = 0, residual = 0;
  for (int iteration = 0; iteration < 500; ++iteration) {
    v = llt.solve(v).normalized();
    const Eigen::VectorXd Kv = A * v;
    lambda = v.dot(Kv);
    residual = (Kv - lambda * v).norm();
    if (residual <= 1e-9 * lambda) break;
  }
  return lambda - residual;
}

}  // namespace morphcl_test
