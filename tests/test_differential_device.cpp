// Differential frames solved on the device by the batched PCG, against the LDLT reference.
#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/methods/differential.hpp"
#include "test_spd.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

TEST_CASE("differential: device PCG frames match the LDLT reference for masks and waves", "[kernel][differential]") {
  const Precision precision = test_device().info().fp64 ? Precision::f64 : Precision::f32;
  // A residual of 1e-10 leaves positions within cond(K) times that; 1e-6 has ample room on these meshes.
  const double tolerance = precision == Precision::f64 ? 1e-6 : 1e-3;
  for (int subdivisions : {1, 3}) {
    const Shape a = icosphere(subdivisions), b = bumpy_copy(a, 0.5);
    Eigen::VectorXd mask(a.n_vertices()), onset(a.n_vertices());
    for (int i = 0; i < a.n_vertices(); ++i) {
      mask(i) = a.V(i, 2) > 0.2 ? 1.0 : 0.0;
      onset(i) = 0.5 * (a.V(i, 0) + 1) * 0.7;
    }
    for (int n_frames : {1, 3, 17}) {
      for (const Eigen::MatrixXd& state : {mask_state(mask, n_frames), onset_state(onset, 0.3, n_frames)}) {
        const DifferentialPlan plan = make_differential_plan(a, b, state);
        DifferentialSolveStats stats;
        const auto device =
            differential_frames_device(test_device(), precision, plan, state, precision == Precision::f64 ? 1e-10 : 1e-5,
                                       &stats);
        const auto reference = differential_frames_reference(plan, state);
        const double difference = max_relative_difference(device, reference);
        INFO("subdivisions " << subdivisions << ", F " << n_frames << ", free " << plan.n_free() << ", iterations "
                             << stats.iterations << ", difference " << difference);
        CHECK(difference <= tolerance);
        CHECK(stats.worst_residual <= (precision == Precision::f64 ? 1e-10 : 1e-5) * 1.0001);
      }
    }
  }
}

TEST_CASE("differential: a uniform state on the device reproduces the linear blend", "[kernel][differential]") {
  const Shape a = icosphere(3), b = bumpy_copy(a, 0.8);
  const int n_frames = 3;
  Eigen::MatrixXd state(n_frames, a.n_vertices());
  for (int f = 0; f < n_frames; ++f) state.row(f).setConstant(static_cast<double>(f) / (n_frames - 1));
  const DifferentialPlan plan = make_differential_plan(a, b, state);
  const Precision precision = test_device().info().fp64 ? Precision::f64 : Precision::f32;
  const auto frames = differential_frames_device(test_device(), precision, plan, state, 1e-10);
  double worst = 0;
  for (int f = 0; f < n_frames; ++f) {
    const double t = state(f, 0);
    for (int i = 0; i < a.n_vertices(); ++i)
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(frames[(static_cast<std::size_t>(f) * a.n_vertices() + i) * 3 + c] -
                                         ((1 - t) * a.V(i, c) + t * b.V(i, c))));
  }
  INFO("worst " << worst);
  CHECK(worst <= (precision == Precision::f64 ? 1e-8 : 1e-3));
}

TEST_CASE("differential: a separable mask on the device (one solve, then the blend kernel) matches the per-frame "
          "reference",
          "[kernel][differential][separable]") {
  const unsigned seed = test_seed(52);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0, 1);
  const Backend backend{test_device(), Precision::f32};
  for (int subdivisions : {1, 3}) {
    const Shape a = icosphere(subdivisions), b = bumpy_copy(a, 0.5);
    Eigen::VectorXd mask(a.n_vertices());
    for (int i = 0; i < a.n_vertices(); ++i) mask(i) = a.V(i, 2) > 0.2 ? unit(rng) : 0.0;
    for (int n_frames : {1, 3, 17}) {
      const Eigen::MatrixXd state = mask_state(mask, n_frames);
      const DifferentialPlan plan = make_differential_plan(a, b, state);
      const SeparableState separable = *separable_form(state);
      DifferentialSolveStats stats;
      const auto basis = separable_basis(backend, plan, separable, 1e-5, &stats);
      std::vector<double> device;
      blend(backend, separable_blend_problem(plan, separable, basis), [&](const FrameBlock& block) {
        for (std::size_t k = 0; k < block.values_per_frame() * block.n_frames; ++k) device.push_back(block.f32[k]);
      });
      const double difference = max_relative_difference(device, differential_frames_reference(plan, state));
      INFO("subdivisions " << subdivisions << ", F " << n_frames << ", basis iterations " << stats.iterations
                           << ", difference " << difference);
      // The basis is solved in double where the device has it; the frames are float blends of it.
      CHECK(difference <= (test_device().info().fp64 ? 1e-6 : 1e-3));
    }
  }
}

