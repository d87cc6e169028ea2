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

#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/io/io.hpp"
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

// The steady state of a run that streams its frames: the process's fixed cost (what a one-frame run peaks at), one
// device block of frames (on a CPU device, host memory) and the writer's queue of 2 slots of at most a block each.
// `morphcl info` says how large a block is. Both runs span several whole blocks, so both reach that state; were
// frames kept until the end (or the queue unbounded), the larger run would need its whole extra output more.
TEST_CASE("cli: peak memory of a pc2 run does not grow with the frame count", "[cli][stream]") {
  // Allocator noise between runs of one binary: less than one block, so that holding one block more fails. (On
  // PoCL the steady state came within 0.2 MiB of the sum: 107.6 + 3 x 15.9 MiB for 16 MiB blocks.)
  constexpr double kSlackMiB = 12;
  constexpr int kBlocksHeld = 1 + 2;  // the device's block and the queue's two slots
  const fs::path dir = fs::temp_directory_path() / ("morphcl-cli-stream-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const Shape sphere = icosphere(6);
  REQUIRE(sphere.n_vertices() == 40962);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 0.7));
  const std::size_t frame_bytes = static_cast<std::size_t>(sphere.n_vertices()) * 3 * sizeof(float);

  const Child info = run_measured({"info", (dir / "a.obj").string(), "-n", "100000"}, dir / "log.txt");
  INFO(info.output);
  REQUIRE(info.code == 0);
  const std::string key = "device memory (float): blocks of ";
  const std::size_t at = info.output.find(key);
  REQUIRE(at != std::string::npos);
  std::istringstream line(info.output.substr(at + key.size()));
  int block_frames = 0;
  std::string frames_word;
  double block_mib = 0;
  line >> block_frames >> frames_word >> block_mib;
  REQUIRE(block_frames >= 1);
  REQUIRE(block_mib > 0);
  CHECK(block_mib == Approx(block_frames * static_cast<double>(frame_bytes) / (1 << 20)).epsilon(0.01));

  const auto run_pc2 = [&](int n_frames, double& peak_mib, double& output_mib) {
    const fs::path out = dir / "out.pc2";
    const Child c = run_measured({"linear", (dir / "a.obj").string(), (dir / "b.obj").string(), "-n",
                                  std::to_string(n_frames), "--progress", "none", "-o", out.string()},
                                 dir / "log.txt");
    INFO(c.output);
    REQUIRE(c.code == 0);
    CHECK(c.output.find("peak RSS") != std::string::npos);
    // A PC2 file: a 32-byte header, then every frame.
    CHECK(fs::file_size(out) == 32 + static_cast<std::size_t>(n_frames) * frame_bytes);
    peak_mib = c.peak_rss_mib;
    output_mib = static_cast<double>(fs::file_size(out)) / (1 << 20);
    fs::remove(out);
  };
  double base = 0, base_output = 0;
  run_pc2(1, base, base_output);
  const int counts[2] = {8 * block_frames, 24 * block_frames};
  double peak[2] = {0, 0}, output[2] = {0, 0};
  for (int k = 0; k < 2; ++k) run_pc2(counts[k], peak[k], output[k]);
  const double steady = base + kBlocksHeld * block_mib;
  INFO("block " << block_frames << " frames, " << block_mib << " MiB; 1 frame: peak RSS " << base << " MiB; "
                << counts[0] << " frames: " << peak[0] << " MiB; " << counts[1] << " frames: " << peak[1]
                << " MiB; steady-state bound " << steady << " + " << kSlackMiB << " MiB");
  // The larger run writes more than the whole allowance: keeping its frames would fail both checks below.
  CHECK(output[1] - output[0] > kBlocksHeld * block_mib + kSlackMiB);
  CHECK(peak[1] <= peak[0] + kSlackMiB);
  CHECK(peak[0] <= steady + kSlackMiB);
  CHECK(peak[1] <= steady + kSlackMiB);
  fs::remove_all(dir);
}
