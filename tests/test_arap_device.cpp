// As-rigid-as-possible frames on the device (right-hand sides by kernels/arap.cl, batched PCG) against the
// factor-once reference.
#include "arap_test_shapes.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/methods/arap.hpp"
#include "morphcl/io/builtin_shapes.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

// A solve to a relative residual of 1e-5 (float) or 1e-10 (double) leaves positions within cond(K) times that,
// and float right-hand sides carry rounding of the sum of corner terms that cancel; measured errors are below a
// tenth of these on the shapes here.
double arap_frames_tolerance(Precision precision) { return precision == Precision::f64 ? 1e-9 : 5e-4; }

std::vector<double> collect(const Backend& backend, const ArapPlan& plan, const std::vector<double>& ts,
                            ArapSolveStats* stats = nullptr, ArapWarmStart warm_start = ArapWarmStart::neighbours,
                            Residency residency = Residency::automatic) {
  std::vector<double> out;
  int next = 0;
  arap(
      backend, plan, ts,
      [&](const FrameBlock& b) {
        CHECK(b.first_frame == next);
        next += b.n_frames;
        for (int f = 0; f < b.n_frames; ++f)
          for (int i = 0; i < b.n_vertices; ++i)
            for (int c = 0; c < b.dim; ++c) out.push_back(b.at(f, i, c));
      },
      stats, 0, warm_start, Preconditioner::amg, residency);
  CHECK(next == static_cast<int>(ts.size()));
  return out;
}

// Where the blocks of a run can stay on the test device: the host always, the device where it has fp64.
std::vector<Residency> residencies() {
  if (test_device().info().fp64) return {Residency::host, Residency::device};
  return {Residency::host};
}


}  // namespace

TEST_CASE("arap: device frames match the reference on random triangulations, 2-D and 3-D", "[kernel][arap]") {
  const unsigned seed = test_seed(201);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  std::vector<std::pair<Shape, Shape>> cases;
  {
    Shape one;
    one.V.resize(3, 3);
    one.V << 0, 0, 0, 1, 0.2, 0, 0.3, 1, 0;
    one.F.resize(1, 3);
    one.F << 0, 1, 2;
    cases.push_back({one, smoothly_deformed(rng, one)});
  }
  cases.push_back({arap_fan(), smoothly_deformed(rng, arap_fan())});  // 7 vertices
  {
    const Shape g = jittered_grid(rng, 2, 30);  // 93 vertices
    cases.push_back({g, smoothly_deformed(rng, g)});
  }
  {
    const Shape g = jittered_grid(rng, 60, 40);  // 2501 vertices
    cases.push_back({g, smoothly_deformed(rng, g)});
  }
  const Shape sphere = icosphere(2);
  cases.push_back({sphere, bumpy_copy(sphere, 2.8)});
  cases.push_back({bending_strip(0, 40, 4), bending_strip(150 * kPi / 180, 40, 4)});
  {
    // Two components, each placed by its own centroid (and, below, one by an anchor vertex).
    const Shape two = two_grids(rng);
    cases.push_back({two, smoothly_deformed(rng, two)});
  }
  const Device& device = test_device();
  for (const Precision precision : {Precision::f32, Precision::f64}) {
    if (precision == Precision::f64 && !device.info().fp64) continue;
    const Backend backend{device, precision};
    for (const auto& [a, b] : cases) {
      for (const bool anchored : {false, true}) {
        ArapOptions options;
        if (anchored) {
          options.anchor = Anchor::vertex;
          options.anchor_vertex = a.n_vertices() - 1;
        }
        const ArapPlan plan = make_arap_plan(a, b, options);
        for (int n_frames : {1, 3, 17}) {
          const auto ts = mid_frame_times(n_frames);
          INFO(a.source << " (" << a.n_vertices() << " vertices), " << n_frames << " frames, "
                        << (anchored ? "the last vertex anchored" : "centroids"));
          ArapSolveStats stats;
          const auto frames = collect(backend, plan, ts, &stats);
          const auto reference = arap_frames_reference(plan, ts);
          const double difference = max_relative_difference(frames, reference);
          INFO(a.source << " (" << a.n_vertices() << " vertices, dim " << plan.dim << "), " << n_frames << " frames, "
                        << (precision == Precision::f64 ? "double" : "float") << ": " << stats.iterations
                        << " iterations, difference " << difference);
          CHECK(difference <= arap_frames_tolerance(precision));
          CHECK(stats.worst_residual <= (precision == Precision::f64 ? 1e-10 : 1e-5) * 1.0001);
          CHECK(stats.columns == n_frames * plan.dim);
        }
      }
    }
  }
}

