#pragma once
// Workload meshes shared by the benchmarks.
#include "morphcl/shape.hpp"

namespace morphcl::bench {

/// An nx by ny grid of unit squares in the plane z = 0, vertex i at (i % nx, i / nx), each square split along
/// the same diagonal: nx * ny vertices, 2 (nx - 1)(ny - 1) triangles.
inline Shape grid_mesh(int nx, int ny) {
  Shape s;
  s.V.resize(nx * ny, 3);
  for (int i = 0; i < nx * ny; ++i) s.V.row(i) << i % nx, i / nx, 0.0;
  s.F.resize(2 * (nx - 1) * (ny - 1), 3);
  int t = 0;
  for (int r = 0; r + 1 < ny; ++r)
    for (int c = 0; c + 1 < nx; ++c) {
      const int i = r * nx + c;
      s.F.row(t++) << i, i + 1, i + nx + 1;
      s.F.row(t++) << i, i + nx + 1, i + nx;
    }
  return s;
}

}  // namespace morphcl::bench
