// As-rigid-as-possible frames, F = 64: the device (right-hand sides by kernels/arap.cl, the frames' columns
// by the batched PCG over the reverse Cuthill–McKee renumbering, float relative residual 1e-5 refined or double
// 1e-10, warm-started from the linear blend or by the two-pass neighbours scheme) against the Eigen reference that
// factors K once and back-substitutes every frame, and against refactoring K every frame (as published
// implementations that rebuild the system per frame do). Workloads: a 2-D grid of 100 352 triangles turned and twisted, and a 3-D icosphere of
// level 6 (81 920 faces) into its bumpy, turned copy; a bent tube; and a volume: a tetrahedral bar of 100 800
// tetrahedra (42 by 20 by 20 cubes, 18 963 vertices) twisted by 180 degrees.
#include <benchmark/benchmark.h>

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <string>

#include "bench_shapes.hpp"
#include "bench_util.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/methods/affine_frames.hpp"
#include "morphcl/methods/arap.hpp"
#include "morphcl/io/builtin_shapes.hpp"

namespace {

using morphcl::bench::bench_device;
using Clock = std::chrono::steady_clock;
constexpr int kFrames = 64;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// A 224 by 224 grid of split squares in the unit square (100 352 triangles, 50 625 vertices), and a copy
// stretched, twisted by up to 2 radians with the distance from the centre, and turned by 2 radians.
std::pair<morphcl::Shape, morphcl::Shape> twisted_grid(int n) {
  morphcl::Shape a;
  a.V.resize((n + 1) * (n + 1), 3);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) a.V.row(j * (n + 1) + i) << static_cast<double>(i) / n, static_cast<double>(j) / n, 0;
  a.F.resize(2 * n * n, 3);
  int f = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int v = j * (n + 1) + i, up = v + n + 1;
      a.F.row(f++) << v, v + 1, up + 1;
      a.F.row(f++) << v, up + 1, up;
    }
  a.source = "<grid>";
  morphcl::Shape b = a;
  for (int k = 0; k < a.n_vertices(); ++k) {
    const double x = 1.3 * (a.V(k, 0) - 0.5), y = 0.8 * (a.V(k, 1) - 0.5);
    const double angle = 2.0 + 2.0 * std::hypot(x, y);
    b.V(k, 0) = std::cos(angle) * x - std::sin(angle) * y;
    b.V(k, 1) = std::sin(angle) * x + std::cos(angle) * y;
  }
  b.source = "<twisted grid>";
  return {a, b};
}

struct Workload {
  morphcl::Shape a, b;
  morphcl::ArapPlan plan;
  double plan_seconds = 0;
  std::vector<double> ts;
};

// 2: the 2-D grid; 3: the 3-D icosphere; 4: the bent tube (26 000 vertices, one pinned vertex); 5: the twisted
// tetrahedral bar.
const Workload& workload(int which) {
  static std::map<int, std::unique_ptr<Workload>> cache;
  auto& w = cache[which];
  if (!w) {
    w = std::make_unique<Workload>();
    if (which == 2) {
      std::tie(w->a, w->b) = twisted_grid(224);
    } else if (which == 4) {
      std::tie(w->a, w->b) = morphcl::bench::bent_tube();
    } else if (which == 5) {
      w->a = morphcl::twisting_bar(0, 42, 20, 20);
      w->b = morphcl::twisting_bar(morphcl::kPi, 42, 20, 20);
    } else {
      w->a = morphcl::icosphere(6);
      w->b = morphcl::bumpy_copy(w->a, 2.0);
    }
    const auto start = Clock::now();
    w->plan = morphcl::make_arap_plan(w->a, w->b);
    w->plan_seconds = seconds_since(start);
    w->ts = morphcl::frame_times(kFrames);
  }
  return *w;
}

void set_counters(benchmark::State& state, const Workload& w) {
  using benchmark::Counter;
  state.counters["frames_per_second"] = Counter(kFrames, Counter::kIsIterationInvariantRate);
  state.counters["vertices"] = w.plan.n_vertices;
  state.counters["faces"] = w.plan.n_faces();
  state.counters["plan_seconds"] = w.plan_seconds;
}

