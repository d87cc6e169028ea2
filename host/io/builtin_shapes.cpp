// Built-in corresponding shapes.
#include "morphcl/io/builtin_shapes.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "morphcl/error.hpp"
#include "morphcl/frames.hpp"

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

Shape bent_arm(double bend, int segments) {
  const double width = 0.12;
  // The heading turns smoothly over the middle 40% of the centreline; its radius of curvature, at least
  // 0.4 / (1.5 bend), stays above half the width for bends up to 180 degrees, so the outline never crosses itself.
  std::vector<Eigen::Vector2d> centre, normal;
  Eigen::Vector2d c(0, 0);
  const double step = 1.0 / segments;
  for (int k = 0; k <= segments; ++k) {
    const double s = k * step;
    const double x = std::min(1.0, std::max(0.0, (s - 0.3) / 0.4));
    const double heading = bend * x * x * (3 - 2 * x);
    if (k > 0) {
      const double s_mid = (k - 0.5) * step;
      const double x_mid = std::min(1.0, std::max(0.0, (s_mid - 0.3) / 0.4));
      const double h_mid = bend * x_mid * x_mid * (3 - 2 * x_mid);
      c += step * Eigen::Vector2d(std::cos(h_mid), std::sin(h_mid));
    }
    centre.push_back(c);
    normal.emplace_back(-std::sin(heading), std::cos(heading));
  }
  Shape arm;
  arm.V.resize(2 * (segments + 1), 2);
  for (int k = 0; k <= segments; ++k) {
    arm.V.row(k) = (centre[k] - 0.5 * width * normal[k]).transpose();
    arm.V.row(2 * segments + 1 - k) = (centre[k] + 0.5 * width * normal[k]).transpose();
  }
  arm.F.resize(0, 3);
  arm.source = "<built-in arm bent by " + std::to_string(bend) + " rad>";
  return arm;
}

Shape bending_strip(double bend, int segments, int across) {
  if (segments < 1 || across < 1)
    throw Error(Exit::usage, "a bending strip needs at least one segment along and one across");
  const double width = 0.12;
  // As bent_arm: the heading turns smoothly over the middle 40% of the unit-length centreline, the radius of
  // curvature staying above half the width for bends up to 180 degrees, so no triangle turns over.
  const auto heading_at = [bend](double s) {
    const double x = std::min(1.0, std::max(0.0, (s - 0.3) / 0.4));
    return bend * x * x * (3 - 2 * x);
  };
  Shape strip;
  strip.V.resize(static_cast<Eigen::Index>(segments + 1) * (across + 1), 3);
  Eigen::Vector2d c(0, 0);
  const double step = 1.0 / segments;
  for (int k = 0; k <= segments; ++k) {
    if (k > 0) {
      const double h_mid = heading_at((k - 0.5) * step);
      c += step * Eigen::Vector2d(std::cos(h_mid), std::sin(h_mid));
    }
    const double heading = heading_at(k * step);
    const Eigen::Vector2d normal(-std::sin(heading), std::cos(heading));
    for (int a = 0; a <= across; ++a) {
      const Eigen::Vector2d p = c + width * (static_cast<double>(a) / across - 0.5) * normal;
      strip.V.row(static_cast<Eigen::Index>(k) * (across + 1) + a) << p.x(), p.y(), 0.0;
    }
  }
  strip.F.resize(static_cast<Eigen::Index>(2) * segments * across, 3);
  Eigen::Index f = 0;
  for (int k = 0; k < segments; ++k)
    for (int a = 0; a < across; ++a) {
      const int v00 = k * (across + 1) + a, v10 = v00 + across + 1;
      strip.F.row(f++) << v00, v10, v10 + 1;
      strip.F.row(f++) << v00, v10 + 1, v00 + 1;
    }
  strip.source = "<built-in strip bent by " + std::to_string(bend) + " rad>";
  return strip;
}

