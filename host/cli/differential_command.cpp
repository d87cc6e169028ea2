// `morphcl differential`: local morphing in differential coordinates (section 4.3).
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include "cli/frame_command.hpp"
#include "morphcl/check.hpp"
#include "morphcl/methods/differential.hpp"

namespace morphcl::cli {
namespace {

struct DifferentialArgs {
  std::vector<std::string> inputs;
  int n_frames = 0;
  std::string mask, onset, anchors, solve = "dirichlet", laplacian = "uniform", warm_start = "bisection",
                                    preconditioner = "amg";
  double duration = 0.25;
  bool per_frame = false, allow_unconverged = false;
  double tolerance = 0;
  int max_iterations = 0;
  OutputArgs out;
};

int run_differential(const DifferentialArgs& args, const Common& common) {
  // The device opens, and the solver's programs build, while the inputs are read and the plan made.
  PendingBackend pending(common, {"pcg.cl"});
  // Both at once: the solve needs several times the memory of reading them.
  const auto shapes = read_corresponding(args.inputs);
  if (args.mask.empty() == args.onset.empty())
    throw Error(Exit::usage, "give one transition state: --mask FILE, or --onset FILE with --duration D");

  const int n = shapes[0].n_vertices();
  const FrameRun frames = select_frames(args.out, shapes[0], args.n_frames, common,
                                        {args.inputs[0], args.inputs[1], args.mask, args.onset, args.anchors});
  if (frames.compute.empty()) return nothing_to_write(common);
  const Eigen::VectorXd mask = !args.mask.empty() ? read_mask(args.mask, n) : Eigen::VectorXd();
  const Eigen::MatrixXd full_state = !args.mask.empty()
                                         ? mask_state(mask, args.n_frames)
                                         : onset_state(read_mask(args.onset, n), args.duration, args.n_frames);
  DifferentialOptions options;
  options.solve = args.solve == "least-squares" ? Solve::least_squares : Solve::dirichlet;
  options.laplacian = args.laplacian == "cotangent" ? LaplacianKind::cotangent : LaplacianKind::uniform;
  if (!args.anchors.empty()) options.anchors = read_indices(args.anchors, n);
  // The plan (its anchors) comes from the whole run, so a frame does not depend on which others are selected.
  const DifferentialPlan plan = make_differential_plan(shapes[0], shapes[1], full_state, options);
  const Eigen::MatrixXd state = pick_rows(full_state, frames.compute);
  const Backend backend = pending.get();
  check_precision_range(shapes, backend);
  if (!common.quiet) std::fprintf(stderr, "morphcl: %d free vertices, %d anchors\n", plan.n_free(), plan.n_anchors());
  // On a device, every frame's system is one block for the batched PCG; the reference factors once (LDLT).
  const double tolerance = args.tolerance > 0 ? args.tolerance : solve_tolerance(backend.precision);
  DifferentialSolveOptions solve;
  solve.tolerance = tolerance;
  solve.max_iterations = args.max_iterations;
  solve.allow_unconverged = args.allow_unconverged;
  solve.preconditioner = preconditioner_named(args.preconditioner);
  solve.warm_start = warm_start_named(args.warm_start);
  // A mask is separable: one solve, then every frame is a blend of the source and that solution. The mask itself
  // is the basis state, whichever frames are selected: frame k = A + t_k (X_mask - A).
  std::optional<SeparableState> separable;
  if (!args.mask.empty() && !args.per_frame) {
    separable.emplace();
    separable->masks = mask;
    separable->curves = pick_rows(two_shape_weights(args.n_frames).rightCols(1), frames.compute);
  }
  // --check: K factored once before the run, each block's reference frames made as the block is compared.
  std::optional<DifferentialReference> reference;
  if (args.out.check) reference.emplace(plan);
  return write_frames(
      backend, shapes[0], frames, args.out, common,
      [&](const FrameSink& sink) {
        DifferentialRun run;
        differential(backend, plan, state, solve, sink, &run, separable, true);
        const DifferentialSolveStats& stats = run.stats;
        if (common.quiet) return;
        if (run.separable_terms > 0) {
          std::fprintf(stderr,
                       "morphcl: separable mask: %d solve%s (%d iterations, worst relative residual %.2e), then the "
                       "frames by the blend kernel\n",
                       run.separable_terms, run.separable_terms == 1 ? "" : "s", stats.iterations,
                       stats.worst_residual);
          return;
        }
        if (backend.is_reference()) return;
        if (!stats.unconverged.empty()) {
          std::string named;
          for (std::size_t k = 0; k < stats.unconverged.size() && k < 20; ++k)
            named +=
                (k ? ", " : "") + std::to_string(frames.compute[static_cast<std::size_t>(stats.unconverged[k])] + 1);
          if (stats.unconverged.size() > 20) named += ", ...";
          std::fprintf(stderr,
                       "morphcl: warning: %zu frame%s kept short of the tolerance %.0e (--allow-unconverged): %s\n",
                       stats.unconverged.size(), stats.unconverged.size() == 1 ? "" : "s", tolerance, named.c_str());
        }
        // Float's floor predicted, or its first pass checked, in double (DifferentialSolveStats::rounding_floor and
        // checked_residual).
        // In double without a checked first pass: the rounding floor sent it there.
        if (stats.solved_in_double && stats.checked_residual == 0)
          std::fprintf(stderr,
                       "morphcl: rounding the frames to float alone leaves a relative residual of %.2e (past %g "
                       "times the tolerance: float's floor on this system): every frame solved in double\n",
                       stats.rounding_floor, kTrueResidualMargin);
        else if (stats.solved_in_double)
          std::fprintf(stderr,
                       "morphcl: in float the first frames' true relative residual was %.2e (past %g times the "
                       "tolerance: float's rounding floor on this system): every frame solved in double\n",
                       stats.checked_residual, kTrueResidualMargin);
        else if (stats.checked_residual > kTrueResidualMargin * tolerance)
          std::fprintf(stderr,
                       "morphcl: warning: in float the first frames' true relative residual is %.2e (the device has "
                       "no fp64); positions may be off by more than the tolerance suggests: try --device reference\n",
                       stats.checked_residual);
        std::fprintf(
            stderr,
            "morphcl: batched PCG on %s, %s: %d right-hand sides, warm start %s, %d iterations%s, %ld "
            "block products, worst relative residual %.2e (tolerance %.0e)\n",
            // The precision the frames were solved in: double after float's check sent them there.
            (stats.solved_in_double ? Backend{backend.device, Precision::f64} : backend).describe().c_str(),
            stats.solver.c_str(), stats.columns, args.warm_start.c_str(), stats.iterations,
            stats.second_pass_iterations > 0 ? (" then " + std::to_string(stats.second_pass_iterations)).c_str() : "",
            stats.products, stats.worst_residual, tolerance);
      },
      [&](int first, int count) { return reference->frames(state, first, count); },
      // An iterative solve to a relative residual: positions carry about cond(K) times that; a separable run is
      // one solve in double where the device has fp64, then the blend.
      solved_frame_tolerance(backend.precision));
}

}  // namespace

Command add_differential_command(CLI::App& app, Common& common) {
  auto args = std::make_shared<DifferentialArgs>();
  DifferentialArgs& a = *args;
  CLI::App* sub = app.add_subcommand(
      "differential", "local morphing in differential (Laplacian) coordinates, reconstructed by a Poisson solve");
  sub->add_option("shapes", a.inputs, "source and target meshes, tetrahedral meshes, skeletons or polygons")->required()->expected(2);
  sub->add_option("-n,--count", a.n_frames, "number of frames: t = i/(N-1)")
      ->required()
      ->check(kDecimal)
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--mask", a.mask, "per-vertex factors in [0, 1]: t_i = m_i t");
  sub->add_option("--onset", a.onset, "per-vertex start times in [0, 1]: t_i = smoothstep((t - s_i) / D)");
  sub->add_option("--duration", a.duration, "D for --onset (default 0.25)")->check(kPositive);
  sub->add_option("--anchors", a.anchors,
                  "0-based vertex indices, one per line (default: the vertices that never move)");
  sub->add_option("--solve", a.solve, "dirichlet (default) or least-squares")
      ->check(CLI::IsMember({"dirichlet", "least-squares"}));
  sub->add_flag("--per-frame", a.per_frame,
                "solve every frame even when the state is separable (a --mask: by default one solve, "
                "then the frames by the blend kernel)");
  sub->add_option("--warm-start", a.warm_start,
                  "where the device PCG starts: bisection (default: every 2^k-th frame first, then the "
                  "frames between from their solved neighbours), projection (the first and last frame, "
                  "then halfway between solved ones, each from the projection onto the frames solved "
                  "before it), neighbours (every other frame first), linear (the linear blend) or zero")
      ->check(CLI::IsMember({"projection", "neighbours", "bisection", "linear", "zero"}));
  sub->add_option("--preconditioner", a.preconditioner,
                  "of the device PCG: amg (default: smoothed-aggregation multigrid) or jacobi")
      ->check(CLI::IsMember({"amg", "jacobi"}));
  sub->add_option("--tolerance", a.tolerance,
                  "relative residual every frame's solve must reach (default 1e-5 in float, 1e-10 in "
                  "double)")
      ->check(kPositive);
  sub->add_option("--max-iterations", a.max_iterations,
                  "PCG iterations per pass at most (default: max(1000, 4 x free vertices))")
      ->check(kDecimal)
      ->check(CLI::Range(1, 1000000000));
  sub->add_flag("--allow-unconverged", a.allow_unconverged,
                "keep frames whose solve stagnates short of the tolerance, naming them on stderr "
                "(default: exit 70)");
  sub->add_option("--laplacian", a.laplacian, "uniform (default) or cotangent")
      ->check(CLI::IsMember({"uniform", "cotangent"}));
  add_output(*sub, a.out);
  add_common(*sub, common);
  return {sub, [args, &common] { return run_differential(*args, common); }};
}

}  // namespace morphcl::cli
