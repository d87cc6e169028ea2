#pragma once
// Workload meshes and scratch folders shared by the benchmarks.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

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
