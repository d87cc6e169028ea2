// Differential frames: the batched PCG on the device (three warm starts) against CHOLMOD's supernodal Cholesky,
// Eigen's LDLT, Eigen's CG and ViennaCL's CG on the same OpenCL device, on subdivided spheres with every 100th
// vertex anchored and a wave (onset) schedule of 64 frames, converged to a relative residual of 1e-5 in float;
// and a separable mask (one solve, then the blend kernel) against the plain two-shape blend.
#include <benchmark/benchmark.h>

#include <Eigen/CholmodSupport>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <tuple>

#include "bench_shapes.hpp"
#include "bench_util.hpp"
#include "morphcl/solvers/amg.hpp"
#include "morphcl/solvers/batched_pcg.hpp"
#include "morphcl/methods/blend.hpp"
#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/methods/differential.hpp"
#include "morphcl/solvers/eigen_backend.hpp"
#include "viennacl_peer.hpp"

namespace {

using morphcl::bench::bench_device;
using Clock = std::chrono::steady_clock;
constexpr int kFrames = 64;
constexpr double kTolerance = 1e-5;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// The workload: a sphere, a bumpy copy, anchors every 100th vertex, a wave across x (level 0: the bent tube of
// bench_shapes.hpp with one anchor, a wave along it); the direct solution (LDLT) to check every solver's positions
// against.
struct Workload {
  morphcl::Shape a, b;
  Eigen::MatrixXd state;
  morphcl::DifferentialPlan plan;
  Eigen::MatrixXd B, X0;           // #free by 3 * kFrames right-hand sides and linear warm starts
  std::vector<double> direct;      // the LDLT reference frames
  double diagonal = 0;             // the bounding-box diagonal of the source
};

const Workload& workload(int subdivisions) {
  static std::map<int, std::unique_ptr<Workload>> cache;
  auto& w = cache[subdivisions];
  if (!w) {
    w = std::make_unique<Workload>();
    morphcl::DifferentialOptions options;
    if (subdivisions == 0) {
      // The bent tube, a wave along it, the default anchors (one: no vertex keeps still): near-Neumann.
      std::tie(w->a, w->b) = morphcl::bench::bent_tube();
      Eigen::VectorXd onset(w->a.n_vertices());
      for (int i = 0; i < w->a.n_vertices(); ++i) onset(i) = 0.6 * w->a.V(i, 2) / 4;
      w->state = morphcl::onset_state(onset, 0.4, kFrames);
    } else {
      w->a = morphcl::icosphere(subdivisions);
      w->b = morphcl::bumpy_copy(w->a, 0.3);
      Eigen::VectorXd onset(w->a.n_vertices());
      for (int i = 0; i < w->a.n_vertices(); ++i) onset(i) = 0.35 * (w->a.V(i, 0) + 1);
      w->state = morphcl::onset_state(onset, 0.3, kFrames);
      for (int i = 0; i < w->a.n_vertices(); i += 100) options.anchors.push_back(i);
    }
    w->plan = morphcl::make_differential_plan(w->a, w->b, w->state, options);
    w->B.resize(w->plan.n_free(), 3 * kFrames);
    w->X0.resize(w->plan.n_free(), 3 * kFrames);
    for (int f = 0; f < kFrames; ++f) {
      w->B.middleCols(3 * f, 3) = morphcl::differential_rhs(w->plan, w->state, f);
      w->X0.middleCols(3 * f, 3) = morphcl::linear_warm_start(w->plan, w->state, f);
    }
    w->direct = morphcl::differential_frames_reference(w->plan, w->state);
    w->diagonal = (w->a.V.colwise().maxCoeff() - w->a.V.colwise().minCoeff()).norm();
  }
  return *w;
}

// The largest distance of a solver's free-vertex positions (#free by 3 * kFrames) from the direct solution, over the
// bounding-box diagonal.
double error_of_free(const Workload& w, const Eigen::MatrixXd& X) {
  double worst = 0;
  const int n = w.plan.n_vertices;
  for (int f = 0; f < kFrames; ++f)
    for (int k = 0; k < w.plan.n_free(); ++k)
      for (int c = 0; c < 3; ++c) {
        const std::size_t at = (static_cast<std::size_t>(f) * n + static_cast<std::size_t>(w.plan.free[k])) * 3 + c;
        worst = std::max(worst, std::abs(X(k, 3 * f + c) - w.direct[at]));
      }
  return worst / w.diagonal;
}

double error_of_frames(const Workload& w, const std::vector<double>& frames) {
  double worst = 0;
  for (std::size_t k = 0; k < frames.size(); ++k) worst = std::max(worst, std::abs(frames[k] - w.direct[k]));
  return worst / w.diagonal;
}

// The largest true relative residual ||b - K x|| / ||b|| of the frames' columns, in double: in float the solver's
// own is its recurrence's, which can fall on where the true one has stopped.
double true_residual_of_frames(const Workload& w, const std::vector<double>& frames) {
  const int n = w.plan.n_vertices;
  double worst = 0;
  Eigen::VectorXd x(w.plan.n_free());
  for (int j = 0; j < 3 * kFrames; ++j) {
    for (int k = 0; k < w.plan.n_free(); ++k)
      x(k) = frames[(static_cast<std::size_t>(j / 3) * n + static_cast<std::size_t>(w.plan.free[k])) * 3 + j % 3];
    const double b = w.B.col(j).norm();
    if (b > 0) worst = std::max(worst, (w.B.col(j) - w.plan.K * x).norm() / b);
  }
  return worst;
}

// frames/s from the time of `rhs_per_iteration` right-hand sides per benchmark iteration.
void set_counters(benchmark::State& state, const Workload& w, double rhs_per_iteration, double error) {
  using benchmark::Counter;
  state.counters["frames_per_second"] = Counter(rhs_per_iteration / 3, Counter::kIsIterationInvariantRate);
  state.counters["vertices"] = Counter(w.plan.n_vertices);
  state.counters["error_over_diagonal"] = Counter(error);
}

// `count` columns spread evenly over the run's 3 * kFrames (the early frames barely move: easy for any solver).
std::vector<int> sample_columns(int count) {
  std::vector<int> columns;
  for (int k = 0; k < count; ++k) columns.push_back((k * 3 * kFrames) / count + k % 3);
  return columns;
}

const char* kWarmNames[] = {"zero", "linear", "neighbours", "bisection", "projection"};

void BM_differential_device(benchmark::State& state) {
  const auto& device = bench_device();
  if (!device) {
    state.SkipWithError("no OpenCL device");
    return;
  }
  const Workload& w = workload(static_cast<int>(state.range(0)));
  const auto warm = static_cast<morphcl::WarmStart>(state.range(1));
  morphcl::DifferentialSolveOptions options;
  options.tolerance = kTolerance;
  options.warm_start = warm;
  options.preconditioner = state.range(2) ? morphcl::Preconditioner::jacobi : morphcl::Preconditioner::amg;
  state.SetLabel(std::string("float, warm start ") + kWarmNames[state.range(1)] +
                 (state.range(2) ? ", Jacobi" : ", AMG"));
  morphcl::DifferentialSolveStats stats;
  // The frames go into one buffer made (and touched) before the timing, as the factor-once solvers below solve into
  // a matrix they reuse: a consumer's own memory is not the solver's cost, the copy into it is counted.
  std::vector<double> frames(w.direct.size(), 0.0);
  double seconds = 0;
  for (auto _ : state) {
    const auto start = Clock::now();
    morphcl::differential_frames_device(
        *device, morphcl::Precision::f32, w.plan, w.state, options,
        [&](const morphcl::FrameBlock& b) {
          std::copy(b.f64, b.f64 + b.values_per_frame() * static_cast<std::size_t>(b.n_frames),
                    frames.begin() + static_cast<std::ptrdiff_t>(b.values_per_frame() * b.first_frame));
        },
        &stats);
    benchmark::DoNotOptimize(frames.data());
    seconds += seconds_since(start);
  }
  state.counters["basis"] = stats.basis;
  set_counters(state, w, 3.0 * kFrames, error_of_frames(w, frames));
  state.counters["pcg_iterations"] = stats.iterations;
  state.counters["reported_residual"] = stats.worst_residual;
  state.counters["true_relative_residual"] = true_residual_of_frames(w, frames);
  // Float's floor predicted from rounding, and its first pass checked in double; past either the run went to double.
  state.counters["rounding_floor"] = stats.rounding_floor;
  state.counters["checked_residual"] = stats.checked_residual;
  state.counters["solved_in_double"] = stats.solved_in_double ? 1 : 0;
  if (warm == morphcl::WarmStart::neighbours || warm == morphcl::WarmStart::bisection ||
      warm == morphcl::WarmStart::projection)
    state.counters["later_pass_iterations"] = stats.second_pass_iterations;
  state.counters["column_iterations"] = static_cast<double>(stats.column_iterations);
  // What the factor-once solvers' frames_per_second leaves out (their factorisation): the setup, and the rate
  // without it.
  state.counters["setup_seconds"] = stats.setup_seconds;
  state.counters["rhs_seconds"] = stats.rhs_seconds;
  state.counters["frames_per_second_after_setup"] = kFrames / (seconds / static_cast<double>(state.iterations()) - stats.setup_seconds);
}

// A direct solver of Eigen's interface: factor K once (timed apart), then all 192 right-hand sides per iteration.
template <class Factorization>
void bench_factor_once(benchmark::State& state, const char* label) {
  // The device's kept buffers (Device::kept_bytes) go back first: on a virtual machine that hands freed memory to
  // its host, the solver's fresh blocks would otherwise come from memory the host must back anew (CHOLMOD's level-7
  // solves measured 44-60 frames/s after the device's runs, against 52-69 on their own).
  if (const auto& device = morphcl::bench::bench_device()) device->release_kept_buffers();
  const Workload& w = workload(static_cast<int>(state.range(0)));
  const Eigen::SparseMatrix<double> K = w.plan.K;
  const auto start = Clock::now();
  Factorization factorization(K);
  const double factor_seconds = seconds_since(start);
  if (factorization.info() != Eigen::Success) {
    state.SkipWithError("the factorisation of K failed");
    return;
  }
  Eigen::MatrixXd X;
  double seconds = 0;
  for (auto _ : state) {
    const auto solve_start = Clock::now();
    X = factorization.solve(w.B);
    benchmark::DoNotOptimize(X.data());
    seconds += seconds_since(solve_start);
  }
  state.SetLabel(label);
  set_counters(state, w, 3.0 * kFrames, error_of_free(w, X));
  state.counters["factor_seconds"] = factor_seconds;
  // The rate of a run that factors for its frames, as the device's frames_per_second includes its setup.
  state.counters["frames_per_second_with_factor"] = kFrames / (seconds / static_cast<double>(state.iterations()) + factor_seconds);
}

void BM_differential_cholmod(benchmark::State& state) {
  bench_factor_once<Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>>>(
      state, "supernodal, factor once, 192 right-hand sides in one solve");
}

void BM_differential_eigen_ldlt(benchmark::State& state) {
  bench_factor_once<Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>>(state, "factor once, 192 right-hand sides");
}

// Eigen's CG with the diagonal preconditioner, one column at a time from the linear warm start; a sample of
// columns (the time per right-hand side is what counts).
void BM_differential_eigen_cg(benchmark::State& state) {
  const Workload& w = workload(static_cast<int>(state.range(0)));
  const int columns = 12;
  const Eigen::SparseMatrix<double> K = w.plan.K;
  Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower | Eigen::Upper> cg(K);
  cg.setTolerance(kTolerance);
  int iterations = 0;
  for (auto _ : state) {
    for (const int col : sample_columns(columns)) {
      Eigen::VectorXd x = cg.solveWithGuess(w.B.col(col), w.X0.col(col));
      iterations = std::max(iterations, static_cast<int>(cg.iterations()));
      benchmark::DoNotOptimize(x.data());
    }
  }
  state.SetLabel("diagonal preconditioner, one column at a time, linear warm start");
  set_counters(state, w, columns, 0);
  state.counters["pcg_iterations"] = iterations;
}

void BM_differential_viennacl_cg(benchmark::State& state) {
  const Workload& w = workload(static_cast<int>(state.range(0)));
  const int columns = 12;
  morphcl::bench::ViennaclRun run;
  for (auto _ : state) {
    run = morphcl::bench::viennacl_cg(w.plan.K, w.B, w.X0, sample_columns(columns), kTolerance);
    state.SetIterationTime(run.seconds_per_rhs * columns);
  }
  state.SetLabel("float, Jacobi, one column at a time, linear warm start, default OpenCL device");
  set_counters(state, w, columns, 0);
  state.counters["pcg_iterations"] = run.iterations;
  state.counters["true_relative_residual"] = run.worst_true_residual;
}

// Times the blend kernel on `problem` (device event time, all kFrames per iteration) after one untimed pass: the
// output buffer's pages are touched the first time a kernel writes them.
void time_blend(benchmark::State& state, const morphcl::Device& device, const morphcl::BlendProblem& problem) {
  morphcl::DeviceBlend blend(device, morphcl::Precision::f32, problem);
  const auto all_frames = [&] {
    double seconds = 0;
    for (int first = 0; first < kFrames; first += blend.block_frames())
      seconds += blend.compute(first, std::min(blend.block_frames(), kFrames - first));
    return seconds;
  };
  all_frames();
  for (auto _ : state) state.SetIterationTime(all_frames());
}

// A separable mask (a cap of the sphere): one solve of 3 columns, then every frame by the blend kernel; against
// the two-shape blend of the same size.
void BM_differential_separable(benchmark::State& state) {
  const auto& device = bench_device();
  if (!device) {
    state.SkipWithError("no OpenCL device");
    return;
  }
  const morphcl::Backend backend{*device, morphcl::Precision::f32};
  const Workload& w = workload(static_cast<int>(state.range(0)));
  Eigen::VectorXd mask(w.a.n_vertices());
  for (int i = 0; i < w.a.n_vertices(); ++i) mask(i) = w.a.V(i, 2) > 0.3 ? 1.0 : 0.0;
  const Eigen::MatrixXd cap = morphcl::mask_state(mask, kFrames);
  const morphcl::DifferentialPlan plan = morphcl::make_differential_plan(w.a, w.b, cap);
  const morphcl::SeparableState separable = *morphcl::separable_form(cap);
  const auto start = Clock::now();
  const auto basis = morphcl::separable_basis(backend, plan, separable, kTolerance);
  const double solve_seconds = seconds_since(start);
  const morphcl::BlendProblem problem = morphcl::separable_blend_problem(plan, separable, basis);
  time_blend(state, *device, problem);
  state.SetLabel("one solve, then the blend kernel (device time)");
  state.counters["frames_per_second"] = benchmark::Counter(kFrames, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["solve_seconds"] = solve_seconds;
  state.counters["vertices"] = w.plan.n_vertices;
}

void BM_blend_same_size(benchmark::State& state) {
  const auto& device = bench_device();
  if (!device) {
    state.SkipWithError("no OpenCL device");
    return;
  }
  const Workload& w = workload(static_cast<int>(state.range(0)));
  morphcl::BlendProblem problem;
  problem.shapes = {w.a.V, w.b.V};
  problem.weights = morphcl::two_shape_weights(kFrames);
  time_blend(state, *device, problem);
  state.SetLabel("two-shape blend (device time)");
  state.counters["frames_per_second"] = benchmark::Counter(kFrames, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["vertices"] = w.plan.n_vertices;
}

// Zero-start AMG-PCG to 1e-5 on the wave's first frames: iterations against the mesh size, and the setup.
void BM_amg_cold_iterations(benchmark::State& state) {
  const auto level = static_cast<int>(state.range(0));
  const morphcl::Shape a = morphcl::icosphere(level);
  const bool one_anchor = state.range(1) != 0;
  morphcl::DifferentialOptions options;
  for (int i = 0; i < a.n_vertices(); i += one_anchor ? a.n_vertices() : 100) options.anchors.push_back(i);
  Eigen::MatrixXd st = Eigen::MatrixXd::Constant(1, a.n_vertices(), 0.5);
  const auto plan = morphcl::make_differential_plan(a, morphcl::bumpy_copy(a, 0.3), st, options);
  morphcl::AmgHierarchy h;
  int iterations = 0;
  for (auto _ : state) {
    h = morphcl::amg_setup(plan.K);
    morphcl::EigenBackend backend(2);
    morphcl::AmgPreconditioner<morphcl::EigenBackend> M(backend, h);
    const morphcl::EigenBackend::Block B = morphcl::differential_rhs(plan, st, 0);
    morphcl::EigenBackend::Block X = backend.make_block(B.rows(), B.cols());
    morphcl::PcgOptions pcg;
    pcg.tolerance = kTolerance;
    iterations = morphcl::batched_pcg(backend, plan.K, B, X, pcg, &M).iterations;
  }
  state.SetLabel(std::string(one_anchor ? "one anchor" : "every 100th vertex anchored") + ", " + h.describe());
  state.counters["rows"] = static_cast<double>(plan.n_free());
  state.counters["pcg_iterations"] = iterations;
  state.counters["levels"] = h.n_levels();
  state.counters["operator_complexity"] = h.operator_complexity();
  state.counters["setup_seconds"] = h.setup_seconds;
}

}  // namespace

// Arguments: icosphere level, warm start (kWarmNames), AMG (0) or Jacobi (1).
BENCHMARK(BM_differential_device)
    ->Args({6, 3, 0})
    ->Args({6, 4, 0})
    ->Args({6, 3, 1})
    ->Args({7, 3, 0})
    ->Args({7, 4, 0})
    ->Args({7, 3, 1})
    ->Args({0, 3, 0})
    ->Args({0, 4, 0})
    ->Args({0, 3, 1})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_differential_cholmod)->Arg(0)->Arg(6)->Arg(7)->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_differential_eigen_ldlt)->Arg(0)->Arg(6)->Arg(7)->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_differential_eigen_cg)->Arg(6)->Arg(7)->UseRealTime()->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_differential_viennacl_cg)->Arg(6)->Arg(7)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_differential_separable)->Arg(6)->Arg(7)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_blend_same_size)->Arg(6)->Arg(7)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_amg_cold_iterations)
    ->ArgsProduct({{4, 5, 6, 7, 8}, {0, 1}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

int main(int argc, char** argv) { return morphcl::bench::bench_main(argc, argv); }