TEST_CASE("arap: every warm start gives the reference's frames, in float and double, either solver layout and either "
          "residency",
          "[kernel][arap]") {
  const unsigned seed = test_seed(203);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  std::vector<std::pair<Shape, Shape>> cases;
  {
    // Vertices numbered at random, so that the renumbering has work to do.
    Shape g = jittered_grid(rng, 31, 17);
    std::vector<int> to(static_cast<std::size_t>(g.n_vertices()));
    for (int i = 0; i < g.n_vertices(); ++i) to[static_cast<std::size_t>(i)] = i;
    std::shuffle(to.begin(), to.end(), rng);
    Shape s = g;
    for (int i = 0; i < g.n_vertices(); ++i) s.V.row(to[static_cast<std::size_t>(i)]) = g.V.row(i);
    for (int f = 0; f < g.F.rows(); ++f)
      for (int c = 0; c < 3; ++c) s.F(f, c) = to[static_cast<std::size_t>(g.F(f, c))];
    cases.push_back({s, smoothly_deformed(rng, s)});
  }
  const Shape sphere = icosphere(2);
  cases.push_back({sphere, bumpy_copy(sphere, 2.8)});
  const Device& device = test_device();
  for (const Precision precision : {Precision::f32, Precision::f64}) {
    if (precision == Precision::f64 && !device.info().fp64) continue;
    const Backend backend{device, precision};
    for (const auto& [a, b] : cases) {
      const ArapPlan plan = make_arap_plan(a, b);
      for (int n_frames : {1, 3, 17}) {
        const auto ts = mid_frame_times(n_frames);
        const auto reference = arap_frames_reference(plan, ts);
        // The solver's blocks in either layout: the CPU devices' rows and the GPUs' entries.
        for (const char* layout : {"rows", "entries"})
        for (const ArapWarmStart warm :
             {ArapWarmStart::linear, ArapWarmStart::neighbours, ArapWarmStart::projection})
        for (const Residency residency : residencies()) {
          const ScopedEnv env("MORPHCL_PCG_LAYOUT", layout);
          ArapSolveStats stats;
          const auto frames = collect(backend, plan, ts, &stats, warm, residency);
          const double difference = max_relative_difference(frames, reference);
          INFO(a.source << " (" << a.n_vertices() << " vertices, dim " << plan.dim << "), " << n_frames
                        << " frames, " << (precision == Precision::f64 ? "double" : "float") << ", "
                        << (warm == ArapWarmStart::linear       ? "linear"
                            : warm == ArapWarmStart::neighbours ? "neighbours"
                                                                : "projection")
                        << ", blocks on the " << (residency == Residency::device ? "device" : "host") << ", layout "
                        << layout
                        << ": " << stats.iterations
                        << " iterations (" << stats.second_pass_iterations << " in the second pass), difference "
                        << difference);
          CHECK(difference <= arap_frames_tolerance(precision));
          CHECK(stats.worst_residual <= (precision == Precision::f64 ? 1e-10 : 1e-5) * 1.0001);
          CHECK(stats.columns == n_frames * plan.dim);
          // The linear start has no second pass; the neighbours scheme has one with a frame between two others
          // (projection's later passes may need no iteration at all: the projection alone meets the tolerance).
          if (warm != ArapWarmStart::projection)
            CHECK((stats.second_pass_iterations > 0) == (warm == ArapWarmStart::neighbours && n_frames >= 3));
          CHECK(stats.second_pass_iterations <= stats.iterations);
          CHECK(stats.resident == (residency == Residency::device));
        }
      }
    }
  }
}

