// Intrinsic polygon frames: the whole public intrinsic() call on the device (launches and delivery of every block)
// against the double reference, and the host's one-off cost of the plan (with its self-intersection sweep).
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "bench_util.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/methods/affine_frames.hpp"
#include "morphcl/check.hpp"
#include "morphcl/methods/intrinsic.hpp"

namespace {

using morphcl::bench::bench_device;
using morphcl::bench::fill_bandwidth;
using Clock = std::chrono::steady_clock;

constexpr double kTwoPi = 6.28318530717958647692;

/// Two corresponding counter-clockwise polygons of n vertices.
struct PolygonPair {
  Eigen::MatrixXd P, Q;
};

/// A star-shaped polygon around the origin: vertex i at angle 2 pi (i + jitter) / n with jitter in +-0.3 and a
/// radius in [0.6, 1.4]. The angles strictly increase, so the polygon is simple and counter-clockwise.
Eigen::MatrixXd star_polygon(int n, std::mt19937& random) {
  std::uniform_real_distribution<double> jitter(-0.3, 0.3), radius(0.6, 1.4);
  Eigen::MatrixXd V(n, 2);
  for (int i = 0; i < n; ++i) {
    const double angle = kTwoPi * (i + jitter(random)) / n;
    const double r = radius(random);
    V(i, 0) = r * std::cos(angle);
    V(i, 1) = r * std::sin(angle);
  }
  return V;
}

/// The shapes of the benchmark: random stars, or a smooth curve and its stretched, turned copy; or that curve as an
/// open polyline (IntrinsicOptions::open: no closing edge, nothing to close).
enum Curve { kStar = 0, kRipple = 1, kOpen = 2 };

/// A smooth closed curve: an ellipse (semi-axes 1 and 0.6) whose radius ripples by 10% in 7 lobes, sampled at
/// n increasing parameters. Star-shaped about the origin, so simple and counter-clockwise.
Eigen::MatrixXd ripple_ellipse(int n) {
  Eigen::MatrixXd V(n, 2);
  for (int i = 0; i < n; ++i) {
    const double u = kTwoPi * i / n, r = 1 + 0.1 * std::cos(7 * u);
    V(i, 0) = r * std::cos(u);
    V(i, 1) = 0.6 * r * std::sin(u);
  }
  return V;
}

/// Built once per size and kept: the runner calls a benchmark function several times while it sizes the
/// iteration count. Stars: P and Q independent. Ripple: Q is P stretched by (1.3, 0.8) and turned by 2.5 rad.
const PolygonPair& polygon_pair(int n, int curve) {
  static std::map<std::pair<int, int>, std::unique_ptr<PolygonPair>> cache;
  auto& slot = cache[{n, curve}];
  if (!slot) {
    slot = std::make_unique<PolygonPair>();
    if (curve == kRipple || curve == kOpen) {
      slot->P = ripple_ellipse(n);
      Eigen::Matrix2d turn;
      turn << std::cos(2.5), -std::sin(2.5), std::sin(2.5), std::cos(2.5);
      slot->Q = slot->P * Eigen::Vector2d(1.3, 0.8).asDiagonal() * turn.transpose();
    } else {
      std::mt19937 random(12345);
      slot->P = star_polygon(n, random);
      slot->Q = star_polygon(n, random);
    }
  }
  return *slot;
}

const morphcl::IntrinsicPlan& plan_of(int n, int curve) {
  static std::map<std::pair<int, int>, std::unique_ptr<morphcl::IntrinsicPlan>> cache;
  auto& slot = cache[{n, curve}];
  if (!slot) {
    const PolygonPair& pair = polygon_pair(n, curve);
    morphcl::IntrinsicOptions options;
    options.open = curve == kOpen;
    slot = std::make_unique<morphcl::IntrinsicPlan>(morphcl::make_intrinsic_plan(pair.P, pair.Q, options));
  }
  return *slot;
}

/// Rate counters divide by the benchmark's (real) time; the fractions divide by the seconds the caller summed, the
/// same time, so that they print as plain numbers. Bytes are those actually written: the reference stores doubles,
/// twice the device's bytes for the same frames, so compare frames_per_second.
void set_counters(benchmark::State& state, int n, int n_frames, std::size_t real_size, double timed_seconds) {
  const double vertices = static_cast<double>(n) * n_frames;
  morphcl::bench::set_frame_counters(state, vertices * 2 * static_cast<double>(real_size), 0, n_frames, timed_seconds);
  state.counters["vertices_per_second"] = benchmark::Counter(vertices, benchmark::Counter::kIsIterationInvariantRate);
}

/// Arguments n, F, curve. Wall-clock time of the whole public call: the output buffer's allocation, the uploads, every
/// block's launch, and the map, delivery and unmap of each block to a sink that only touches it.
void BM_intrinsic_device(benchmark::State& state) {
  std::string why;
  const auto& device = bench_device(&why);
  if (!device) {
    state.SkipWithError(why.c_str());
    return;
  }
  const int n = static_cast<int>(state.range(0)), n_frames = static_cast<int>(state.range(1));
  const morphcl::IntrinsicPlan& plan = plan_of(n, static_cast<int>(state.range(2)));
  const std::vector<double> ts = morphcl::frame_times(n_frames);
  const morphcl::Backend backend{*device, morphcl::Precision::f32};
  int blocks = 0;
  const morphcl::FrameSink sink = [&blocks](const morphcl::FrameBlock& block) {
    benchmark::DoNotOptimize(block.f32[0]);
    ++blocks;
  };
  // The first call builds the program, and PoCL generates the work-group function at the first launch of a local
  // size: keep both out of the timing. It also measures the frames' error against the double reference, block by
  // block (max |device - reference| / max |reference| over every frame, as --check does).
  morphcl::Discrepancy error;
  morphcl::intrinsic(backend, plan, ts, [&](const morphcl::FrameBlock& block) {
    const std::vector<double> reference = morphcl::intrinsic_frames_reference(
        plan, std::vector<double>(ts.begin() + block.first_frame, ts.begin() + block.first_frame + block.n_frames));
    error.merge(morphcl::compare(block, reference.data()));
    sink(block);
  });
  const int blocks_per_call = blocks;
  double total = 0;
  for (auto _ : state) {
    const auto start = Clock::now();
    morphcl::intrinsic(backend, plan, ts, sink);
    total += std::chrono::duration<double>(Clock::now() - start).count();
  }
  set_counters(state, n, n_frames, sizeof(float), total);
  state.counters["blocks"] = benchmark::Counter(blocks_per_call);
  state.counters["max_rel_error"] = benchmark::Counter(error.finite ? error.relative() : HUGE_VAL);
}

/// Arguments n, F, curve. The time includes allocating (and page-faulting) the result, as every caller pays.
void BM_intrinsic_reference(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0)), n_frames = static_cast<int>(state.range(1));
  const morphcl::IntrinsicPlan& plan = plan_of(n, static_cast<int>(state.range(2)));
  const std::vector<double> ts = morphcl::frame_times(n_frames);
  double total = 0;
  for (auto _ : state) {
    const auto start = Clock::now();
    auto frames = morphcl::intrinsic_frames_reference(plan, ts);
    benchmark::DoNotOptimize(frames.data());
    benchmark::ClobberMemory();
    total += std::chrono::duration<double>(Clock::now() - start).count();
  }
  set_counters(state, n, n_frames, sizeof(double), total);
}

