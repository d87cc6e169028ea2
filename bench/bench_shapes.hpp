#pragma once
// Workload meshes and scratch folders shared by the benchmarks.
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <utility>

#include "morphcl/frames.hpp"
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

/// A realistic near-Neumann pair: a closed-ring tube of `rings` rings of `around` vertices (radius 0.3, length 4,
/// along z) and the same tube with its upper half bent by `degrees` about the y axis, arc length kept (an arm at
/// an elbow): rings * around vertices (26 000 for 130 by 200), 2 (rings - 1) around triangles.
inline std::pair<Shape, Shape> bent_tube(int rings = 130, int around = 200, double degrees = 100) {
  const double radius = 0.3, length = 4, half = length / 2, pi = kPi;
  const double bend = degrees * pi / 180, bend_radius = half / bend;
  Shape a, b;
  a.V.resize(rings * around, 3);
  b.V.resize(rings * around, 3);
  for (int r = 0; r < rings; ++r)
    for (int k = 0; k < around; ++k) {
      const double z = length * r / (rings - 1), th = 2 * pi * k / around;
      const double x = radius * std::cos(th), y = radius * std::sin(th);
      a.V.row(r * around + k) << x, y, z;
      if (z <= half) {
        b.V.row(r * around + k) << x, y, z;
      } else {
        const double phi = bend * (z - half) / half;
        b.V.row(r * around + k) << bend_radius - (bend_radius - x) * std::cos(phi), y,
            half + (bend_radius - x) * std::sin(phi);
      }
    }
  a.F.resize(2 * (rings - 1) * around, 3);
  int t = 0;
  for (int r = 0; r + 1 < rings; ++r)
    for (int k = 0; k < around; ++k) {
      const int i = r * around + k, j = r * around + (k + 1) % around;
      a.F.row(t++) << i, j, j + around;
      a.F.row(t++) << i, j + around, i + around;
    }
  b.F = a.F;
  return {a, b};
}

/// Where a benchmark writes: "tmpfs" is /dev/shm; anything else is $MORPHCL_BENCH_DIR, else the working directory.
inline std::string place_dir(const std::string& place) {
  if (place == "tmpfs") return "/dev/shm";
  const char* env = std::getenv("MORPHCL_BENCH_DIR");
  return env && *env ? env : ".";
}

/// A scratch folder morphcl-bench-<name>-<pid> in the place, removed with its contents at the end.
struct Scratch {
  std::filesystem::path path;
  Scratch(const std::string& name, const std::string& place) {
    path = std::filesystem::path(place_dir(place)) / ("morphcl-bench-" + name + "-" + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  /// Removes what the folder holds, keeping the folder.
  void clear() const {
    for (const auto& entry : std::filesystem::directory_iterator(path)) std::filesystem::remove_all(entry.path());
  }
};

}  // namespace morphcl::bench
