// Frames to disk end to end: blend() and affine() (the library calls the command line makes, blocks of at most
// 256 MiB) feeding a FrameWriter (serial: the device waits while a block is written) or an AsyncFrameWriter
// (overlapped: the next block is computed while the last is written), against the kernel alone (a sink that does
// nothing) and against a plain fwrite of the same bytes in the same place. Float frames, V = 100 000 (a 400 by 250
// grid, 198 702 triangles); F = 512 for PC2 and NPY (614 MB, blocks of 223 frames), F = 128 for PLY (a file per
// frame, faces included: 484 MB). "tmpfs" is /dev/shm; "disk" is $MORPHCL_BENCH_DIR, else the working directory
// (run it from the build directory). No fsync: disk rates include the page cache, as a user sees them.
//
// Counters: frames_per_second and bytes_per_second of the run, and of_bound: the run's frames/s over
// min(kernel-only frames/s, the place's fwrite rate / bytes per frame) -- 1 is the best any pipeline can do.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "bench_shapes.hpp"
#include "bench_util.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/methods/affine_frames.hpp"
#include "morphcl/methods/affine_math.hpp"
#include "morphcl/methods/blend.hpp"
#include "morphcl/io/io.hpp"

namespace fs = std::filesystem;
using namespace morphcl;

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

struct Workload {
  Shape a, b;
  static const Workload& instance() {
    static const Workload w = [] {
      Workload out;
      constexpr int nx = 400, ny = 250;
      out.a = morphcl::bench::grid_mesh(nx, ny);
      // b: the grid turned, sheared and lifted, plus a little noise, so the affine plan has something to do.
      std::mt19937 rng(11);
      std::uniform_real_distribution<double> u(-0.1, 0.1);
      out.b = out.a;
      for (int i = 0; i < nx * ny; ++i) {
        const double x = out.a.V(i, 0), y = out.a.V(i, 1);
        out.b.V.row(i) << 0.8 * x - 0.6 * y + 0.2 * y, 0.6 * x + 0.8 * y, 0.3 * x + 5.0 + u(rng);
      }
      return out;
    }();
    return w;
  }
};

enum class Method { blend, affine };
enum class Mode { kernel, serial, overlapped };

const Backend& backend() {
  static const Backend b = Backend::open(device_spec(""), Precision::f32);
  return b;
}

/// Runs the method's whole frame run into sink.
void produce(Method method, int n_frames, const FrameSink& sink) {
  const Workload& w = Workload::instance();
  if (method == Method::blend) {
    BlendProblem p;
    p.shapes = {w.a.V, w.b.V};
    p.weights = two_shape_weights(n_frames);
    blend(backend(), p, sink);
  } else {
    static const AffinePlan plan = make_affine_plan(w.a.V, w.b.V);
    affine(backend(), plan, w.a.V, frame_times(n_frames), sink);
  }
}

using morphcl::bench::place_dir;

// A scratch folder of this benchmark's in the place.
struct Scratch : morphcl::bench::Scratch {
  explicit Scratch(const std::string& place) : morphcl::bench::Scratch("stream", place) {}
};

std::uintmax_t bytes_under(const fs::path& dir) {
  std::uintmax_t total = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    if (entry.is_regular_file()) total += entry.file_size();
  return total;
}

int frames_for(const std::string& format) { return format == "ply" ? 128 : 512; }

/// Kernel-only frames/s of a method at n_frames: the best of two runs into a sink that does nothing. Measured again
/// by every benchmark, next to its own runs, since the machine's load drifts.
double kernel_fps(Method method, int n_frames) {
  double best = 0;
  for (int r = 0; r < 2; ++r) {
    const auto start = Clock::now();
    produce(method, n_frames, [](const FrameBlock& b) { benchmark::DoNotOptimize(b.f32); });
    best = std::max(best, n_frames / since(start));
  }
  return best;
}

