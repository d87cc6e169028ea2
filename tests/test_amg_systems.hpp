#pragma once
// Near-Neumann test systems of the multigrid tests: the unit-weight Laplacian of a side by side grid of vertices
// with only vertex 0 anchored (Dirichlet), the hardest case of the frame solves (one anchor, one pinned vertex).
#include <Eigen/SparseCore>
#include <vector>

namespace morphcl_test {

inline Eigen::SparseMatrix<double, Eigen::RowMajor> one_anchor_grid(int side) {
  const int total = side * side, n = total - 1;
  std::vector<Eigen::Triplet<double>> t;
  std::vector<double> degree(static_cast<std::size_t>(n), 0.0);
  const auto edge = [&](int u, int v) {
    const int iu = u - 1, iv = v - 1;  // vertex 0 is the anchor
    if (iu >= 0) degree[static_cast<std::size_t>(iu)] += 1;
    if (iv >= 0) degree[static_cast<std::size_t>(iv)] += 1;
    if (iu >= 0 && iv >= 0) {
      t.emplace_back(iu, iv, -1.0);
      t.emplace_back(iv, iu, -1.0);
    }
  };
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x) {
      const int v = y * side + x;
      if (x + 1 < side) edge(v, v + 1);
      if (y + 1 < side) edge(v, v + side);
    }
  for (int i = 0; i < n; ++i) t.emplace_back(i, i, degree[static_cast<std::size_t>(i)]);
  Eigen::SparseMatrix<double, Eigen::RowMajor> K(n, n);
  K.setFromTriplets(t.begin(), t.end());
  return K;
}

}  // namespace morphcl_test
