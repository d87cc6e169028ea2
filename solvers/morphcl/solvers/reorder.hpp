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
  // The pattern as compressed adjacency lists, each in the order A's entries are met (either storage order works
  // for a symmetric pattern): no list of its own per vertex.
  std::vector<int> ptr(static_cast<std::size_t>(n) + 1, 0), adjacent;
  for (Eigen::Index o = 0; o < A.outerSize(); ++o)
    for (typename Matrix::InnerIterator it(A, o); it; ++it)
      if (it.row() != it.col()) ++ptr[static_cast<std::size_t>(it.row()) + 1];
  for (int v = 0; v < n; ++v) ptr[static_cast<std::size_t>(v) + 1] += ptr[static_cast<std::size_t>(v)];
  adjacent.resize(static_cast<std::size_t>(ptr[static_cast<std::size_t>(n)]));
  {
    std::vector<int> fill(ptr.begin(), ptr.end() - 1);
    for (Eigen::Index o = 0; o < A.outerSize(); ++o)
      for (typename Matrix::InnerIterator it(A, o); it; ++it)
        if (it.row() != it.col())
          adjacent[static_cast<std::size_t>(fill[static_cast<std::size_t>(it.row())]++)] = static_cast<int>(it.col());
  }
  const auto degree = [&](int v) {
    return ptr[static_cast<std::size_t>(v) + 1] - ptr[static_cast<std::size_t>(v)];
  };
  // The vertices by degree, ties in index order (a counting sort: stable).
  int max_degree = 0;
  for (int v = 0; v < n; ++v) max_degree = std::max(max_degree, degree(v));
  std::vector<int> first(static_cast<std::size_t>(max_degree) + 2, 0), by_degree(static_cast<std::size_t>(n));
  for (int v = 0; v < n; ++v) ++first[static_cast<std::size_t>(degree(v)) + 1];
  for (int d = 0; d <= max_degree; ++d) first[static_cast<std::size_t>(d) + 1] += first[static_cast<std::size_t>(d)];
  for (int v = 0; v < n; ++v) by_degree[static_cast<std::size_t>(first[static_cast<std::size_t>(degree(v))]++)] = v;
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
      // v's unseen neighbours join in order of degree, ties as met (an insertion sort: stable, and the lists are
      // short).
      const std::size_t begin = order.size();
      for (int k = ptr[static_cast<std::size_t>(v)]; k < ptr[static_cast<std::size_t>(v) + 1]; ++k) {
        const int u = adjacent[static_cast<std::size_t>(k)];
        if (seen[static_cast<std::size_t>(u)]) continue;
        seen[static_cast<std::size_t>(u)] = 1;
        order.push_back(u);
        for (std::size_t j = order.size() - 1; j > begin && degree(order[j - 1]) > degree(order[j]); --j)
          std::swap(order[j - 1], order[j]);
      }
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
