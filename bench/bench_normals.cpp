// Per-frame vertex normals (--normals): FrameNormals::add_normals on the device, a work-item per (frame, vertex)
// against a vector of frames per work-item and the automatic choice, and the Eigen reference, on blocks of frames
// of a 26 000-vertex tube and the icospheres of 40 962 and 163 842 vertices.
#include <benchmark/benchmark.h>

#include <chrono>
#include <map>
#include <memory>
#include <utility>
#include <vector>

#include "bench_shapes.hpp"
#include "bench_util.hpp"
#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/methods/normals.hpp"
#include "morphcl/runtime/backend.hpp"

namespace {

using morphcl::FrameBlock;
using morphcl::NormalsKernel;
using morphcl::Shape;
using Clock = std::chrono::steady_clock;

/// Mesh 0: the bent tube's straight end (rings of vertices in order, as scanned or modelled meshes come);
/// 1 and 2: icospheres of levels 6 and 7 (each level's midpoints numbered after the level before: far-apart
/// neighbours).
const Shape& mesh(int which) {
  static std::map<int, Shape> cache;
  auto& slot = cache[which];
  if (slot.V.rows() == 0) slot = which == 0 ? morphcl::bench::bent_tube().first : morphcl::icosphere(which + 5);
  return slot;
}

/// n_frames float frames of the mesh, each scaled a little more than the one before, kept per size.
const std::vector<float>& frames(int which, int n_frames) {
  static std::map<std::pair<int, int>, std::vector<float>> cache;
  auto& slot = cache[{which, n_frames}];
  if (slot.empty()) {
    const Shape& s = mesh(which);
    slot.reserve(static_cast<std::size_t>(n_frames) * s.n_vertices() * 3);
    for (int f = 0; f < n_frames; ++f)
      for (int i = 0; i < s.n_vertices(); ++i)
        for (int c = 0; c < 3; ++c) slot.push_back(static_cast<float>(s.V(i, c) * (1.0 + 0.01 * f * (c + 1))));
  }
  return slot;
}

FrameBlock block_of(int which, int n_frames) {
  FrameBlock block;
  block.n_frames = n_frames;
  block.n_vertices = mesh(which).n_vertices();
  block.f32 = frames(which, n_frames).data();
  return block;
}

void set_counters(benchmark::State& state, const FrameBlock& block, double seconds) {
  const double values = static_cast<double>(block.n_frames) * block.n_vertices * 3 * sizeof(float);
  morphcl::bench::set_frame_counters(state, values, values, block.n_frames, seconds);
  state.counters["vertices"] = static_cast<double>(block.n_vertices);
}

// Arguments: mesh, frames in the block, kernel (0 automatic, 1 a work-item per frame, 2 a vector of frames).
// Wall-clock of the whole call: the positions' upload, the kernels and the map of the normals.
void BM_normals_device(benchmark::State& state) {
  std::string why;
  const auto& device = morphcl::bench::bench_device(&why);
  if (!device) {
    state.SkipWithError(why.c_str());
    return;
  }
  const int which = static_cast<int>(state.range(0)), n_frames = static_cast<int>(state.range(1));
  const NormalsKernel kernel = static_cast<NormalsKernel>(state.range(2));
  const FrameBlock block = block_of(which, n_frames);
  morphcl::FrameNormals normals(morphcl::Backend{*device, morphcl::Precision::f32}, mesh(which).F,
                                block.n_vertices, kernel);
  benchmark::DoNotOptimize(normals.add_normals(block).normals_f32);  // builds the work-group functions
  double total = 0;
  for (auto _ : state) {
    const auto start = Clock::now();
    const FrameBlock out = normals.add_normals(block);
    benchmark::DoNotOptimize(out.normals_f32[0]);
    total += std::chrono::duration<double>(Clock::now() - start).count();
  }
  set_counters(state, block, total);
}

// The Eigen reference in double on one thread, the block's frames one after another.
void BM_normals_reference(benchmark::State& state) {
  const int which = static_cast<int>(state.range(0)), n_frames = static_cast<int>(state.range(1));
  const FrameBlock block = block_of(which, n_frames);
  double total = 0;
  for (auto _ : state) {
    const auto start = Clock::now();
    const std::vector<double> out = morphcl::vertex_normals_reference(block, mesh(which).F);
    benchmark::DoNotOptimize(out.data());
    total += std::chrono::duration<double>(Clock::now() - start).count();
  }
  set_counters(state, block, total);
}

void device_sizes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"mesh", "frames", "kernel"});
  for (const int which : {0, 1, 2})
    for (const int n_frames : {1, 3, 16, 64, 256})
      for (const int kernel : {0, 1, 2})
        if (!(which == 2 && n_frames > 64)) b->Args({which, n_frames, kernel});
}

void reference_sizes(benchmark::internal::Benchmark* b) {
  b->ArgNames({"mesh", "frames"});
  for (const int which : {0, 1, 2}) b->Args({which, 16});
}

}  // namespace

BENCHMARK(BM_normals_device)->Apply(device_sizes)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_normals_reference)->Apply(reference_sizes)->UseRealTime()->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) { return morphcl::bench::bench_main(argc, argv); }
