// Differential frames: the batched PCG on the device against the Eigen PCG (same solver text) and the
// factor-once LDLT reference, on subdivided spheres with every 100th vertex anchored and a wave (onset) schedule.
#include <benchmark/benchmark.h>
#include <morphcl/batched_pcg.hpp>
#include <morphcl/eigen_backend.hpp>

#include <chrono>
#include <map>
#include <memory>

#include "bench_util.hpp"
#include "morphcl/builtin_shapes.hpp"
#include "morphcl/differential.hpp"

namespace {

using morphcl::bench::bench_device;
using Clock = std::chrono::steady_clock;
constexpr int kFrames = 64;

// The workload of the issue: a sphere, a bumpy copy, anchors every 100th vertex, a wave across x.
struct Workload {
  morphcl::Shape a, b;
  Eigen::MatrixXd state;
  morphcl::DifferentialPlan plan;
};

const Workload& workload(int subdivisions) {
  static std::map<int, std::unique_ptr<Workload>> cache;
  auto& w = cache[subdivisions];
  if (!w) {
    w = std::make_unique<Workload>();
    w->a = morphcl::icosphere(subdivisions);
    w->b = morphcl::bumpy_copy(w->a, 0.3);
    Eigen::VectorXd onset(w->a.n_vertices());
    for (int i = 0; i < w->a.n_vertices(); ++i) onset(i) = 0.35 * (w->a.V(i, 0) + 1);
    w->state = morphcl::onset_state(onset, 0.3, kFrames);
    morphcl::DifferentialOptions options;
    for (int i = 0; i < w->a.n_vertices(); i += 100) options.anchors.push_back(i);
    w->plan = morphcl::make_differential_plan(w->a, w->b, w->state, options);
  }
  return *w;
}

void set_counters(benchmark::State& state, const Workload& w, int iterations) {
  using benchmark::Counter;
  state.counters["frames_per_second"] = Counter(kFrames, Counter::kIsIterationInvariantRate);
  state.counters["right_hand_sides_per_second"] = Counter(3.0 * kFrames, Counter::kIsIterationInvariantRate);
  state.counters["vertices"] = Counter(w.plan.n_vertices);
  if (iterations >= 0) state.counters["pcg_iterations"] = Counter(iterations);
}

void BM_differential_device(benchmark::State& state) {
  const auto& device = bench_device();
  if (!device) {
    state.SkipWithError("no OpenCL device");
    return;
  }
  const Workload& w = workload(static_cast<int>(state.range(0)));
  const auto precision = device->info().fp64 ? morphcl::Precision::f64 : morphcl::Precision::f32;
  morphcl::DifferentialSolveStats stats;
  // Warm-up builds the programs; positions to 1e-6 of the size need no tighter residual than this.
  const double tolerance = precision == morphcl::Precision::f64 ? 1e-8 : 1e-5;
  morphcl::differential_frames_device(*device, precision, w.plan, w.state, tolerance, &stats);
  for (auto _ : state) {
    auto frames = morphcl::differential_frames_device(*device, precision, w.plan, w.state, tolerance, &stats);
    benchmark::DoNotOptimize(frames.data());
  }
  set_counters(state, w, stats.iterations);
}

void BM_differential_eigen_pcg(benchmark::State& state) {
  const Workload& w = workload(static_cast<int>(state.range(0)));
  using Block = morphcl::EigenBackend::Block;
  const Eigen::Index m = 3 * kFrames;
  Block B(w.plan.n_free(), m), X0(w.plan.n_free(), m);
  for (int f = 0; f < kFrames; ++f) {
    B.middleCols(3 * f, 3) = morphcl::differential_rhs(w.plan, w.state, f);
    X0.middleCols(3 * f, 3) = morphcl::linear_warm_start(w.plan, w.state, f);
  }
  morphcl::EigenBackend backend(2);
  morphcl::PcgOptions options;
  options.tolerance = 1e-8;
  int iterations = 0;
  for (auto _ : state) {
    Block X = X0;
    iterations = morphcl::batched_pcg(backend, w.plan.K, B, X, options).iterations;
    benchmark::DoNotOptimize(X.data());
  }
  set_counters(state, w, iterations);
}

void BM_differential_ldlt(benchmark::State& state) {
  const Workload& w = workload(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    auto frames = morphcl::differential_frames_reference(w.plan, w.state);
    benchmark::DoNotOptimize(frames.data());
  }
  set_counters(state, w, -1);
}

}  // namespace

BENCHMARK(BM_differential_device)->Arg(5)->Arg(6)->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_differential_eigen_pcg)->Arg(5)->Arg(6)->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_differential_ldlt)->Arg(5)->Arg(6)->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(2);

int main(int argc, char** argv) { return morphcl::bench::bench_main(argc, argv); }
