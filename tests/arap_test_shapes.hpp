#pragma once
// Shapes and measures shared by the ARAP tests: jittered grids, smooth deformations, a spiral strip, a bent tube.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "morphcl/frames.hpp"
#include "morphcl/shape.hpp"

namespace morphcl_test {

/// A grid of nx by ny unit squares in z = 0, each split in two counter-clockwise triangles, every vertex moved by up
/// to 0.2 in x and y: (nx + 1)(ny + 1) vertices, 2 nx ny faces.
inline morphcl::Shape jittered_grid(std::mt19937& rng, int nx, int ny) {
  std::uniform_real_distribution<double> jitter(-0.2, 0.2);
  morphcl::Shape s;
  s.V.resize((nx + 1) * (ny + 1), 3);
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) s.V.row(j * (nx + 1) + i) << i + jitter(rng), j + jitter(rng), 0.0;
  s.F.resize(2 * nx * ny, 3);
  int f = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int v = j * (nx + 1) + i, up = v + nx + 1;
      s.F.row(f++) << v, v + 1, up + 1;
      s.F.row(f++) << v, up + 1, up;
    }
  s.source = "<grid " + std::to_string(nx) + " by " + std::to_string(ny) + ">";
  return s;
}

/// Two separate jittered grids in one shape (3 by 4 and, 5 to the right, 2 by 5 squares): two components, 38
/// vertices; the first grid's vertices come first.
inline morphcl::Shape two_grids(std::mt19937& rng, int* first_vertices = nullptr) {
  const morphcl::Shape g1 = jittered_grid(rng, 3, 4), g2 = jittered_grid(rng, 2, 5);
  morphcl::Shape a;
  a.V.resize(g1.n_vertices() + g2.n_vertices(), 3);
  a.V << g1.V, (g2.V.rowwise() + Eigen::RowVector3d(5, 0, 0));
  a.F.resize(g1.n_faces() + g2.n_faces(), 3);
  a.F << g1.F, (g2.F.array() + g1.n_vertices()).matrix();
  a.source = "<two grids>";
  if (first_vertices) *first_vertices = g1.n_vertices();
  return a;
}

/// A hexagon fan in z = 0: a centre and 6 vertices around it, 7 vertices, 6 faces.
inline morphcl::Shape arap_fan() {
  morphcl::Shape s;
  s.V.resize(7, 3);
  s.V.row(0) << 0.1, -0.05, 0;
  for (int k = 0; k < 6; ++k) s.V.row(k + 1) << std::cos(k * 1.0471975511965976), std::sin(k * 1.0471975511965976), 0;
  s.F.resize(6, 3);
  for (int k = 0; k < 6; ++k) s.F.row(k) << 0, k + 1, (k + 1) % 6 + 1;
  s.source = "<fan>";
  return s;
}

/// A smooth random deformation that turns no triangle over: a twist about z whose angle varies slowly with x + y,
/// an anisotropic scale and a translation; a planar shape (z = 0) stays planar.
inline morphcl::Shape smoothly_deformed(std::mt19937& rng, const morphcl::Shape& a) {
  std::uniform_real_distribution<double> u(-1, 1);
  const double alpha = 2.5 * u(rng), scale_x = 1.2 + 0.3 * u(rng), scale_y = 0.9 + 0.2 * u(rng);
  const double extent = std::max(1.0, (a.V.colwise().maxCoeff() - a.V.colwise().minCoeff()).maxCoeff());
  const double beta = 0.3 * u(rng) / extent;
  const Eigen::RowVector3d shift(u(rng), u(rng), u(rng));
  morphcl::Shape b = a;
  for (int i = 0; i < a.n_vertices(); ++i) {
    const double x = a.V(i, 0), y = a.V(i, 1), z = a.dim() == 3 ? a.V(i, 2) : 0.0;
    const double angle = alpha + beta * (x + y);
    const double sx = scale_x * x, sy = scale_y * y;
    b.V(i, 0) = std::cos(angle) * sx - std::sin(angle) * sy + shift(0);
    b.V(i, 1) = std::sin(angle) * sx + std::cos(angle) * sy + shift(1);
    if (a.dim() == 3) b.V(i, 2) = z == 0 ? 0.0 : 1.1 * z + shift(2);
  }
  b.source = a.source + " deformed";
  return b;
}

inline morphcl::Shape rotated_about_z(const morphcl::Shape& a, double theta, const Eigen::Vector3d& shift) {
  morphcl::Shape b = a;
  for (int i = 0; i < a.n_vertices(); ++i) {
    const double x = a.V(i, 0), y = a.V(i, 1);
    b.V(i, 0) = std::cos(theta) * x - std::sin(theta) * y + shift(0);
    b.V(i, 1) = std::sin(theta) * x + std::cos(theta) * y + shift(1);
  }
  return b;
}

/// Frame f of #frames by n by dim values as an n by dim matrix.
inline Eigen::MatrixXd frame_matrix(const std::vector<double>& frames, std::size_t f, int n, int dim) {
  Eigen::MatrixXd V(n, dim);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < dim; ++c) V(i, c) = frames[(f * n + i) * dim + c];
  return V;
}

