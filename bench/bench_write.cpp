// FrameWriter's throughput per output format (bytes of output per second), to a tmpfs and to a disk, against a
// plain fwrite of the same number of bytes in the same place (that place's own write rate). Frames are float,
// V = 100 000 (a 400 by 250 grid, 198 702 triangles), F = 64, written in blocks of 16 frames as the methods deliver
// them. Neither the writer nor the baseline calls fsync: "disk" rates include the page cache, as a user sees them.
// The disk is $MORPHCL_BENCH_DIR, else the working directory (run it from the build directory).
// merge/FORMAT/PLACE joins 4 shard files of the same frames into the format's file (morphcl merge), against
// copy/PLACE, a plain read and fwrite of the shards' bytes into one file in the same place.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "bench_shapes.hpp"
#include "morphcl/io/io.hpp"
#include "morphcl/io/shard.hpp"

namespace fs = std::filesystem;
using namespace morphcl;

namespace {

constexpr int kFrames = 64;
constexpr int kBlock = 16;

struct Workload {
  Shape mesh;
  std::vector<float> frames;  ///< kFrames by #V by 3
  std::vector<float> normals;

  static const Workload& instance() {
    static const Workload w = [] {
      Workload out;
      constexpr int nx = 400, ny = 250;
      out.mesh = morphcl::bench::grid_mesh(nx, ny);
      std::mt19937 rng(7);
      std::uniform_real_distribution<float> u(-1.0f, 1.0f);
      out.frames.resize(static_cast<std::size_t>(kFrames) * nx * ny * 3);
      for (float& v : out.frames) v = 100.0f * u(rng);
      out.normals.resize(out.frames.size());
      for (float& v : out.normals) v = u(rng);
      return out;
    }();
    return w;
  }
};

using morphcl::bench::place_dir;

// A scratch folder of this benchmark's in the place.
struct Scratch : morphcl::bench::Scratch {
  explicit Scratch(const std::string& place) : morphcl::bench::Scratch("write", place) {}
};

std::uintmax_t bytes_under(const fs::path& dir) {
  std::uintmax_t total = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    if (entry.is_regular_file()) total += entry.file_size();
  return total;
}

void write_format(benchmark::State& state, const std::string& format, const std::string& place, bool normals) {
  const Workload& w = Workload::instance();
  const std::size_t per_frame = static_cast<std::size_t>(w.mesh.n_vertices()) * 3;
  Scratch scratch(place);
  double bytes = 0;
  for (auto _ : state) {
    const fs::path out = scratch.path / "out";
    fs::remove_all(out);
    OutputSpec spec =
        make_output_spec(is_single_file(parse_frame_format(format)) ? (out.string() + "." + format) : out.string(),
                         format, "frame", w.mesh, kFrames);
    spec.normals = normals;
    const auto start = std::chrono::steady_clock::now();
    FrameWriter writer(spec, w.mesh, kFrames);
    for (int first = 0; first < kFrames; first += kBlock) {
      FrameBlock block;
      block.first_frame = first;
      block.n_frames = kBlock;
      block.n_vertices = w.mesh.n_vertices();
      block.f32 = w.frames.data() + static_cast<std::size_t>(first) * per_frame;
      if (normals) block.normals_f32 = w.normals.data() + static_cast<std::size_t>(first) * per_frame;
      writer.write(block);
    }
    writer.finish();
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    state.PauseTiming();
    bytes = static_cast<double>(bytes_under(scratch.path));
    for (const auto& entry : fs::directory_iterator(scratch.path)) fs::remove_all(entry.path());
    state.ResumeTiming();
  }
  using benchmark::Counter;
  state.counters["bytes_per_second"] = Counter(bytes, Counter::kIsIterationInvariantRate);
  state.counters["frames_per_second"] = Counter(kFrames, Counter::kIsIterationInvariantRate);
  state.counters["output_bytes"] = Counter(bytes);
}

/// The place's own rate: one fwrite stream of the bytes an NPY of the frames holds, in 1 MiB writes, then fclose.
void plain_fwrite(benchmark::State& state, const std::string& place) {
  const Workload& w = Workload::instance();
  const std::size_t bytes = w.frames.size() * sizeof(float);
  const char* data = reinterpret_cast<const char*>(w.frames.data());
  Scratch scratch(place);
  const std::string path = (scratch.path / "plain.bin").string();
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    std::FILE* file = std::fopen(path.c_str(), "wb");
    if (!file) {
      state.SkipWithError("cannot create the file");
      return;
    }
    for (std::size_t at = 0; at < bytes; at += 1 << 20)
      std::fwrite(data + at, 1, std::min<std::size_t>(1 << 20, bytes - at), file);
    std::fclose(file);
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    state.PauseTiming();
    std::remove(path.c_str());
    state.ResumeTiming();
  }
  state.counters["bytes_per_second"] =
      benchmark::Counter(static_cast<double>(bytes), benchmark::Counter::kIsIterationInvariantRate);
}

