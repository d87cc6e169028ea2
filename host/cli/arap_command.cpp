// `morphcl arap`: as-rigid-as-possible interpolation (Alexa, Cohen-Or and Levin 2000).
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include "cli/frame_command.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/check.hpp"
#include "morphcl/methods/arap.hpp"

namespace morphcl::cli {
namespace {

struct ArapArgs {
  std::vector<std::string> inputs;
  int n_frames = 0, seed_face = -1, turns = 0;
  std::string anchor = "centroid", warm_start = "projection", preconditioner = "amg", blocks = "auto";
  OutputArgs out;
};

int run_arap(const ArapArgs& args, const Common& common) {
  // The device opens, and its programs build, while the inputs are read and the plan made.
  PendingBackend pending(common, {"arap.cl", "pcg.cl"});
  // Both at once: the solve needs several times the memory of reading them.
  const auto shapes = read_corresponding(args.inputs);
  ArapOptions options;
  options.seed_face = args.seed_face;
  options.turns = args.turns;
  parse_anchor(args.anchor, shapes[0].n_vertices(), options.anchor, options.anchor_vertex);
  const FrameRun frames = select_frames(args.out, shapes[0], args.n_frames, common, args.inputs);
  if (frames.compute.empty()) return nothing_to_write(common);
  const ArapPlan plan = make_arap_plan(shapes[0], shapes[1], options);
  const auto ts = pick(frame_times(args.n_frames), frames.compute);
  const Backend backend = pending.get();
  check_precision_range(shapes, backend);
  if (!common.quiet)
    std::fprintf(stderr,
                 "morphcl: as-rigid-as-possible: %d %s in %d-D, %d part%s, %d free vertices; rotations from "
                 "%.6g to %.6g degrees (seed %s %d)\n",
                 plan.n_faces(), plan.volume() ? "tetrahedra" : "triangles", plan.dim, plan.n_components(), plan.n_components() == 1 ? "" : "s", plan.n_free(),
                 plan.angle.minCoeff() * 180 / kPi,
                 plan.angle.maxCoeff() * 180 / kPi, plan.volume() ? "tetrahedron" : "face", plan.seeds.front());
  return write_frames(
      backend, shapes[0], frames, args.out, common,
      [&](const FrameSink& sink) {
        ArapSolveStats stats;
        arap(backend, plan, ts, sink, &stats, 0, arap_warm_start_named(args.warm_start),
             preconditioner_named(args.preconditioner), residency_named(args.blocks));
        if (!common.quiet && !backend.is_reference())
          std::fprintf(stderr,
                       "morphcl: batched PCG on %s, %s: %d right-hand sides, warm start %s, %d iterations (%d "
                       "after the first pass), %ld block products, worst relative residual %.2e; right-hand sides "
                       "%.3f s, solve %.3f s, placing %.3f s; blocks on the %s%s\n",
                       backend.describe().c_str(), stats.solver.c_str(), stats.columns, args.warm_start.c_str(),
                       stats.iterations, stats.second_pass_iterations, stats.products, stats.worst_residual,
                       stats.rhs_seconds, stats.solve_seconds, stats.place_seconds,
                       stats.resident ? "device" : "host", stats.promoted > 0 ? "; float stopped gaining, the last corrections in double" : "");
      },
      [&](int first, int count) {
        return arap_frames_reference(plan, std::vector<double>(ts.begin() + first, ts.begin() + first + count));
      },
      // An iterative solve to a relative residual: positions carry about cond(K) times that.
      solved_frame_tolerance(backend.precision));
}

}  // namespace

Command add_arap_command(CLI::App& app, Common& common) {
  auto args = std::make_shared<ArapArgs>();
  ArapArgs& a = *args;
  CLI::App* sub = app.add_subcommand(
      "arap", "as-rigid-as-possible: per-triangle rotations and stretches interpolated, the frame by one solve");
  sub->add_option("shapes", a.inputs, "source and target triangulations: .obj .off .ply (z = 0: 2-D), or tetrahedral meshes: .msh .mesh .node/.ele .vtu")
      ->required()
      ->expected(2);
  sub->add_option("-n,--count", a.n_frames, "number of frames: t = i/(N-1)")
      ->required()
      ->check(kDecimal)
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--seed-face", a.seed_face,
                  "the triangle whose rotation angle seeds the propagation (default: the largest)")
      ->check(kNonNegative);
  sub->add_option("--turns", a.turns, "extra full turns of the seed's rotation (0: the short way round)")
      ->check(kDecimal)
      ->check(CLI::Range(-1000, 1000));
  sub->add_option("--anchor", a.anchor, "centroid (default: the vertex centroid moves linearly) or vertex:K");
  sub->add_option("--warm-start", a.warm_start,
                  "where the device PCG starts: projection (default: the first and last frame, then halfway "
                  "between solved ones, each from the projection onto the frames solved before it), "
                  "neighbours (every other frame first, the rest from their neighbours) or linear (the "
                  "linear blend)")
      ->check(CLI::IsMember({"projection", "neighbours", "linear"}));
  sub->add_option("--preconditioner", a.preconditioner,
                  "of the device PCG: amg (default: smoothed-aggregation multigrid) or jacobi")
      ->check(CLI::IsMember({"amg", "jacobi"}));
  sub->add_option("--blocks", a.blocks,
                  "where the device solve keeps each pass's blocks between solves: auto (default: on a GPU with "
                  "fp64 the device, else the host), host, or device (in double: needs fp64, else exit 69)")
      ->check(CLI::IsMember({"auto", "host", "device"}));
  add_output(*sub, a.out);
  add_common(*sub, common);
  return {sub, [args, &common] { return run_arap(*args, common); }};
}

}  // namespace morphcl::cli