/// The largest relative change of any edge length over all frames (#frames by #V by a.dim()).
inline double worst_edge_change(const morphcl::Shape& a, const std::vector<double>& frames) {
  const std::size_t n_frames = frames.size() / a.V.size();
  double worst = 0;
  for (std::size_t f = 0; f < n_frames; ++f) {
    const Eigen::MatrixXd V = frame_matrix(frames, f, a.n_vertices(), a.dim());
    for (int k = 0; k < a.n_faces(); ++k)
      for (int c = 0; c < 3; ++c) {
        const int i = a.F(k, c), j = a.F(k, (c + 1) % 3);
        const double l0 = (a.V.row(j) - a.V.row(i)).norm(), l = (V.row(j) - V.row(i)).norm();
        worst = std::max(worst, std::abs(l - l0) / l0);
      }
  }
  return worst;
}

/// Signed area of triangle k in the xy-plane.
inline double signed_area(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, int k) {
  const double ax = V(F(k, 1), 0) - V(F(k, 0), 0), ay = V(F(k, 1), 1) - V(F(k, 0), 1);
  const double bx = V(F(k, 2), 0) - V(F(k, 0), 0), by = V(F(k, 2), 1) - V(F(k, 0), 1);
  return 0.5 * (ax * by - ay * bx);
}

/// (v1 - v0) x (v2 - v0) of triangle k: twice its area, along its normal.
inline Eigen::Vector3d normal_of(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, int k) {
  const Eigen::Vector3d p0 = V.row(F(k, 0)).transpose(), p1 = V.row(F(k, 1)).transpose(),
                        p2 = V.row(F(k, 2)).transpose();
  return (p1 - p0).cross(p2 - p0);
}

/// A strip (width `width`) along a unit-length centreline whose heading is heading(s), s in [0, 1], in z = 0:
/// (segments + 1)(across + 1) vertices.
template <class Heading>
morphcl::Shape strip_along(Heading heading, double width, int segments, int across) {
  morphcl::Shape s;
  s.V.resize((segments + 1) * (across + 1), 3);
  Eigen::Vector2d c(0, 0);
  const double step = 1.0 / segments;
  for (int k = 0; k <= segments; ++k) {
    if (k > 0) {
      const double h = heading((k - 0.5) * step);
      c += step * Eigen::Vector2d(std::cos(h), std::sin(h));
    }
    const double h = heading(k * step);
    const Eigen::Vector2d normal(-std::sin(h), std::cos(h));
    for (int a = 0; a <= across; ++a) {
      const Eigen::Vector2d p = c + width * (static_cast<double>(a) / across - 0.5) * normal;
      s.V.row(k * (across + 1) + a) << p.x(), p.y(), 0.0;
    }
  }
  s.F.resize(2 * segments * across, 3);
  int f = 0;
  for (int k = 0; k < segments; ++k)
    for (int a = 0; a < across; ++a) {
      const int v00 = k * (across + 1) + a, v10 = v00 + across + 1;
      s.F.row(f++) << v00, v10, v10 + 1;
      s.F.row(f++) << v00, v10 + 1, v00 + 1;
    }
  return s;
}

/// A spiral: heading total * s^2, so the far end has turned by `total`; width 0.05 keeps every triangle upright
/// for totals up to 3 pi.
inline morphcl::Shape spiral_strip(double total, int segments, int across) {
  morphcl::Shape s = strip_along([total](double x) { return total * x * x; }, 0.05, segments, across);
  s.source = "<spiral " + std::to_string(total) + ">";
  return s;
}

/// An open tube of radius 0.06 around a unit-length centreline in the xy-plane, bent by `bend` radians over its
/// middle 40% (smoothly): (rings + 1) * around vertices, 2 rings around faces, normals outward.
inline morphcl::Shape bent_tube(double bend, int rings, int around) {
  const auto heading = [bend](double s) {
    const double x = std::min(1.0, std::max(0.0, (s - 0.3) / 0.4));
    return bend * x * x * (3 - 2 * x);
  };
  const double radius = 0.06;
  morphcl::Shape s;
  s.V.resize((rings + 1) * around, 3);
  Eigen::Vector2d c(0, 0);
  const double step = 1.0 / rings;
  for (int k = 0; k <= rings; ++k) {
    if (k > 0) {
      const double h = heading((k - 0.5) * step);
      c += step * Eigen::Vector2d(std::cos(h), std::sin(h));
    }
    const double h = heading(k * step);
    const Eigen::Vector3d n(-std::sin(h), std::cos(h), 0), z(0, 0, 1);
    for (int a = 0; a < around; ++a) {
      const double phi = 2 * morphcl::kPi * a / around;
      const Eigen::Vector3d p = Eigen::Vector3d(c.x(), c.y(), 0) + radius * (std::cos(phi) * n + std::sin(phi) * z);
      s.V.row(k * around + a) = p.transpose();
    }
  }
  s.F.resize(2 * rings * around, 3);
  int f = 0;
  for (int k = 0; k < rings; ++k)
    for (int a = 0; a < around; ++a) {
      const int v00 = k * around + a, v01 = k * around + (a + 1) % around;
      const int v10 = v00 + around, v11 = v01 + around;
      s.F.row(f++) << v00, v10, v11;
      s.F.row(f++) << v00, v11, v01;
    }
  s.source = "<tube bent by " + std::to_string(bend) + ">";
  return s;
}

}  // namespace morphcl_test