// Compare with BM_intrinsic_device at the same n: the plan is made once per morph, the frames each run.
void BM_intrinsic_plan(benchmark::State& state) {
  const PolygonPair& pair = polygon_pair(static_cast<int>(state.range(0)), kStar);
  for (auto _ : state) {
    auto plan = morphcl::make_intrinsic_plan(pair.P, pair.Q);
    benchmark::DoNotOptimize(plan.LP.data());
  }
}

}  // namespace

// Star polygons at every size; at 10^6 vertices also the smooth curve, whose frames' error is the one to watch; at
// 10^5 the smooth curve closed and open, side by side.
BENCHMARK(BM_intrinsic_device)
    ->Args({10, 10'000, kStar})
    ->Args({1'000, 1'000, kStar})
    ->Args({100'000, 1'000, kStar})
    ->Args({1'000'000, 100, kStar})
    ->Args({1'000'000, 100, kRipple})
    ->Args({100'000, 1'000, kRipple})
    ->Args({100'000, 1'000, kOpen})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_intrinsic_reference)
    ->Args({10, 10'000, kStar})
    ->Args({1'000, 1'000, kStar})
    ->Args({100'000, 1'000, kStar})
    ->Args({1'000'000, 100, kStar})
    ->Args({100'000, 1'000, kOpen})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_intrinsic_plan)->Arg(1'000)->Arg(100'000)->UseRealTime()->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) { return morphcl::bench::bench_main(argc, argv); }