TEST_CASE("differential: every warm start in either solver layout converges to the reference, and neighbours' second "
          "pass starts closer",
          "[kernel][differential]") {
  const Shape a = icosphere(3), b = bumpy_copy(a, 0.5);
  Eigen::VectorXd onset(a.n_vertices());
  for (int i = 0; i < a.n_vertices(); ++i) onset(i) = 0.5 * (a.V(i, 0) + 1) * 0.7;
  // 61 frames: every order has a level wider than a pass (16 frames), cut into several.
  for (int n_frames : {1, 3, 17, 61}) {
    const Eigen::MatrixXd state = onset_state(onset, 0.3, n_frames);
    DifferentialOptions options;
    for (int i = 0; i < a.n_vertices(); i += 50) options.anchors.push_back(i);
    const DifferentialPlan plan = make_differential_plan(a, b, state, options);
    const auto reference = differential_frames_reference(plan, state);
    // The solver's blocks in either layout: the CPU devices' rows and the GPUs' entries, both on the test device.
    for (const char* layout : {"rows", "entries"})
    for (const WarmStart warm : {WarmStart::zero, WarmStart::linear, WarmStart::neighbours, WarmStart::bisection,
                                 WarmStart::projection}) {
      const ScopedEnv env("MORPHCL_PCG_LAYOUT", layout);
      DifferentialSolveStats stats;
      const auto frames = differential_frames_device(test_device(), Precision::f32, plan, state, 1e-5, &stats, warm);
      const double difference = max_relative_difference(frames, reference);
      INFO("F " << n_frames << ", layout " << layout << ", warm start " << static_cast<int>(warm) << ", iterations "
                << stats.iterations
                << " then " << stats.second_pass_iterations << ", difference " << difference);
      CHECK(difference <= 1e-3);
      CHECK(stats.worst_residual <= 1e-5 * 1.0001);
      CHECK(stats.columns == 3 * n_frames);
      CHECK(stats.widest_pass <= 16);
      if (n_frames == 61) CHECK(stats.passes >= 4);
      if (warm == WarmStart::neighbours || warm == WarmStart::bisection)
        if (n_frames >= 17) CHECK(stats.second_pass_iterations < stats.iterations);
      // Projection keeps a basis of the frames solved before the last pass: at least one vector per such frame
      // (its coordinates may be dependent), at most the cap.
      if (warm == WarmStart::projection && n_frames >= 3) {
        CHECK(stats.basis >= 1);
        CHECK(stats.basis <= kProjectionVectors);
      }
      CHECK(stats.solver.rfind("AMG: ", 0) == 0);
      // Without projection the passes' right-hand sides and starts are made on the device, and timed there.
      if (warm == WarmStart::projection)
        CHECK(stats.rhs_seconds == 0);
      else
        CHECK(stats.rhs_seconds > 0);
    }
  }
}

namespace {

// Column j (frame j / 3, coordinate j % 3) of `frames` on the plan's free vertices: the unknowns of K x = b.
Eigen::VectorXd free_values(const DifferentialPlan& plan, const std::vector<double>& frames, int j) {
  Eigen::VectorXd x(plan.n_free());
  for (int k = 0; k < plan.n_free(); ++k)
    x(k) = frames[(static_cast<std::size_t>(j / 3) * plan.n_vertices + plan.free[static_cast<std::size_t>(k)]) * 3 +
                  static_cast<std::size_t>(j % 3)];
  return x;
}

// The largest true relative residual ||b - K x|| / ||b|| of the frames' columns, in double, and the largest
// distance of a column from the reference's as a fraction of the reference column's norm.
std::pair<double, double> true_residual_and_error(const DifferentialPlan& plan, const Eigen::MatrixXd& state,
                                                  const std::vector<double>& frames,
                                                  const std::vector<double>& reference) {
  double residual = 0, error = 0;
  for (int f = 0; f < static_cast<int>(state.rows()); ++f) {
    const Eigen::MatrixXd B = differential_rhs(plan, state, f);
    for (int c = 0; c < 3; ++c) {
      const Eigen::VectorXd x = free_values(plan, frames, 3 * f + c), x_ref = free_values(plan, reference, 3 * f + c);
      if (B.col(c).norm() > 0) residual = std::max(residual, (B.col(c) - plan.K * x).norm() / B.col(c).norm());
      if (x_ref.norm() > 0) error = std::max(error, (x - x_ref).norm() / x_ref.norm());
    }
  }
  return {residual, error};
}

}  // namespace