TEST_CASE("arap: a run whose later frames go in several passes, on a mesh large enough, gives the reference's frames",
          "[kernel][arap]") {
  // 12 100 vertices in the plane: a pass of double blocks of at most 8 MiB holds 43 frames, so once the projection
  // needs few iterations the 61-frame run's remaining frames go in more than one pass, each handed over in order.
  const unsigned seed = test_seed(204);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape a = jittered_grid(rng, 110, 110);
  const ArapPlan plan = make_arap_plan(a, smoothly_deformed(rng, a));
  const auto ts = mid_frame_times(61);
  const auto reference = arap_frames_reference(plan, ts);
  for (const Residency residency : residencies()) {
    ArapSolveStats stats;
    const auto frames = collect(Backend{test_device(), Precision::f32}, plan, ts, &stats, ArapWarmStart::projection,
                                residency);
    const double difference = max_relative_difference(frames, reference);
    INFO(stats.passes << " passes, the widest " << stats.widest_pass << " frames, " << stats.iterations
                      << " iterations, difference " << difference << ", blocks on the "
                      << (stats.resident ? "device" : "host"));
    CHECK(difference <= arap_frames_tolerance(Precision::f32));
    CHECK(stats.worst_residual <= 1e-5 * 1.0001);
    CHECK(stats.columns == 61 * plan.dim);
    CHECK(stats.widest_pass <= 43);
    CHECK(stats.passes >= 5);
    CHECK(stats.resident == (residency == Residency::device));
  }
}

TEST_CASE("arap: device frames keep a rigid turn of 270 degrees rigid and land on the target", "[kernel][arap]") {
  const unsigned seed = test_seed(202);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape a = jittered_grid(rng, 8, 5);
  const Shape b = rotated_about_z(a, 270 * kPi / 180, Eigen::Vector3d(1, 2, 0));
  ArapOptions options;
  options.turns = 1;
  options.anchor = Anchor::vertex;
  options.anchor_vertex = 4;
  const ArapPlan plan = make_arap_plan(a, b, options);
  const Backend backend{test_device(), test_device().info().fp64 ? Precision::f64 : Precision::f32};
  const auto ts = mid_frame_times(17);
  const auto frames = collect(backend, plan, ts);
  CHECK(worst_edge_change(a, frames) <= 1e-5);
  const Eigen::MatrixXd last = frame_matrix(frames, ts.size() - 1, a.n_vertices(), 3);
  CHECK((last - b.V).cwiseAbs().maxCoeff() <= 1e-6);
  // Half way the shape has turned by 135 degrees, not -45.
  const Eigen::MatrixXd half = frame_matrix(frames, 8, a.n_vertices(), 3);
  const int i = a.F(0, 0), j = a.F(0, 1);
  const double h0 = std::atan2(a.V(j, 1) - a.V(i, 1), a.V(j, 0) - a.V(i, 0));
  const double h = std::atan2(half(j, 1) - half(i, 1), half(j, 0) - half(i, 0));
  CHECK(std::abs(std::remainder(h - h0 - 135 * kPi / 180, 2 * kPi)) <= 1e-5);
}

TEST_CASE("arap: a column that cannot converge names its frame", "[kernel][arap]") {
  const Shape a = icosphere(1), b = bumpy_copy(a, 1.0);
  const ArapPlan plan = make_arap_plan(a, b);
  const Backend backend{test_device(), Precision::f32};
  // No float solve reaches a relative residual of 1e-30: every column stagnates or breaks down, and whichever
  // is found first is named by its frame and time. (Jacobi: on a mesh this small the AMG hierarchy is one exact
  // level, whose one iteration can leave the float recurrence's residual at exactly 0.)
  require_error(
      [&] {
        arap(
            backend, plan, {0.25, 0.5}, [](const FrameBlock&) {}, nullptr, 1e-30, ArapWarmStart::neighbours,
            Preconditioner::jacobi);
      },
      Exit::software, {"ARAP solve of frame ", "(t = 0.", "coordinate", "stopped"});
  require_error([&] { arap(backend, plan, {}, [](const FrameBlock&) {}); }, Exit::usage, {"no frames"});
}

