// Tetrahedral meshes on the device: as-rigid-as-possible frames (kernels/arap.cl with four corners per element, the
// batched PCG on the volumetric stiffness), differential frames on the edge graph and linear blends, each against
// its Eigen reference.
#include "arap_test_shapes.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/methods/arap.hpp"
#include "morphcl/methods/blend.hpp"
#include "morphcl/methods/differential.hpp"
#include "morphcl/tet.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

// As for triangles (test_arap_device.cpp): a solve to 1e-5 (float) or 1e-10 (double) leaves positions within
// cond(K) times that; the bars here have cond(K) in the hundreds.
double tet_frames_tolerance(Precision precision) { return precision == Precision::f64 ? 1e-9 : 5e-4; }


std::vector<double> collect(const std::function<void(const FrameSink&)>& run, int n_frames) {
  std::vector<double> out;
  int next = 0;
  run([&](const FrameBlock& b) {
    CHECK(b.first_frame == next);
    next += b.n_frames;
    for (int f = 0; f < b.n_frames; ++f)
      for (int i = 0; i < b.n_vertices; ++i)
        for (int c = 0; c < b.dim; ++c) out.push_back(b.at(f, i, c));
  });
  CHECK(next == n_frames);
  return out;
}

// Random tetrahedral meshes of a few sizes: one tetrahedron (4 vertices), a cube of 6 (8 vertices), a jittered
// bar of 1 323 vertices, each with a smoothly deformed target, and a 186-vertex bar twisted by 2.5 radians.
std::vector<std::pair<Shape, Shape>> tet_cases(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-0.04, 0.04);
  std::vector<std::pair<Shape, Shape>> cases;
  Shape one;
  one.V.resize(4, 3);
  one.V << 0, 0, 0, 1, 0.1, 0, 0.2, 1, 0.1, 0.1, 0.2, 1;
  one.T.resize(1, 4);
  one.T << 0, 1, 2, 3;
  one.source = "one tetrahedron";
  cases.push_back({one, smoothly_deformed(rng, one)});
  for (const auto& [nx, ny, nz] : std::vector<std::array<int, 3>>{{1, 1, 1}, {20, 6, 8}}) {
    Shape a = twisting_bar(0, nx, ny, nz);
    for (Eigen::Index k = 0; k < a.V.size(); ++k) a.V.data()[k] += u(rng) / std::max(ny, nz);
    cases.push_back({a, smoothly_deformed(rng, a)});
  }
  cases.push_back({twisting_bar(0, 30, 2, 1), twisting_bar(2.5, 30, 2, 1)});
  return cases;
}

}  // namespace

TEST_CASE("tet arap: device frames match the reference on random tetrahedral meshes", "[kernel][arap][tet]") {
  const unsigned seed = test_seed(411);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const auto cases = tet_cases(rng);
  const Device& device = test_device();
  for (const Precision precision : {Precision::f32, Precision::f64}) {
    if (precision == Precision::f64 && !device.info().fp64) continue;
    const Backend backend{device, precision};
    for (const auto& [a, b] : cases) {
      const ArapPlan plan = make_arap_plan(a, b);
      REQUIRE(plan.volume());
      for (int n_frames : {1, 3, 17}) {
        const auto ts = mid_frame_times(n_frames);
        ArapSolveStats stats;
        const auto frames = collect(
            [&](const FrameSink& sink) { arap(backend, plan, ts, sink, &stats); }, n_frames);
        const auto reference = arap_frames_reference(plan, ts);
        const double difference = max_relative_difference(frames, reference);
        INFO(a.source << " (" << a.n_vertices() << " vertices, " << a.n_tets() << " tetrahedra), " << n_frames
                      << " frames, " << (precision == Precision::f64 ? "double" : "float") << ": " << stats.iterations
                      << " iterations, difference " << difference << " (tolerance "
                      << tet_frames_tolerance(precision) << ")");
        CHECK(difference <= tet_frames_tolerance(precision));
        CHECK(stats.worst_residual <= (precision == Precision::f64 ? 1e-10 : 1e-5) * 1.0001);
        CHECK(stats.columns == n_frames * 3);
      }
    }
  }
}

TEST_CASE("tet differential and linear: device frames match the reference on the edge graph", "[kernel][tet]") {
  const unsigned seed = test_seed(412);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const auto cases = tet_cases(rng);
  const Device& device = test_device();
  const Precision precision = device.info().fp64 ? Precision::f64 : Precision::f32;
  const double solve_tolerance = precision == Precision::f64 ? 1e-10 : 1e-5;
  const Backend backend{device, precision};
  for (const auto& [a, b] : cases) {
    for (int n_frames : {1, 3, 17}) {
      // A wave along x: every vertex starts its transition at its own time.
      Eigen::VectorXd onset(a.n_vertices());
      const double lo = a.V.col(0).minCoeff(), span = std::max(1e-9, a.V.col(0).maxCoeff() - lo);
      for (int i = 0; i < a.n_vertices(); ++i) onset(i) = 0.6 * (a.V(i, 0) - lo) / span;
      const Eigen::MatrixXd state = onset_state(onset, 0.4, n_frames);
      const DifferentialPlan plan = make_differential_plan(a, b, state);
      DifferentialSolveStats stats;
      const auto frames = differential_frames_device(device, precision, plan, state, solve_tolerance, &stats);
      const auto reference = differential_frames_reference(plan, state);
      const double difference = max_relative_difference(frames, reference);
      INFO(a.source << ", " << n_frames << " frames: " << stats.iterations << " iterations, difference "
                    << difference);
      CHECK(difference <= (precision == Precision::f64 ? 1e-6 : 1e-3));

      BlendProblem problem;
      problem.shapes = {a.V, b.V};
      problem.weights = two_shape_weights(n_frames);
      const auto blended = collect([&](const FrameSink& sink) { blend(backend, problem, sink); }, n_frames);
      std::vector<double> expected;
      for (int f = 0; f < n_frames; ++f) {
        const double t = n_frames > 1 ? static_cast<double>(f) / (n_frames - 1) : 0.0;
        for (int i = 0; i < a.n_vertices(); ++i)
          for (int c = 0; c < 3; ++c) expected.push_back((1 - t) * a.V(i, c) + t * b.V(i, c));
      }
      CHECK(max_relative_difference(blended, expected) <= (precision == Precision::f64 ? 1e-12 : 1e-6));
    }
  }
}