TEST_CASE("differential: streamed blocks of any size give the same frames as one block", "[kernel][differential]") {
  const Shape a = icosphere(2), b = bumpy_copy(a, 0.5);
  Eigen::VectorXd onset(a.n_vertices());
  for (int i = 0; i < a.n_vertices(); ++i) onset(i) = 0.5 * (a.V(i, 0) + 1) * 0.7;
  const int n_frames = 17;
  const double solver_tolerance = 1e-5;
  const Eigen::MatrixXd state = onset_state(onset, 0.3, n_frames);
  const DifferentialPlan plan = make_differential_plan(a, b, state);
  CHECK(differential_block_frames(test_device(), Precision::f32, plan) >= 1);
  const auto solve = [&](int block) {
    std::vector<double> frames;
    int next = 0;
    differential_frames_device(
        test_device(), Precision::f32, plan, state, solver_tolerance,
        [&](const FrameBlock& blk) {
          CHECK(blk.first_frame == next);
          CHECK(blk.n_frames <= block);
          next += blk.n_frames;
          frames.insert(frames.end(), blk.f64, blk.f64 + blk.values_per_frame() * blk.n_frames);
        },
        nullptr, WarmStart::neighbours, block);
    CHECK(next == n_frames);
    return frames;
  };
  // Blocks change which frames are solved together and so each frame's warm start and iteration count: the runs
  // agree to the solver's tolerance, not bit for bit. Each frame's true residual is at most rho ||b|| (rho the
  // tolerance with kTrueResidualMargin), so two runs differ by at most 2 rho ||b|| / lambda_min(K) per column.
  const double rho = kTrueResidualMargin * solver_tolerance;
  const double lambda_min = smallest_eigenvalue(plan.K);
  REQUIRE(lambda_min > 0);
  const std::vector<double> one_block = solve(n_frames);
  for (int block : {1, 3, 5, 17, 100}) {
    INFO("block " << block << ", lambda_min " << lambda_min);
    const std::vector<double> frames = block == n_frames ? one_block : solve(block);
    REQUIRE(frames.size() == one_block.size());
    double worst = 0;  // the largest difference as a fraction of its bound
    for (int f = 0; f < n_frames; ++f) {
      const Eigen::MatrixXd B = differential_rhs(plan, state, f);
      for (int c = 0; c < 3; ++c) {
        INFO("frame " << f << ", coordinate " << c);
        const Eigen::VectorXd x = free_values(plan, frames, 3 * f + c), x1 = free_values(plan, one_block, 3 * f + c);
        const double b_norm = B.col(c).norm();
        CHECK((B.col(c) - plan.K * x).norm() <= rho * b_norm);
        CHECK((B.col(c) - plan.K * x1).norm() <= rho * b_norm);
        const double bound = solution_difference_bound(rho * b_norm, rho * b_norm, lambda_min);
        CHECK((x - x1).norm() <= bound);
        worst = std::max(worst, (x - x1).norm() / bound);
      }
    }
    // Anchors are set on their paths, not solved: the same in every run.
    for (int f = 0; f < n_frames; ++f)
      for (const int v : plan.anchors)
        for (int c = 0; c < 3; ++c) {
          const std::size_t k = (static_cast<std::size_t>(f) * plan.n_vertices + v) * 3 + c;
          CHECK(frames[k] == one_block[k]);
        }
    INFO("worst difference / bound " << worst);
    CHECK(worst <= 1);
  }
}

TEST_CASE("differential: the least-squares form on the device matches its reference", "[kernel][differential]") {
  const Shape a = icosphere(2), b = bumpy_copy(a, 0.5);
  Eigen::VectorXd onset(a.n_vertices());
  for (int i = 0; i < a.n_vertices(); ++i) onset(i) = 0.5 * (a.V(i, 0) + 1) * 0.7;
  // 61 frames: every order has a level wider than a pass (16 frames), cut into several.
  for (int n_frames : {1, 3, 17, 61}) {
    const Eigen::MatrixXd state = onset_state(onset, 0.3, n_frames);
    DifferentialOptions options;
    options.solve = Solve::least_squares;
    const DifferentialPlan plan = make_differential_plan(a, b, state, options);
    const Precision precision = test_device().info().fp64 ? Precision::f64 : Precision::f32;
    DifferentialSolveStats stats;
    const auto frames = differential_frames_device(test_device(), precision, plan, state,
                                                   precision == Precision::f64 ? 1e-10 : 1e-5, &stats);
    const double difference = max_relative_difference(frames, differential_frames_reference(plan, state));
    INFO("F " << n_frames << ", iterations " << stats.iterations << ", difference " << difference);
    // L^T L squares the condition number: float positions carry more of the residual than the Dirichlet form's.
    CHECK(difference <= (precision == Precision::f64 ? 1e-5 : 1e-2));
  }
}

