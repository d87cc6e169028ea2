// Blend throughput: the OpenCL kernel against the Eigen reference and against the machine's own fill bandwidth.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "bench_util.hpp"
#include "morphcl/methods/blend.hpp"

namespace {

using morphcl::BlendProblem;
using morphcl::DeviceBlend;
using morphcl::bench::bench_device;
using morphcl::bench::fill_bandwidth;
using morphcl::bench::Store;
using Clock = std::chrono::steady_clock;

constexpr int kDim = 3;

/// Row f moves along shape 0 -> shape 1 -> ... -> shape n-1 with piecewise-linear (hat) weights.
Eigen::MatrixXd path_weights(int n_frames, int n_shapes) {
  if (n_shapes == 2) return morphcl::two_shape_weights(n_frames);
  Eigen::MatrixXd w(n_frames, n_shapes);
  for (int f = 0; f < n_frames; ++f) {
    const double t = n_frames > 1 ? static_cast<double>(f) * (n_shapes - 1) / (n_frames - 1) : 0.0;
    for (int k = 0; k < n_shapes; ++k) w(f, k) = std::max(0.0, 1.0 - std::abs(t - k));
  }
  return w;
}

/// A transition that sweeps across the vertices: vertex i starts moving at f / F = i / (2 V) and arrives
/// half the run later.
Eigen::MatrixXd sweep_vertex_weights(int n_frames, int n_vertices) {
  Eigen::MatrixXd w(static_cast<Eigen::Index>(n_frames) * n_vertices, 2);
  for (int f = 0; f < n_frames; ++f) {
    const double s = n_frames > 1 ? static_cast<double>(f) / (n_frames - 1) : 0.0;
    for (int i = 0; i < n_vertices; ++i) {
      const double t = std::clamp(2.0 * s - static_cast<double>(i) / n_vertices, 0.0, 1.0);
      const Eigen::Index row = static_cast<Eigen::Index>(f) * n_vertices + i;
      w(row, 0) = 1.0 - t;
      w(row, 1) = t;
    }
  }
  return w;
}

/// Random corresponding shapes in [-1, 1]^3, built once per size and kept: the runner calls a benchmark
/// function several times while it sizes the iteration count.
const BlendProblem& problem(int n_vertices, int n_frames, int n_shapes, bool per_vertex) {
  static std::map<std::tuple<int, int, int, bool>, std::unique_ptr<BlendProblem>> cache;
  auto& slot = cache[{n_vertices, n_frames, n_shapes, per_vertex}];
  if (!slot) {
    slot = std::make_unique<BlendProblem>();
    std::mt19937 random(12345);
    std::uniform_real_distribution<double> coordinate(-1.0, 1.0);
    for (int k = 0; k < n_shapes; ++k)
      slot->shapes.push_back(Eigen::MatrixXd::NullaryExpr(n_vertices, kDim, [&] { return coordinate(random); }));
    if (per_vertex) slot->vertex_weights = sweep_vertex_weights(n_frames, n_vertices);
    else slot->weights = path_weights(n_frames, n_shapes);
  }
  return *slot;
}

/// Arguments V, F, n.
const BlendProblem& problem_of(const benchmark::State& state, bool per_vertex) {
  return problem(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
                 static_cast<int>(state.range(2)), per_vertex);
}

/// The counters every blend reports. Rate counters divide by the benchmark's own time, which is the manual
/// (kernel event) time where manual time is used; fraction_of_fill divides by the seconds the caller summed,
/// the same time, so that it prints as a plain number.
void set_counters(benchmark::State& state, const BlendProblem& p, std::size_t real_size, double timed_seconds) {
  const double values = static_cast<double>(p.n_vertices()) * p.dim();
  const double size = static_cast<double>(real_size);
  // What must come in at least once: the shapes and the weights (the full transition state, if any).
  const double weights = static_cast<double>(p.per_vertex() ? p.vertex_weights.size() : p.weights.size());
  morphcl::bench::set_frame_counters(state, values * p.n_frames() * size, (values * p.n_shapes() + weights) * size,
                                     p.n_frames(), timed_seconds);
}

/// All frames of the problem, a block of at most block_frames() at a time (a 1M-vertex block holds only 22
/// frames); returns the kernels' seconds.
double compute_all(DeviceBlend& blend, int n_frames) {
  double seconds = 0;
  for (int first = 0; first < n_frames; first += blend.block_frames())
    seconds += blend.compute(first, std::min(blend.block_frames(), n_frames - first));
  return seconds;
}

const morphcl::Device* device_or_skip(benchmark::State& state) {
  std::string why;
  const auto& device = bench_device(&why);
  if (!device) {
    state.SkipWithError(why.c_str());
    return nullptr;
  }
  return &*device;
}

void run_device(benchmark::State& state, bool per_vertex) {
  const morphcl::Device* device = device_or_skip(state);
  if (!device) return;
  const BlendProblem& p = problem_of(state, per_vertex);
  DeviceBlend blend(*device, morphcl::Precision::f32, p);
  // PoCL generates the work-group function at the first launch of a local size: keep that out of the timing.
  compute_all(blend, p.n_frames());
  double total = 0;
  for (auto _ : state) {
    const double seconds = compute_all(blend, p.n_frames());
    state.SetIterationTime(seconds);
    total += seconds;
  }
  set_counters(state, p, sizeof(float), total);
}

void BM_blend_device(benchmark::State& state) { run_device(state, false); }
void BM_blend_device_per_vertex(benchmark::State& state) { run_device(state, true); }

// Wall-clock compute + deliver: the weights' upload, the launch, the kernel and the map/unmap of the frames;
// kernel_ms and deliver_ms split it.
void BM_blend_device_deliver(benchmark::State& state) {
  const morphcl::Device* device = device_or_skip(state);
  if (!device) return;
  const BlendProblem& p = problem_of(state, false);
  DeviceBlend blend(*device, morphcl::Precision::f32, p);
  compute_all(blend, p.n_frames());
  const morphcl::FrameSink sink = [](const morphcl::FrameBlock& block) {
    float last = block.f32[block.values_per_frame() * static_cast<std::size_t>(block.n_frames) - 1];
    benchmark::DoNotOptimize(last);
  };
  double kernel = 0, deliver = 0, total = 0;
  for (auto _ : state) {
    const auto start = Clock::now();
    for (int first = 0; first < p.n_frames(); first += blend.block_frames()) {
      kernel += blend.compute(first, std::min(blend.block_frames(), p.n_frames() - first));
      const auto mapped = Clock::now();
      blend.deliver(sink);
      deliver += std::chrono::duration<double>(Clock::now() - mapped).count();
    }
    total += std::chrono::duration<double>(Clock::now() - start).count();
  }
  set_counters(state, p, sizeof(float), total);
  state.counters["kernel_ms"] = benchmark::Counter(kernel * 1e3, benchmark::Counter::kAvgIterations);
  state.counters["deliver_ms"] = benchmark::Counter(deliver * 1e3, benchmark::Counter::kAvgIterations);
}

// The library's whole call, as an application (or the Python module) makes it: blend(backend, problem, sink) with
// the inputs uploaded, every block computed and copied by the sink into the caller's array of all the frames:
// preallocated, or (new_array) allocated by each call, uninitialised like numpy.empty, which adds the cost of first
// touching new memory. python/bench/overhead.py makes the same calls from Python (morphcl.linear with and without
// out=): their ratio is the module's overhead.
void run_api(benchmark::State& state, bool new_array) {
  const morphcl::Device* device = device_or_skip(state);
  if (!device) return;
  const BlendProblem& p = problem_of(state, false);
  morphcl::Backend backend;
  backend.device = *device;
  backend.precision = morphcl::Precision::f32;
  const std::size_t n = static_cast<std::size_t>(p.n_frames()) * p.n_vertices() * kDim;
  std::unique_ptr<float[]> frames(new float[n]);
  const morphcl::FrameSink sink = [&](const morphcl::FrameBlock& block) {
    std::copy_n(block.f32, block.values_per_frame() * static_cast<std::size_t>(block.n_frames),
                frames.get() + static_cast<std::size_t>(block.first_frame) * block.values_per_frame());
  };
  morphcl::blend(backend, p, sink);  // the first launch of a local size builds the work-group function
  double total = 0;
  for (auto _ : state) {
    const auto start = Clock::now();
    if (new_array) frames.reset(new float[n]);
    morphcl::blend(backend, p, sink);
    benchmark::DoNotOptimize(frames.get());
    if (new_array) frames.reset();
    total += std::chrono::duration<double>(Clock::now() - start).count();
  }
  set_counters(state, p, sizeof(float), total);
}

void BM_blend_api_into_array(benchmark::State& state) { run_api(state, false); }
void BM_blend_api_into_new_array(benchmark::State& state) { run_api(state, true); }

// Wall-clock compute + deliver of 256 frames of 100k vertices in blocks of at most range(0) MiB: where the frame
// rate stops rising with the block is the block size the library uses (kMaxBlockBytes), since a larger block
// only costs memory.
void BM_blend_block_size(benchmark::State& state) {
  const morphcl::Device* device = device_or_skip(state);
  if (!device) return;
  const BlendProblem& p = problem_of(state, false);
  const std::size_t frame_bytes = static_cast<std::size_t>(p.n_vertices()) * 3 * sizeof(float);
  const int block = static_cast<int>(std::max<std::size_t>(1, (static_cast<std::size_t>(state.range(3)) << 20) / frame_bytes));
  DeviceBlend blend(*device, morphcl::Precision::f32, p, block);
  compute_all(blend, p.n_frames());
  const morphcl::FrameSink sink = [](const morphcl::FrameBlock& b) {
    float last = b.f32[b.values_per_frame() * static_cast<std::size_t>(b.n_frames) - 1];
    benchmark::DoNotOptimize(last);
  };
  double total = 0;
  for (auto _ : state) {
    const auto start = Clock::now();
    for (int first = 0; first < p.n_frames(); first += blend.block_frames()) {
      blend.compute(first, std::min(blend.block_frames(), p.n_frames() - first));
      blend.deliver(sink);
    }
    total += std::chrono::duration<double>(Clock::now() - start).count();
  }
  set_counters(state, p, sizeof(float), total);
  state.counters["block_frames"] = blend.block_frames();
}

// The reference computes and stores double frames, twice the kernel's bytes for the same frames: compare
// frames_per_second. Its time includes allocating (and page-faulting) the result, as every caller pays.
void BM_blend_reference(benchmark::State& state) {
  const BlendProblem& p = problem_of(state, false);
  // The first call of a size pays once for what the allocator learns from it (seconds at 1M vertices).
  benchmark::DoNotOptimize(morphcl::blend_reference(p, 0, p.n_frames()).data());
  double total = 0;
  for (auto _ : state) {
    const auto start = Clock::now();
    auto frames = morphcl::blend_reference(p, 0, p.n_frames());
    benchmark::DoNotOptimize(frames.data());
    benchmark::ClobberMemory();
    total += std::chrono::duration<double>(Clock::now() - start).count();
  }
  set_counters(state, p, sizeof(double), total);
}

void run_fill(benchmark::State& state, Store store) {
  auto& buffer = morphcl::bench::FillBuffer::instance();
  const int threads = static_cast<int>(state.range(0));
  float value = 1.0f;
  for (auto _ : state) {
    buffer.fill(threads, value, store);
    value += 1.0f;
  }
  state.counters["bytes_per_second"] = benchmark::Counter(static_cast<double>(morphcl::bench::FillBuffer::kBytes),
                                                          benchmark::Counter::kIsIterationInvariantRate);
}

void BM_fill_bandwidth(benchmark::State& state) { run_fill(state, Store::cached); }

// The device's write ceiling (kernels/fill_values.cl), as the frame kernels' fraction_of_device_fill uses it.
void BM_fill_device(benchmark::State& state) {
  const double rate = morphcl::bench::device_fill_bandwidth();
  if (rate <= 0) {
    state.SkipWithError("no OpenCL device");
    return;
  }
  for (auto _ : state) state.SetIterationTime(static_cast<double>(morphcl::bench::FillBuffer::kBytes) / rate);
  state.counters["bytes_per_second"] = benchmark::Counter(rate);
}

void BM_fill_bandwidth_streaming(benchmark::State& state) {
  if (!morphcl::bench::has_streaming_stores()) {
    state.SkipWithError("no streaming stores in this build");
    return;
  }
  run_fill(state, Store::streaming);
}

void blend_sizes(benchmark::internal::Benchmark* b) {
  for (const int v : {10'000, 100'000, 1'000'000})
    for (const int n : {2, 8}) b->Args({v, 64, n});
}

}  // namespace

BENCHMARK(BM_fill_bandwidth)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_fill_device)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_fill_bandwidth_streaming)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_blend_device)->Apply(blend_sizes)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_blend_device_per_vertex)->Args({100'000, 64, 2})->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_blend_device_deliver)->Args({100'000, 64, 2})->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_blend_api_into_array)->Args({100'000, 64, 2})->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_blend_api_into_new_array)->Args({100'000, 64, 2})->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_blend_block_size)
    ->ArgsProduct({{100'000}, {256}, {2}, {1, 2, 4, 8, 16, 32, 64, 128, 256}})
    ->ArgNames({"V", "F", "n", "block_MiB"})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
// One iteration of the 1M-vertex reference takes seconds: the minimum time's first trial already suffices.
BENCHMARK(BM_blend_reference)->Apply(blend_sizes)->UseRealTime()->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) { return morphcl::bench::bench_main(argc, argv); }
