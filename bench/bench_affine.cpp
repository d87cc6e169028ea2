// Affine morph throughput: the apply_affine_frames kernel against the Eigen reference and the machine's fill
// bandwidth, and the host's one-off cost of the plan (fit and decomposition) those frames come from.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "bench_util.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/methods/affine_frames.hpp"
#include "morphcl/methods/affine_math.hpp"

namespace {

using morphcl::DeviceAffine;
using morphcl::bench::bench_device;
using morphcl::bench::fill_bandwidth;
using Clock = std::chrono::steady_clock;

/// A random source in [-1, 1]^dim and its target: the source rotated, sheared, stretched and moved, plus a little
/// noise so that the residual is not zero.
struct ShapePair {
  Eigen::MatrixXd V0, V1;
};

/// The matrices and ts of one block of frames.
struct FrameRange {
  int first = 0;
  std::vector<Eigen::MatrixXd> matrices;
  std::vector<double> ts;
};

/// A real plan and its frames, uniform in t, cut into blocks of the device's block size (or one block).
struct AffineProblem {
  const ShapePair* shapes = nullptr;
  morphcl::AffinePlan plan;
  std::vector<Eigen::MatrixXd> matrices;
  std::vector<double> ts;

  int n_vertices() const { return static_cast<int>(shapes->V0.rows()); }
  int dim() const { return static_cast<int>(shapes->V0.cols()); }
  int n_frames() const { return static_cast<int>(ts.size()); }

  std::vector<FrameRange> blocks(int block_frames) const {
    std::vector<FrameRange> out;
    for (int first = 0; first < n_frames(); first += block_frames) {
      const int last = std::min(first + block_frames, n_frames());
      out.push_back(
          {first, {matrices.begin() + first, matrices.begin() + last}, {ts.begin() + first, ts.begin() + last}});
    }
    return out;
  }
};

Eigen::MatrixXd target_transform(int dim) {
  if (dim == 2) {
    const Eigen::Matrix2d rotation = Eigen::Rotation2Dd(0.7).toRotationMatrix();
    Eigen::Matrix2d shear;
    shear << 1.3, 0.4, 0.0, 0.8;
    return rotation * shear;
  }
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Eigen::Matrix3d shear;
  shear << 1.2, 0.3, -0.2, 0.0, 0.9, 0.25, 0.0, 0.0, 1.1;
  return rotation * shear;
}

/// Built once per size and kept: the runner calls a benchmark function several times while it sizes the
/// iteration count, and a 1M-vertex pair takes a while to draw.
const ShapePair& shape_pair(int n_vertices, int dim) {
  static std::map<std::pair<int, int>, std::unique_ptr<ShapePair>> cache;
  auto& slot = cache[{n_vertices, dim}];
  if (!slot) {
    slot = std::make_unique<ShapePair>();
    std::mt19937 random(12345);
    std::uniform_real_distribution<double> coordinate(-1.0, 1.0);
    std::normal_distribution<double> noise(0.0, 0.01);
    slot->V0 = Eigen::MatrixXd::NullaryExpr(n_vertices, dim, [&] { return coordinate(random); });
    const Eigen::RowVectorXd offset = Eigen::RowVectorXd::LinSpaced(dim, 0.5, -0.25);
    slot->V1 = (slot->V0 * target_transform(dim).transpose()).rowwise() + offset;
    slot->V1 += Eigen::MatrixXd::NullaryExpr(n_vertices, dim, [&] { return noise(random); });
  }
  return *slot;
}

const AffineProblem& problem(int n_vertices, int n_frames, int dim) {
  static std::map<std::tuple<int, int, int>, std::unique_ptr<AffineProblem>> cache;
  auto& slot = cache[{n_vertices, n_frames, dim}];
  if (!slot) {
    slot = std::make_unique<AffineProblem>();
    slot->shapes = &shape_pair(n_vertices, dim);
    slot->plan = morphcl::make_affine_plan(slot->shapes->V0, slot->shapes->V1);
    slot->ts = morphcl::frame_times(n_frames);
    for (const double t : slot->ts) slot->matrices.push_back(morphcl::affine_frame_matrix(slot->plan, t));
  }
  return *slot;
}

/// Arguments V, F, dim.
const AffineProblem& problem_of(const benchmark::State& state) {
  return problem(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), static_cast<int>(state.range(2)));
}

/// As bench_blend: rate counters divide by the benchmark's own time (the kernel event time under manual time);
/// the fractions divide by the seconds the caller summed, the same time, so that they print as plain numbers:
/// fraction_of_fill against the host's fill, fraction_of_device_fill against what the device writes when it only
/// writes (kernels/fill_values.cl), the ceiling of any kernel on it.
void set_counters(benchmark::State& state, const AffineProblem& p, std::size_t real_size, double timed_seconds) {
  const double values = static_cast<double>(p.n_vertices()) * p.dim();
  const double size = static_cast<double>(real_size);
  // What must come in at least once: the source as dim spread columns, the residual, and the frame matrices.
  const double read = (values * (p.dim() + 1) + static_cast<double>(p.n_frames()) * p.dim() * (p.dim() + 2)) * size;
  morphcl::bench::set_frame_counters(state, values * p.n_frames() * size, read, p.n_frames(), timed_seconds);
}