TEST_CASE("differential: the library method picks the separable, device or reference path and each matches the "
          "reference", "[kernel][differential]") {
  const Shape a = icosphere(3), b = bumpy_copy(a, 0.5);
  Eigen::VectorXd mask(a.n_vertices()), onset(a.n_vertices());
  for (int i = 0; i < a.n_vertices(); ++i) {
    mask(i) = a.V(i, 2) > 0.3 ? 1.0 : 0.0;
    onset(i) = 0.5 * (a.V(i, 0) + 1) * 0.7;
  }
  for (const int n_frames : {1, 3, 17}) {
    for (const bool wave : {false, true}) {
      const Eigen::MatrixXd state = wave ? onset_state(onset, 0.3, n_frames) : mask_state(mask, n_frames);
      const DifferentialPlan plan = make_differential_plan(a, b, state);
      const auto reference = differential_frames_reference(plan, state);
      const auto collect = [&](const Backend& backend, DifferentialRun& run, bool per_frame) {
        std::vector<double> frames;
        DifferentialSolveOptions options;
        options.tolerance = 1e-5;
        differential(
            backend, plan, state, options,
            [&](const FrameBlock& block) {
              CHECK(block.first_frame == static_cast<int>(frames.size() / block.values_per_frame()));
              // The blend kernel's frames come in the device precision, the solves' in double.
              for (int f = 0; f < block.n_frames; ++f)
                for (int i = 0; i < block.n_vertices; ++i)
                  for (int c = 0; c < block.dim; ++c) frames.push_back(block.at(f, i, c));
            },
            &run, std::nullopt, per_frame);
        return frames;
      };
      INFO(n_frames << " frames, " << (wave ? "wave" : "mask"));
      DifferentialRun run;
      // The reference backend, block by block: the same factorisation and sums as the reference itself.
      const auto on_reference = collect(Backend{Device(), Precision::f64}, run, true);
      CHECK(on_reference == reference);
      CHECK(run.separable_terms == 0);
      const Backend device{test_device(), Precision::f32};
      const auto on_device = collect(device, run, false);
      CHECK(max_relative_difference(on_device, reference) <= 1e-3);
      // A mask's state is separable (one term); a wave's is not, unless it has one frame.
      CHECK(run.separable_terms == (!wave || n_frames == 1 ? 1 : 0));
      const auto per_frame = collect(device, run, true);
      CHECK(run.separable_terms == 0);
      CHECK(max_relative_difference(per_frame, reference) <= 1e-3);
      // (One frame is t = 0: every vertex keeps still and is an anchor, nothing is solved.)
      CHECK(run.stats.columns == (plan.n_free() > 0 ? 3 * n_frames : 0));
      // The device's separable basis is solved in double where the device has fp64: 3 columns per term.
      collect(device, run, false);
      if (run.separable_terms > 0 && plan.n_free() > 0) CHECK(run.stats.columns == 3 * run.separable_terms);
    }
  }
}

