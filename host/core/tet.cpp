// Tetrahedral meshes: volumes, the boundary surface, the edges.
#include "morphcl/tet.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <utility>
#include <vector>

#include "core/vertex_sort.hpp"

namespace morphcl {

Eigen::VectorXd tet_volumes(const Eigen::MatrixXd& V, const Eigen::MatrixXi& T) {
  Eigen::VectorXd volume(T.rows());
  for (Eigen::Index t = 0; t < T.rows(); ++t) {
    const Eigen::Vector3d a = V.row(T(t, 0)).transpose();
    const Eigen::Vector3d b = V.row(T(t, 1)).transpose() - a;
    const Eigen::Vector3d c = V.row(T(t, 2)).transpose() - a;
    const Eigen::Vector3d d = V.row(T(t, 3)).transpose() - a;
    volume(t) = b.cross(c).dot(d) / 6.0;
  }
  return volume;
}

Eigen::MatrixXi boundary_faces(const Eigen::MatrixXi& T) {
  // The faces of (a b c d) with outward normals when det[b - a, c - a, d - a] > 0.
  static const int kFace[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  struct Entry {
    std::array<int, 3> key;  // sorted vertices
    int order;               // 4 * tetrahedron + face
  };
  std::vector<Entry> entries;
  entries.reserve(static_cast<std::size_t>(T.rows()) * 4);
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int f = 0; f < 4; ++f) {
      std::array<int, 3> key{T(t, kFace[f][0]), T(t, kFace[f][1]), T(t, kFace[f][2])};
      std::sort(key.begin(), key.end());
      entries.push_back({key, static_cast<int>(4 * t + f)});
    }
  detail::sort_by_least_vertex(
      entries, [](const Entry& x) { return x.key[0]; },
      [](const Entry& x, const Entry& y) { return x.key != y.key ? x.key < y.key : x.order < y.order; });
  std::vector<int> once;
  for (std::size_t i = 0; i < entries.size();) {
    std::size_t j = i;
    while (j < entries.size() && entries[j].key == entries[i].key) ++j;
    if (j - i == 1) once.push_back(entries[i].order);
    i = j;
  }
  std::sort(once.begin(), once.end());
  Eigen::MatrixXi B(static_cast<Eigen::Index>(once.size()), 3);
  for (std::size_t k = 0; k < once.size(); ++k) {
    const int t = once[k] / 4, f = once[k] % 4;
    for (int c = 0; c < 3; ++c) B(static_cast<Eigen::Index>(k), c) = T(t, kFace[f][c]);
  }
  return B;
}

Eigen::MatrixXi tet_edges(const Eigen::MatrixXi& T) {
  std::vector<std::pair<int, int>> edges;
  edges.reserve(static_cast<std::size_t>(T.rows()) * 6);
  for (Eigen::Index t = 0; t < T.rows(); ++t)
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) edges.emplace_back(std::min(T(t, i), T(t, j)), std::max(T(t, i), T(t, j)));
  detail::sort_by_least_vertex(edges, [](const std::pair<int, int>& e) { return e.first; });
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  Eigen::MatrixXi E(static_cast<Eigen::Index>(edges.size()), 2);
  for (std::size_t k = 0; k < edges.size(); ++k) E.row(static_cast<Eigen::Index>(k)) << edges[k].first, edges[k].second;
  return E;
}

}  // namespace morphcl