void BM_arap_device(benchmark::State& state) {
  const auto& device = bench_device();
  if (!device) {
    state.SkipWithError("no OpenCL device");
    return;
  }
  const Workload& w = workload(static_cast<int>(state.range(0)));
  const auto precision = state.range(1) ? morphcl::Precision::f64 : morphcl::Precision::f32;
  if (precision == morphcl::Precision::f64 && !device->info().fp64) {
    state.SkipWithError("no fp64");
    return;
  }
  const morphcl::Backend backend{*device, precision};
  const auto warm = state.range(2) == 2   ? morphcl::ArapWarmStart::projection
                    : state.range(2) == 1 ? morphcl::ArapWarmStart::neighbours
                                          : morphcl::ArapWarmStart::linear;
  const auto preconditioner = state.range(3) ? morphcl::Preconditioner::jacobi : morphcl::Preconditioner::amg;
  const auto residency = state.range(4) == 2   ? morphcl::Residency::device
                         : state.range(4) == 1 ? morphcl::Residency::host
                                               : morphcl::Residency::automatic;
  if (residency == morphcl::Residency::device && !device->info().fp64) {
    state.SkipWithError("no fp64");
    return;
  }
  morphcl::ArapSolveStats stats;
  const std::vector<double> reference = morphcl::arap_frames_reference(w.plan, w.ts);
  double worst = 0;
  for (auto _ : state) {
    worst = 0;
    try {
      morphcl::arap(
          backend, w.plan, w.ts,
          [&](const morphcl::FrameBlock& b) {
            const std::size_t base = static_cast<std::size_t>(b.first_frame) * b.values_per_frame();
            for (std::size_t k = 0; k < b.values_per_frame() * static_cast<std::size_t>(b.n_frames); ++k)
              worst = std::max(worst, std::abs(b.f64[k] - reference[base + k]));
          },
          &stats, 0, warm, preconditioner, residency);
    } catch (const morphcl::Error& e) {
      state.SkipWithError(e.what());
      return;
    }
  }
  const double diagonal = (w.a.V.colwise().maxCoeff() - w.a.V.colwise().minCoeff()).norm();
  state.counters["error_over_diagonal"] = worst / diagonal;
  state.counters["refinements"] = stats.refinements;
  state.counters["worst_residual"] = stats.worst_residual;
  state.SetLabel(std::string(precision == morphcl::Precision::f64 ? "double, residual 1e-10" : "float, residual 1e-5") +
                 (warm == morphcl::ArapWarmStart::projection   ? ", projection warm start"
                  : warm == morphcl::ArapWarmStart::neighbours ? ", neighbours warm start"
                                                               : ", linear warm start") +
                 (state.range(3) ? ", Jacobi" : ", " + stats.solver) +
                 (stats.resident ? ", blocks on the device" : ", blocks on the host"));
  set_counters(state, w);
  state.counters["pcg_iterations"] = stats.iterations;
  state.counters["second_pass_iterations"] = stats.second_pass_iterations;
  state.counters["column_products"] = static_cast<double>(stats.column_products);
  state.counters["rhs_seconds"] = stats.rhs_seconds;
  state.counters["solve_seconds"] = stats.solve_seconds;
  state.counters["place_seconds"] = stats.place_seconds;
  state.counters["moved_MiB"] = static_cast<double>(stats.moved_bytes) / (1 << 20);
}

// The reference as the library runs it: factor once, then per frame the right-hand side, two or three
// back-substitutions and the placement.
void BM_arap_reference_factor_once(benchmark::State& state) {
  const Workload& w = workload(static_cast<int>(state.range(0)));
  std::vector<double> frames;
  for (auto _ : state) {
    frames = morphcl::arap_frames_reference(w.plan, w.ts);
    benchmark::DoNotOptimize(frames.data());
  }
  const auto start = Clock::now();
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt{Eigen::SparseMatrix<double>(w.plan.K)};
  state.counters["factor_seconds"] = seconds_since(start);
  Eigen::MatrixXd rhs;
  const auto rhs_start = Clock::now();
  for (double t : w.ts) rhs = morphcl::arap_rhs(w.plan, t);
  state.counters["rhs_seconds"] = seconds_since(rhs_start);
  state.SetLabel("Eigen SimplicialLDLT, factor once, double");
  set_counters(state, w);
}

// What rebuilding the system every frame costs: factor K, then solve, for each frame.
void BM_arap_reference_refactor(benchmark::State& state) {
  const Workload& w = workload(static_cast<int>(state.range(0)));
  const Eigen::SparseMatrix<double> K = w.plan.K;
  for (auto _ : state) {
    for (double t : w.ts) {
      Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(K);
      const Eigen::MatrixXd x = ldlt.solve(morphcl::arap_rhs(w.plan, t));
      const Eigen::MatrixXd frame = morphcl::arap_place(w.plan, x, t);
      benchmark::DoNotOptimize(frame.data());
    }
  }
  state.SetLabel("Eigen SimplicialLDLT, refactored every frame, double");
  set_counters(state, w);
}

}  // namespace

// Arguments: workload (2 to 5), double (1) or float (0), projection (2), neighbours (1) or linear (0) warm start,
// AMG (0) or Jacobi (1), blocks where the device puts them (0), on the host (1) or on the device (2).
BENCHMARK(BM_arap_device)
    ->ArgsProduct({{2, 3}, {0}, {1, 2}, {0}, {0}})
    ->Args({2, 0, 1, 1, 0})
    ->Args({3, 0, 1, 1, 0})
    ->Args({2, 1, 2, 0, 0})
    ->Args({3, 1, 2, 0, 0})
    ->Args({4, 0, 2, 0, 0})
    ->Args({4, 0, 1, 0, 0})
    ->Args({4, 0, 2, 1, 0})
    ->Args({5, 0, 2, 0, 0})
    ->Args({5, 0, 1, 0, 0})
    ->ArgsProduct({{2, 3, 4, 5}, {0, 1}, {2}, {0}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_arap_reference_factor_once)->Arg(2)->Arg(3)->Arg(4)->Arg(5)->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_arap_reference_refactor)->Arg(2)->Arg(3)->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(1);

int main(int argc, char** argv) { return morphcl::bench::bench_main(argc, argv); }