TEST_CASE("arap: float converges where the reference does, a tiny triangle included", "[kernel][arap]") {
  // A sphere whose vertex 0 is moved next to a neighbour in both shapes: two triangles of area ~1e-7 of the
  // others, cotangent weights ~1e7 in K. Float alone cannot resolve the stiff rows; the solve must still reach the
  // reference (equilibrated float corrections, then corrections in double where float stops gaining).
  Shape a = icosphere(4), b = bumpy_copy(a, 0.3);
  const int i = a.F(0, 0), j = a.F(0, 1);
  for (Shape* s : {&a, &b}) s->V.row(i) = s->V.row(j) + 3e-7 * (s->V.row(i) - s->V.row(j));
  const ArapPlan plan = make_arap_plan(a, b);
  for (const int n_frames : {3, 17}) {
    const auto ts = mid_frame_times(n_frames);
    const auto reference = arap_frames_reference(plan, ts);
    for (const Residency residency : residencies()) {
      ArapSolveStats stats;
      const auto frames =
          collect(Backend{test_device(), Precision::f32}, plan, ts, &stats, ArapWarmStart::projection, residency);
      const double difference = max_relative_difference(frames, reference);
      INFO(n_frames << " frames, blocks on the " << (stats.resident ? "device" : "host") << ": " << stats.iterations
                    << " iterations, " << stats.refinements << " refinements, " << stats.promoted
                    << " promoted to double, difference " << difference << ", " << stats.solver);
      CHECK(difference <= arap_frames_tolerance(Precision::f32));
      CHECK(stats.worst_residual <= 1e-5 * 1.0001);
    }
  }
}

TEST_CASE("arap: the right-hand-side kernels give the reference's frames at every vector width", "[kernel][arap]") {
  // The kernels take a row's frames a vector of reals at a time (4 to 16 floats, 2 to 8 doubles), the last
  // vector of a pass only partly used: 1, 3, 17 and 33 frames end it at every lane count, in 2-D, 3-D and on a
  // tetrahedral mesh (four corners a cell).
  const unsigned seed = test_seed(205);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  std::vector<std::pair<Shape, Shape>> cases;
  {
    const Shape g = jittered_grid(rng, 2, 30);  // 93 vertices
    cases.push_back({g, smoothly_deformed(rng, g)});
  }
  const Shape sphere = icosphere(2);
  cases.push_back({sphere, bumpy_copy(sphere, 2.8)});
  cases.push_back({twisting_bar(0, 6, 2, 2), twisting_bar(2.0, 6, 2, 2)});
  at_every_vector_width([&](const Device& device, Precision precision) {
    for (const auto& [a, b] : cases) {
      const ArapPlan plan = make_arap_plan(a, b);
      for (const int n_frames : {1, 3, 17, 33}) {
        const auto ts = mid_frame_times(n_frames);
        ArapSolveStats stats;
        const auto frames = collect(Backend{device, precision}, plan, ts, &stats, ArapWarmStart::projection);
        const double difference = max_relative_difference(frames, arap_frames_reference(plan, ts));
        INFO(device.info().vector_bytes << "-byte vectors, " << (precision == Precision::f64 ? "double" : "float")
                                        << ", " << a.source << " (" << a.n_vertices() << " vertices, dim " << plan.dim
                                        << "), " << n_frames << " frames: difference " << difference);
        CHECK(difference <= arap_frames_tolerance(precision));
        CHECK(stats.columns == n_frames * plan.dim);
      }
    }
  });
}
