#pragma once
// What the command-line tests share: running the morphcl executable (MORPHCL_EXE), fresh folders, OBJ inputs.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "morphcl/io/io.hpp"
#include "morphcl/shape.hpp"

namespace morphcl_test {

namespace fs = std::filesystem;

struct Run {
  int code = -1;
  std::string output;  // stdout and stderr together
};

inline Run run_command(const std::string& shell_command) {
  const std::string command = shell_command + " 2>&1";
  Run r;
  FILE* pipe = popen(command.c_str(), "r");
  REQUIRE(pipe != nullptr);
  char buffer[4096];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) r.output.append(buffer, n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// Runs `morphcl ARGUMENTS` through the shell (with `environment` assignments before it).
inline Run run(const std::string& arguments, const std::string& environment = "") {
  return run_command(environment + " \"" MORPHCL_EXE "\" " + arguments);
}

inline fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("morphcl-cli-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

inline void write_obj(const fs::path& path, const morphcl::Shape& shape) {
  std::ofstream out(path);
  out.precision(17);
  for (int i = 0; i < shape.n_vertices(); ++i) out << "v " << shape.V(i, 0) << ' ' << shape.V(i, 1) << ' ' << shape.V(i, 2) << '\n';
  for (int f = 0; f < shape.n_faces(); ++f)
    out << "f " << shape.F(f, 0) + 1 << ' ' << shape.F(f, 1) + 1 << ' ' << shape.F(f, 2) + 1 << '\n';
}

inline std::string file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// The sorted file names in a directory.
inline std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

/// The largest difference between two files' frames (read_frames), relative to the largest coordinate of the first.
inline double frames_difference(const fs::path& a, const fs::path& b) {
  const morphcl::FrameData x = morphcl::read_frames(a.string()), y = morphcl::read_frames(b.string());
  REQUIRE(x.positions.size() == y.positions.size());
  double worst = 0, scale = 0;
  for (std::size_t k = 0; k < x.positions.size(); ++k) {
    worst = std::max(worst, std::abs(x.positions[k] - y.positions[k]));
    scale = std::max(scale, std::abs(x.positions[k]));
  }
  return worst / scale;
}

inline std::string q(const fs::path& p) { return "\"" + p.string() + "\""; }

}  // namespace morphcl_test
