#pragma once
// Reverse Cuthill–McKee ordering: renumbers the unknowns of a sparse symmetric matrix so that neighbours get
// nearby numbers (a small bandwidth), which keeps a sparse product's reads of its neighbours' rows in cache.
#include <Eigen/SparseCore>
#include <algorithm>
#include <vector>

namespace morphcl {

/// The new order of A's rows (order[k] = the old index of new row k), a permutation of 0 .. n - 1. Each
/// connected part of A's pattern is numbered breadth-first from a vertex of least degree, neighbours in order of
/// degree, and the whole order is reversed (George's reversal, which shrinks the profile). A's pattern must be
/// symmetric; its values are ignored.
template <class Matrix>
std::vector<int> reverse_cuthill_mckee(const Matrix& A) {
  const int n = static_cast<int>(A.rows());
  // The pattern as adjacency lists (either storage order works for a symmetric pattern).
  std::vector<std::vector<int>> adjacent(static_cast<std::size_t>(n));
  for (Eigen::Index o = 0; o < A.outerSize(); ++o)
    for (typename Matrix::InnerIterator it(A, o); it; ++it)
      if (it.row() != it.col()) adjacent[static_cast<std::size_t>(it.row())].push_back(static_cast<int>(it.col()));
  const auto degree = [&](int v) { return adjacent[static_cast<std::size_t>(v)].size(); };
  std::vector<int> by_degree(static_cast<std::size_t>(n));
  for (int v = 0; v < n; ++v) by_degree[static_cast<std::size_t>(v)] = v;
  std::stable_sort(by_degree.begin(), by_degree.end(), [&](int a, int b) { return degree(a) < degree(b); });
  std::vector<char> seen(static_cast<std::size_t>(n), 0);
  std::vector<int> order;
  order.reserve(static_cast<std::size_t>(n));
  for (const int start : by_degree) {
    if (seen[static_cast<std::size_t>(start)]) continue;
    seen[static_cast<std::size_t>(start)] = 1;
    std::size_t head = order.size();
    order.push_back(start);
    while (head < order.size()) {
      const int v = order[head++];
      std::vector<int> next;
      for (const int u : adjacent[static_cast<std::size_t>(v)])
        if (!seen[static_cast<std::size_t>(u)]) {
          seen[static_cast<std::size_t>(u)] = 1;
          next.push_back(u);
        }
      std::stable_sort(next.begin(), next.end(), [&](int a, int b) { return degree(a) < degree(b); });
      order.insert(order.end(), next.begin(), next.end());
    }
  }
  std::reverse(order.begin(), order.end());
  return order;
}

/// The largest |i - j| over A's nonzeros.
template <class Matrix>
int bandwidth(const Matrix& A) {
  int widest = 0;
  for (Eigen::Index o = 0; o < A.outerSize(); ++o)
    for (typename Matrix::InnerIterator it(A, o); it; ++it)
      widest = std::max(widest, static_cast<int>(it.row() > it.col() ? it.row() - it.col() : it.col() - it.row()));
  return widest;
}

}  // namespace morphcl