TEST_CASE("differential: 2-D polygons on the device match the reference, every order and size",
          "[kernel][differential]") {
  const unsigned seed = test_seed(611);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  // A tolerance on positions for a 1e-5 relative residual in float (1e-10 in double) on these cycles.
  const Precision precision = test_device().info().fp64 ? Precision::f64 : Precision::f32;
  const double tolerance = precision == Precision::f64 ? 1e-6 : 2e-3;
  for (int segments : {7, 93, 1000}) {
    const Shape P = bent_arm(0.0, segments), Q = bent_arm(1.3, segments);
    const int n = P.n_vertices();
    // A wave along the arm with a random speed, anchors at random vertices (the first always).
    std::uniform_real_distribution<double> unit(0, 1);
    const double speed = 0.5 + unit(rng);
    Eigen::VectorXd onset(n);
    for (int i = 0; i < n; ++i) onset(i) = 0.6 * speed * i / n;
    DifferentialOptions options;
    options.anchors = {0};
    for (int i = 1; i < n; ++i)
      if (unit(rng) < 0.05) options.anchors.push_back(i);
    for (int n_frames : {1, 3, 17, 40}) {
      const Eigen::MatrixXd state = onset_state(onset, 0.3, n_frames);
      const DifferentialPlan plan = make_differential_plan(P, Q, state, options);
      REQUIRE(plan.dim == 2);
      const auto reference = differential_frames_reference(plan, state);
      for (const WarmStart warm : {WarmStart::zero, WarmStart::linear, WarmStart::bisection}) {
        DifferentialSolveStats stats;
        const auto frames = differential_frames_device(test_device(), precision, plan, state,
                                                       precision == Precision::f64 ? 1e-10 : 1e-5, &stats, warm);
        const double difference = max_relative_difference(frames, reference);
        INFO(n << " vertices, " << plan.anchors.size() << " anchors, F " << n_frames << ", warm start "
               << static_cast<int>(warm) << ", difference " << difference);
        CHECK(frames.size() == reference.size());
        CHECK(difference <= tolerance);
        CHECK(stats.columns == 2 * n_frames);
      }
    }
  }
}

TEST_CASE("differential: on the device, a mask of zeros (nothing free) keeps the source exactly",
          "[kernel][differential]") {
  const Shape A = icosphere(2), B = bumpy_copy(A, 0.5);
  const int n = A.n_vertices();
  for (int n_frames : {1, 3, 17}) {
    const Eigen::MatrixXd state = mask_state(Eigen::VectorXd::Zero(n), n_frames);
    const DifferentialPlan plan = make_differential_plan(A, B, state);
    REQUIRE(plan.n_free() == 0);
    for (const WarmStart warm : {WarmStart::bisection, WarmStart::projection}) {
      INFO("F " << n_frames << ", warm start " << static_cast<int>(warm));
      const std::vector<double> frames =
          differential_frames_device(test_device(), Precision::f32, plan, state, 1e-5, nullptr, warm);
      REQUIRE(frames.size() == static_cast<std::size_t>(n_frames) * n * 3);
      // Every value of every frame is the source's, exactly.
      double worst = 0;
      for (int f = 0; f < n_frames; ++f)
        for (int i = 0; i < n; ++i)
          for (int c = 0; c < 3; ++c)
            worst = std::max(worst, std::abs(frames[(static_cast<std::size_t>(f) * n + i) * 3 + c] - A.V(i, c)));
      CHECK(worst == 0);
    }
  }
}


