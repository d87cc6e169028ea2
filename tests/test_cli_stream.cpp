// Streaming frames to disk: the command line's peak resident memory does not grow with the frame count.
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "morphcl/builtin_shapes.hpp"
#include "morphcl/io.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace morphcl;

namespace {

struct Child {
  int code = -1;
  double peak_rss_mib = 0;  ///< the child's own peak resident memory
  std::string output;       ///< stdout and stderr together
};

/// Runs the CLI with `arguments` (no shell), its output into `log`; wait4 gives the child's own rusage.
Child run_measured(const std::vector<std::string>& arguments, const fs::path& log) {
  std::vector<std::string> words{MORPHCL_EXE};
  words.insert(words.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) _exit(127);
    dup2(fd, 1);
    dup2(fd, 2);
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  rusage usage{};
  REQUIRE(wait4(pid, &status, 0, &usage) == pid);
  Child c;
  c.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  c.peak_rss_mib = static_cast<double>(usage.ru_maxrss) / 1024.0;  // KiB on Linux
  std::ifstream in(log);
  std::ostringstream text;
  text << in.rdbuf();
  c.output = text.str();
  return c;
}

void write_obj(const fs::path& path, const Shape& shape) {
  std::ofstream out(path);
  out.precision(9);
  for (int i = 0; i < shape.n_vertices(); ++i)
    out << "v " << shape.V(i, 0) << ' ' << shape.V(i, 1) << ' ' << shape.V(i, 2) << '\n';
  for (int f = 0; f < shape.n_faces(); ++f)
    out << "f " << shape.F(f, 0) + 1 << ' ' << shape.F(f, 1) + 1 << ' ' << shape.F(f, 2) + 1 << '\n';
}

}  // namespace

// A device block is at most 256 MiB of frames: 546 float frames of this 40 962-vertex sphere. Both runs span
// several whole blocks, so both reach the steady state of (queue slots + 1) blocks; their outputs differ by
// 1.08 GB. Were frames kept until the end (or the queue unbounded), the larger run would need about 1 GB more.
TEST_CASE("cli: peak memory of a pc2 run does not grow with the frame count", "[cli][stream]") {
  // The steady state may differ by allocator and page-cache noise, far below the 1 GB that keeping frames would
  // add.
  constexpr double kSlackMiB = 96;
  const fs::path dir = fs::temp_directory_path() / ("morphcl-cli-stream-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const Shape sphere = icosphere(6);
  REQUIRE(sphere.n_vertices() == 40962);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 0.7));
  const std::size_t frame_bytes = static_cast<std::size_t>(sphere.n_vertices()) * 3 * sizeof(float);

  double peak[2] = {0, 0};
  const int counts[2] = {1100, 3300};
  for (int k = 0; k < 2; ++k) {
    const fs::path out = dir / "out.pc2";
    const Child c = run_measured({"linear", (dir / "a.obj").string(), (dir / "b.obj").string(), "-n",
                                  std::to_string(counts[k]), "--progress", "none", "-o", out.string()},
                                 dir / "log.txt");
    INFO(c.output);
    REQUIRE(c.code == 0);
    CHECK(c.output.find("peak RSS") != std::string::npos);
    // A PC2 file: a 32-byte header, then every frame.
    CHECK(fs::file_size(out) == 32 + static_cast<std::size_t>(counts[k]) * frame_bytes);
    peak[k] = c.peak_rss_mib;
    fs::remove(out);
  }
  INFO(counts[0] << " frames: peak RSS " << peak[0] << " MiB; " << counts[1] << " frames: " << peak[1] << " MiB");
  const double output_difference_mib = (counts[1] - counts[0]) * static_cast<double>(frame_bytes) / (1 << 20);
  CHECK(output_difference_mib > 1000);
  CHECK(peak[1] <= peak[0] + kSlackMiB);
  // Steady state: inputs, the device's block and the queue's two slots (3 x 256 MiB), under the larger output.
  CHECK(peak[1] < counts[1] * static_cast<double>(frame_bytes) / (1 << 20));
  fs::remove_all(dir);
}
