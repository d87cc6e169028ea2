#pragma once
// Sorting a mesh's keyed elements (faces, edges, sides of elements) by their least vertex first (private to the
// library).
#include <algorithm>
#include <cstddef>
#include <functional>
#include <vector>

namespace morphcl::detail {

/// Sorts `items` by `less`, where least(item), a vertex >= 0, is the first thing `less` compares: a bucket sort on
/// that vertex, then each bucket (a vertex's few faces or edges) by `less`. Linear in the items where std::sort of a
/// million faces' edges was a quarter of `morphcl info` (introsort fell back to heap sort on a grid's regular keys).
/// A negative vertex sorts the whole list by `less` instead.
template <class T, class Least, class Less = std::less<T>>
void sort_by_least_vertex(std::vector<T>& items, Least least, Less less = Less()) {
  int n = 0;  // one past the greatest least vertex
  for (const T& x : items) {
    const int v = least(x);
    if (v < 0) {
      std::sort(items.begin(), items.end(), less);
      return;
    }
    n = std::max(n, v + 1);
  }
  std::vector<std::size_t> start(static_cast<std::size_t>(n) + 2, 0);
  for (const T& x : items) ++start[static_cast<std::size_t>(least(x)) + 2];
  for (std::size_t v = 2; v < start.size(); ++v) start[v] += start[v - 1];
  std::vector<T> sorted(items.size());
  for (const T& x : items) sorted[start[static_cast<std::size_t>(least(x)) + 1]++] = x;
  for (std::size_t v = 0; v + 1 < start.size(); ++v)
    std::sort(sorted.begin() + static_cast<std::ptrdiff_t>(start[v]),
              sorted.begin() + static_cast<std::ptrdiff_t>(start[v + 1]), less);
  items.swap(sorted);
}

}  // namespace morphcl::detail