constexpr int kShards = 4;

/// Writes the workload as kShards shard files of `output` (a single-file format) in blocks of kBlock frames.
std::vector<std::string> write_shards(const std::string& output, const std::string& format) {
  const Workload& w = Workload::instance();
  const std::size_t per_frame = static_cast<std::size_t>(w.mesh.n_vertices()) * 3;
  const OutputSpec whole = make_output_spec(output, format, "frame", w.mesh, kFrames);
  std::vector<std::string> shards;
  for (int index = 1; index <= kShards; ++index) {
    const ShardRange range = shard_range(kFrames, index, kShards);
    const OutputSpec spec = shard_spec(whole, kFrames, index, kShards, "bench");
    FrameWriter writer(spec, w.mesh, range.n_frames);
    for (int first = range.first; first < range.first + range.n_frames; first += kBlock) {
      FrameBlock block;
      block.first_frame = first - range.first;  // the shard writer counts its own frames from 0
      block.n_frames = std::min(kBlock, range.first + range.n_frames - first);
      block.n_vertices = w.mesh.n_vertices();
      block.f32 = w.frames.data() + static_cast<std::size_t>(first) * per_frame;
      writer.write(block);
    }
    writer.finish();
    shards.push_back(shard_path(output, index, kShards));
  }
  return shards;
}

void merge_format(benchmark::State& state, const std::string& format, const std::string& place) {
  Scratch scratch(place);
  const std::string output = (scratch.path / ("out." + format)).string();
  const std::vector<std::string> shards = write_shards(output, format);
  std::uint64_t read = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    read = merge_shards(output, shards);
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    state.PauseTiming();
    std::remove(output.c_str());
    state.ResumeTiming();
  }
  using benchmark::Counter;
  state.counters["bytes_per_second"] = Counter(static_cast<double>(read), Counter::kIsIterationInvariantRate);
  state.counters["frames_per_second"] = Counter(kFrames, Counter::kIsIterationInvariantRate);
}

/// The place's own rate of a merge's traffic: the shards' bytes read in 1 MiB pieces and fwritten into one file.
void plain_copy(benchmark::State& state, const std::string& place) {
  Scratch scratch(place);
  const std::string output = (scratch.path / "out.npy").string();
  const std::vector<std::string> shards = write_shards(output, "npy");
  const std::string copy = (scratch.path / "copy.bin").string();
  std::vector<char> buffer(1 << 20);
  double bytes = 0;
  for (auto _ : state) {
    bytes = 0;
    const auto start = std::chrono::steady_clock::now();
    std::FILE* out = std::fopen(copy.c_str(), "wb");
    for (const auto& shard : shards) {
      std::FILE* in = std::fopen(shard.c_str(), "rb");
      if (!in || !out) {
        state.SkipWithError("cannot open the files");
        return;
      }
      for (std::size_t got; (got = std::fread(buffer.data(), 1, buffer.size(), in)) > 0;) {
        std::fwrite(buffer.data(), 1, got, out);
        bytes += static_cast<double>(got);
      }
      std::fclose(in);
    }
    std::fclose(out);
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    state.PauseTiming();
    std::remove(copy.c_str());
    state.ResumeTiming();
  }
  state.counters["bytes_per_second"] = benchmark::Counter(bytes, benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

int main(int argc, char** argv) {
  for (const std::string place : {"tmpfs", "disk"}) {
    benchmark::RegisterBenchmark(("fwrite/" + place).c_str(), [place](benchmark::State& s) { plain_fwrite(s, place); })
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond)
        ->MinTime(0.5);
    for (const std::string format : {"npy", "pc2", "mdd", "glb", "ply", "usda", "obj"}) {
      benchmark::RegisterBenchmark(("write/" + format + "/" + place).c_str(),
                                   [format, place](benchmark::State& s) { write_format(s, format, place, false); })
          ->UseManualTime()
          ->Unit(benchmark::kMillisecond)
          ->Iterations(format == "obj" || format == "usda" ? 1 : 3);
    }
    benchmark::RegisterBenchmark(("copy/" + place).c_str(), [place](benchmark::State& s) { plain_copy(s, place); })
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond)
        ->Iterations(3);
    for (const std::string format : {"npy", "pc2", "mdd", "glb", "usda"}) {
      benchmark::RegisterBenchmark(("merge/" + format + "/" + place).c_str(),
                                   [format, place](benchmark::State& s) { merge_format(s, format, place); })
          ->UseManualTime()
          ->Unit(benchmark::kMillisecond)
          ->Iterations(format == "usda" ? 1 : 3);
    }
    for (const std::string format : {"ply", "glb", "obj"}) {
      benchmark::RegisterBenchmark(("write_normals/" + format + "/" + place).c_str(),
                                   [format, place](benchmark::State& s) { write_format(s, format, place, true); })
          ->UseManualTime()
          ->Unit(benchmark::kMillisecond)
          ->Iterations(format == "obj" ? 1 : 3);
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