double compute_all(DeviceAffine& affine, const std::vector<FrameRange>& blocks) {
  double seconds = 0;
  for (const FrameRange& b : blocks) seconds += affine.compute(b.first, b.matrices, b.ts);
  return seconds;
}

void BM_affine_device(benchmark::State& state) {
  std::string why;
  const auto& device = bench_device(&why);
  if (!device) {
    state.SkipWithError(why.c_str());
    return;
  }
  const AffineProblem& p = problem_of(state);
  DeviceAffine affine(*device, morphcl::Precision::f32, p.shapes->V0, p.plan.E, p.n_frames());
  // A 1M-vertex block of 256 MiB holds fewer than 64 frames: the run is several launches.
  const std::vector<FrameRange> blocks = p.blocks(affine.block_frames());
  // PoCL generates the work-group function at the first launch of a local size: keep that out of the timing.
  compute_all(affine, blocks);
  double total = 0;
  for (auto _ : state) {
    const double seconds = compute_all(affine, blocks);
    state.SetIterationTime(seconds);
    total += seconds;
  }
  set_counters(state, p, sizeof(float), total);
  state.counters["blocks"] = benchmark::Counter(static_cast<double>(blocks.size()));
}

// The reference computes and stores double frames, twice the kernel's bytes for the same frames: compare
// frames_per_second. Its time includes allocating (and page-faulting) the result, as every caller pays.
void BM_affine_reference(benchmark::State& state) {
  const AffineProblem& p = problem_of(state);
  const Eigen::MatrixXd& V0 = p.shapes->V0;
  // The first call of a size pays once for what the allocator learns from it.
  benchmark::DoNotOptimize(morphcl::apply_affine_reference(V0, p.plan.E, p.matrices, p.ts).data());
  double total = 0;
  for (auto _ : state) {
    const auto start = Clock::now();
    auto frames = morphcl::apply_affine_reference(V0, p.plan.E, p.matrices, p.ts);
    benchmark::DoNotOptimize(frames.data());
    benchmark::ClobberMemory();
    total += std::chrono::duration<double>(Clock::now() - start).count();
  }
  set_counters(state, p, sizeof(double), total);
}

// Compare with the time of BM_affine_device at the same V: the plan is made once per morph, the frames each run.
void BM_affine_plan(benchmark::State& state) {
  const ShapePair& s = shape_pair(static_cast<int>(state.range(0)), 3);
  for (auto _ : state) {
    auto plan = morphcl::make_affine_plan(s.V0, s.V1);
    benchmark::DoNotOptimize(plan.A.data());
  }
}

constexpr morphcl::FitMethod kFitMethods[] = {morphcl::FitMethod::svd, morphcl::FitMethod::normal_equations};
constexpr const char* kFitNames[] = {"svd", "normal_equations"};

/// Arguments V, method (0 svd, 1 normal equations).
void BM_affine_fit(benchmark::State& state) {
  const ShapePair& s = shape_pair(static_cast<int>(state.range(0)), 3);
  const auto method = static_cast<std::size_t>(state.range(1));
  state.SetLabel(kFitNames[method]);
  for (auto _ : state) {
    auto fit = morphcl::fit_affine(s.V0, s.V1, kFitMethods[method]);
    benchmark::DoNotOptimize(fit.A.data());
  }
}

/// Argument method (0 polar_svd, 1 polar_higham), on the fitted 3x3 map of a real pair.
void BM_polar(benchmark::State& state) {
  const Eigen::MatrixXd A = morphcl::fit_affine(shape_pair(10'000, 3).V0, shape_pair(10'000, 3).V1).A;
  const bool higham = state.range(0) == 1;
  state.SetLabel(higham ? "polar_higham" : "polar_svd");
  for (auto _ : state) {
    auto polar = higham ? morphcl::polar_higham(A) : morphcl::polar_svd(A);
    benchmark::DoNotOptimize(polar.R.data());
  }
}

}  // namespace

BENCHMARK(BM_affine_device)
    ->Args({100'000, 64, 3})
    ->Args({1'000'000, 64, 3})
    ->Args({1'000'000, 64, 2})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond);
// One iteration at 1M vertices takes about a second: the minimum time's first trial already suffices.
BENCHMARK(BM_affine_reference)
    ->Args({100'000, 64, 3})
    ->Args({1'000'000, 64, 3})
    ->Args({1'000'000, 64, 2})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_affine_plan)->Arg(100'000)->Arg(1'000'000)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_affine_fit)
    ->ArgsProduct({{100'000, 1'000'000}, {0, 1}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_polar)->Arg(0)->Arg(1)->Unit(benchmark::kNanosecond);

int main(int argc, char** argv) { return morphcl::bench::bench_main(argc, argv); }