Shape curling_hand(double curl, int segments) {
  if (segments < 1) throw Error(Exit::usage, "curling_hand: segments must be at least 1");
  Shape hand;
  const int n = 4 * segments + 1;
  hand.V.resize(n, 3);
  hand.E.resize(4 * segments, 2);
  for (int k = 0; k <= segments; ++k) hand.V.row(k) << 0, 0, static_cast<double>(k) / segments;
  for (int e = 0; e < segments; ++e) hand.E.row(e) << e, e + 1;
  const double step = 0.6 / segments, lean = kPi / 6;
  for (int finger = 0; finger < 3; ++finger) {
    const double around = 2 * kPi * finger / 3;
    const Eigen::Vector3d out(std::cos(around), std::sin(around), 0);
    // Each finger lives in the plane of z and its outward direction; its heading turns from `lean` off vertical
    // towards the trunk's axis by curl / segments at every joint.
    Eigen::Vector3d at(0, 0, 1);
    int previous = segments;
    for (int k = 0; k < segments; ++k) {
      const double heading = lean - curl * (k + 0.5) / segments;
      at += step * (std::sin(heading) * out + std::cos(heading) * Eigen::Vector3d::UnitZ());
      const int v = segments + 1 + finger * segments + k;
      hand.V.row(v) = at.transpose();
      hand.E.row(segments + finger * segments + k) << previous, v;
      previous = v;
    }
  }
  hand.source = "<built-in hand curled by " + std::to_string(curl) + " rad>";
  return hand;
}

Shape twisting_bar(double twist, int nx, int ny, int nz) {
  if (nx < 1 || ny < 1 || nz < 1)
    throw Error(Exit::usage, "a bar needs at least one cube along each axis, not " + std::to_string(nx) + " by " +
                                 std::to_string(ny) + " by " + std::to_string(nz));
  constexpr double kLength = 6.0;
  Shape bar;
  const auto index = [&](int i, int j, int k) { return (i * (ny + 1) + j) * (nz + 1) + k; };
  bar.V.resize(static_cast<Eigen::Index>(nx + 1) * (ny + 1) * (nz + 1), 3);
  for (int i = 0; i <= nx; ++i)
    for (int j = 0; j <= ny; ++j)
      for (int k = 0; k <= nz; ++k) {
        const double x = kLength * i / nx, y = static_cast<double>(j) / ny - 0.5, z = static_cast<double>(k) / nz - 0.5;
        const double a = twist * x / kLength;
        bar.V.row(index(i, j, k)) << x, std::cos(a) * y - std::sin(a) * z, std::sin(a) * y + std::cos(a) * z;
      }
  // Kuhn's six tetrahedra of the unit cube: from corner 000 to 111 along the axes in each order.
  // det[e_a, e_a + e_b, e_a + e_b + e_c] = det[e_a, e_b, e_c], the sign of the order as a permutation: an odd
  // order's tetrahedron has two corners swapped, so that every one is positively oriented whatever the twist.
  static const int kOrders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  static const bool kOdd[6] = {false, true, true, false, false, true};
  bar.T.resize(6 * static_cast<Eigen::Index>(nx) * ny * nz, 4);
  Eigen::Index t = 0;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k)
        for (int o = 0; o < 6; ++o) {
          int at[3] = {i, j, k};
          bar.T(t, 0) = index(at[0], at[1], at[2]);
          for (int step = 0; step < 3; ++step) {
            ++at[kOrders[o][step]];
            bar.T(t, step + 1) = index(at[0], at[1], at[2]);
          }
          if (kOdd[o]) std::swap(bar.T(t, 2), bar.T(t, 3));
          ++t;
        }
  bar.source = "<built-in bar " + std::to_string(nx) + "x" + std::to_string(ny) + "x" + std::to_string(nz) +
               " twisted " + std::to_string(twist) + ">";
  return bar;
}

}  // namespace morphcl