TEST_CASE("differential: float's floor is predicted from rounding, its first pass checked in double, and a system "
          "past either goes to double", "[kernel][differential]") {
  // Waves over spheres. With one anchor (the default: every vertex moves) a near-Neumann system: on the
  // 10 242-vertex sphere rounding the frames to float alone leaves 1.8e-5, past kTrueResidualMargin times a
  // tolerance of 1e-6, so on a device with fp64 no float solve is tried; on the 40 962-vertex one it leaves 5.2e-5,
  // below that margin at 1e-5, and float's recurrence reports 1e-5 while its true residual stops at 2.5e-4
  // (measured): the first pass's check sends the run to double. With every 100th vertex anchored (2 562 vertices)
  // rounding leaves 7e-7, float is true to the tolerance and stays there.
  struct Case {
    int level;
    bool spread;
    double tol;
    const char* expected;
  };
  const bool fp64 = test_device().info().fp64;
  for (const Case& c : {Case{5, false, 1e-6, "predicted"}, Case{6, false, 1e-5, "checked"},
                        Case{4, true, 1e-5, "float"}}) {
    const Shape a = icosphere(c.level), b = bumpy_copy(a, 0.3);
    Eigen::VectorXd onset(a.n_vertices());
    for (int i = 0; i < a.n_vertices(); ++i) onset(i) = 0.35 * (a.V(i, 0) + 1);
    const Eigen::MatrixXd state = onset_state(onset, 0.3, 17);
    DifferentialOptions options;
    if (c.spread)
      for (int i = 0; i < a.n_vertices(); i += 100) options.anchors.push_back(i);
    const DifferentialPlan plan = make_differential_plan(a, b, state, options);
    const auto reference = differential_frames_reference(plan, state);
    DifferentialSolveStats stats;
    const auto frames = differential_frames_device(test_device(), Precision::f32, plan, state, c.tol, &stats);
    const auto [residual, error] = true_residual_and_error(plan, state, frames, reference);
    INFO("level " << c.level << ", " << c.expected << ": rounding floor " << stats.rounding_floor << ", checked "
                  << stats.checked_residual << ", in double " << stats.solved_in_double << ", true residual "
                  << residual << ", error " << error);
    const double margin = kTrueResidualMargin * c.tol;
    // Without fp64 there is nothing to go to: no prediction, the first pass checked (the CLI warns past the margin).
    CHECK((stats.rounding_floor > 0) == fp64);
    if (std::string(c.expected) == "predicted" && fp64) {
      CHECK(stats.rounding_floor > margin);
      CHECK(stats.checked_residual == 0);
    } else {
      CHECK(stats.rounding_floor <= margin);
      CHECK(stats.checked_residual > 0);
    }
    if (std::string(c.expected) == "float") {
      CHECK_FALSE(stats.solved_in_double);
      // The first pass is some of the frames: its worst is at most the run's.
      CHECK(stats.checked_residual <= residual * (1 + 1e-9));
      CHECK(residual <= margin);
    } else {
      CHECK(stats.solved_in_double == fp64);
      if (std::string(c.expected) == "checked") CHECK(stats.checked_residual > margin);
    }
    if (stats.solved_in_double) {
      // Double's recurrence is its true residual; on the 40 962-vertex sphere the positions come within 8.5e-7 of
      // their norm, where float's floor left 5.3e-5 over 64 frames: 2e-5 leaves room and still tells them apart.
      CHECK(residual <= c.tol * 1.0001);
      CHECK(stats.worst_residual <= c.tol * 1.0001);
      CHECK(error <= 2e-5);
    }
  }
  // Double is not checked.
  const Shape a = icosphere(2), b = bumpy_copy(a, 0.3);
  Eigen::VectorXd onset(a.n_vertices());
  for (int i = 0; i < a.n_vertices(); ++i) onset(i) = 0.35 * (a.V(i, 0) + 1);
  const Eigen::MatrixXd state = onset_state(onset, 0.3, 3);
  const DifferentialPlan plan = make_differential_plan(a, b, state);
  if (test_device().info().fp64) {
    DifferentialSolveStats stats;
    differential_frames_device(test_device(), Precision::f64, plan, state, 1e-10, &stats);
    CHECK(stats.checked_residual == 0);
    CHECK(stats.rounding_floor == 0);
    CHECK_FALSE(stats.solved_in_double);
  }
}

TEST_CASE("differential: the predicted rounding floor is at most, and within a factor 4 of, the residual of the "
          "reference's frames rounded to float", "[kernel][differential]") {
  // The prediction rounds the frames' linear blends; a float solution is the exact one rounded at best. Measured on
  // these spheres: 0.37-1.0 times the exact frames' (the blend is exact at the first and last frame; with one
  // anchor the middle frame's exact positions lie further out than its blend).
  if (!test_device().info().fp64) skip("the rounding floor is formed where the device has fp64 to go to");
  for (const int level : {3, 4, 5})
    for (const bool spread : {false, true}) {
      const Shape a = icosphere(level), b = bumpy_copy(a, 0.3);
      Eigen::VectorXd onset(a.n_vertices());
      for (int i = 0; i < a.n_vertices(); ++i) onset(i) = 0.35 * (a.V(i, 0) + 1);
      // Three frames: the first, middle and last, the ones the prediction rounds.
      const Eigen::MatrixXd state = onset_state(onset, 0.3, 3);
      DifferentialOptions options;
      if (spread)
        for (int i = 0; i < a.n_vertices(); i += 100) options.anchors.push_back(i);
      const DifferentialPlan plan = make_differential_plan(a, b, state, options);
      const auto reference = differential_frames_reference(plan, state);
      std::vector<double> rounded(reference);
      for (double& v : rounded) v = static_cast<double>(static_cast<float>(v));
      const double rounded_residual = true_residual_and_error(plan, state, rounded, reference).first;
      DifferentialSolveStats stats;
      // A tolerance no rounding reaches: the frames stay in float, and the floor is what is looked at.
      differential_frames_device(test_device(), Precision::f32, plan, state, 1.0, &stats);
      INFO("level " << level << (spread ? ", spread anchors" : ", one anchor") << ": rounding floor "
                    << stats.rounding_floor << ", the reference rounded " << rounded_residual);
      CHECK(stats.rounding_floor > 0);
      CHECK(stats.rounding_floor <= rounded_residual * 1.05);
      CHECK(stats.rounding_floor >= rounded_residual / 4);
    }
}