/// The place's own write rate: one file of `bytes` in 1 MiB fwrites, the better of two, bytes/s. Measured by every
/// benchmark right after its runs: a disk's rate falls as the page cache fills with what is yet to be written.
double fwrite_rate(const std::string& place, std::uintmax_t bytes) {
  Scratch scratch(place);
  std::vector<char> chunk(1 << 20, 'x');
  std::vector<double> rates;
  for (int r = 0; r < 2; ++r) {
    const fs::path file = scratch.path / "plain.bin";
    const auto start = Clock::now();
    FILE* out = std::fopen(file.c_str(), "wb");
    if (!out) return 0;
    for (std::uintmax_t done = 0; done < bytes;) {
      const std::size_t n = static_cast<std::size_t>(std::min<std::uintmax_t>(chunk.size(), bytes - done));
      if (std::fwrite(chunk.data(), 1, n, out) != n) break;
      done += n;
    }
    std::fclose(out);
    rates.push_back(static_cast<double>(bytes) / since(start));
    fs::remove(file);
  }
  return *std::max_element(rates.begin(), rates.end());
}

void run(benchmark::State& state, Method method, Mode mode, const std::string& format, const std::string& place) {
  if (!bench::bench_device()) {
    state.SkipWithError("no OpenCL device");
    return;
  }
  const Workload& w = Workload::instance();
  const int n_frames = frames_for(format);
  const double kernel = kernel_fps(method, n_frames);
  Scratch scratch(place);
  std::uintmax_t bytes = 0;
  for (auto _ : state) {
    const bool single = is_single_file(parse_frame_format(format));
    const fs::path out = scratch.path / (single ? "out." + format : "out");
    const OutputSpec spec = make_output_spec(out.string(), format, "frame", w.a, n_frames);
    const auto start = Clock::now();
    if (mode == Mode::kernel) {
      produce(method, n_frames, [](const FrameBlock& b) { benchmark::DoNotOptimize(b.f32); });
    } else if (mode == Mode::serial) {
      FrameWriter writer(spec, w.a, n_frames);
      produce(method, n_frames, [&](const FrameBlock& b) { writer.write(b); });
      writer.finish();
    } else {
      AsyncFrameWriter writer(spec, w.a, n_frames);
      produce(method, n_frames, [&](const FrameBlock& b) { writer.write(b); });
      writer.finish();
    }
    state.SetIterationTime(since(start));
    state.PauseTiming();
    if (mode != Mode::kernel) bytes = bytes_under(scratch.path);
    scratch.clear();
    state.ResumeTiming();
  }
  using benchmark::Counter;
  state.counters["frames_per_second"] = Counter(n_frames, Counter::kIsIterationInvariantRate);
  state.counters["kernel_frames_per_second"] = Counter(kernel);
  if (mode == Mode::kernel) return;
  const double disk = fwrite_rate(place, bytes);
  state.counters["bytes_per_second"] = Counter(static_cast<double>(bytes), Counter::kIsIterationInvariantRate);
  state.counters["output_bytes"] = Counter(static_cast<double>(bytes));
  state.counters["fwrite_bytes_per_second"] = Counter(disk);
  const double bound_fps = std::min(kernel, disk / (static_cast<double>(bytes) / n_frames));
  state.counters["bound_frames_per_second"] = Counter(bound_fps);
  // A rate counter divides by the timed seconds: (F / bound) / (seconds per run) = run frames/s / bound frames/s.
  state.counters["of_bound"] = Counter(n_frames / bound_fps, Counter::kIsIterationInvariantRate);
}

void register_all() {
  for (const auto& [method, method_name] : {std::pair{Method::blend, "blend"}, std::pair{Method::affine, "affine"}}) {
    // The kernel alone at the frame counts of the formats (pc2 and npy: 512, ply: 128).
    for (const char* format : {"pc2", "ply"})
      benchmark::RegisterBenchmark(
          ("stream/" + std::string(method_name) + "/kernel_only/F:" + std::to_string(frames_for(format))).c_str(),
          [method = method, format](benchmark::State& s) { run(s, method, Mode::kernel, format, "tmpfs"); })
          ->UseManualTime()
          ->Iterations(2)
          ->Unit(benchmark::kMillisecond);
    for (const char* format : {"pc2", "npy", "ply"}) {
      for (const char* place : {"tmpfs", "disk"})
        for (const auto& [mode, mode_name] :
             {std::pair{Mode::serial, "serial"}, std::pair{Mode::overlapped, "overlapped"}})
          benchmark::RegisterBenchmark(("stream/" + std::string(method_name) + "/" + mode_name + "/" + format + "/" +
                                        place)
                                           .c_str(),
                                       [method = method, mode = mode, format, place](benchmark::State& s) {
                                         run(s, method, mode, format, place);
                                       })
              ->UseManualTime()
              ->Iterations(2)
              ->Unit(benchmark::kMillisecond);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  return bench::bench_main(argc, argv);
}
