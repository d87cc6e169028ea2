// Built-in corresponding shapes.
#include "morphcl/builtin_shapes.hpp"

#include <array>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

namespace morphcl {

Shape icosphere(int subdivisions) {
  const double p = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, p, 0}, {1, p, 0},  {-1, -p, 0}, {1, -p, 0}, {0, -1, p},  {0, 1, p},
                                    {0, -1, -p}, {0, 1, -p}, {p, 0, -1},  {p, 0, 1},  {-p, 0, -1}, {-p, 0, 1}};
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& x : v) x.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    // Each edge's midpoint is made once, so neighbouring faces share it.
    std::map<std::pair<int, int>, int> midpoint;
    const auto mid = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      const int index = static_cast<int>(v.size()) - 1;
      midpoint.emplace(key, index);
      return index;
    };
    std::vector<std::array<int, 3>> next;
    next.reserve(f.size() * 4);
    for (const auto& t : f) {
      const int ab = mid(t[0], t[1]), bc = mid(t[1], t[2]), ca = mid(t[2], t[0]);
      next.push_back({t[0], ab, ca});
      next.push_back({t[1], bc, ab});
      next.push_back({t[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    f.swap(next);
  }
  Shape shape;
  shape.V.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i) shape.V.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
  shape.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i)
    for (int c = 0; c < 3; ++c) shape.F(static_cast<Eigen::Index>(i), c) = f[i][c];
  shape.source = "<built-in icosphere " + std::to_string(subdivisions) + ">";
  return shape;
}

Shape bumpy_copy(const Shape& sphere, double angle) {
  Shape out = sphere;
  const Eigen::Matrix3d rotation = Eigen::Matrix3d{{std::cos(angle), -std::sin(angle), 0},
                                                   {std::sin(angle), std::cos(angle), 0},
                                                   {0, 0, 1}};
  for (Eigen::Index i = 0; i < out.V.rows(); ++i) {
    const Eigen::Vector3d x = sphere.V.row(i).transpose();
    const double bump = 1.0 + 0.25 * std::sin(4.0 * x.x()) * std::cos(3.0 * x.y()) + 0.15 * x.z() * x.z();
    const Eigen::Vector3d stretched(1.3 * x.x(), 0.8 * x.y(), 1.1 * x.z());
    out.V.row(i) = (rotation * (bump * stretched)).transpose();
  }
  out.source = "<built-in bumpy copy>";
  return out;
}

Shape squashed_copy(const Shape& sphere) {
  Shape out = sphere;
  out.V.col(0) *= 1.6;
  out.V.col(2) *= 0.45;
  out.source = "<built-in squashed copy>";
  return out;
}

}  // namespace morphcl
