// `morphcl affine`: orientation-aware interpolation (eq. 4.5).
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include "cli/frame_command.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/methods/affine_frames.hpp"

namespace morphcl::cli {
namespace {

struct AffineArgs {
  std::vector<std::string> inputs;
  int n_frames = 0;
  std::string fit = "svd", decomposition = "polar", reflections = "refuse";
  int turns = 0;
  OutputArgs out;
};

int run_affine(const AffineArgs& args, const Common& common) {
  const auto shapes = read_corresponding(args.inputs);
  AffineOptions options;
  options.fit = args.fit == "normal" ? FitMethod::normal_equations : FitMethod::svd;
  options.decomposition = args.decomposition == "svd"      ? Decomposition::svd
                          : args.decomposition == "linear" ? Decomposition::linear
                                                           : Decomposition::polar;
  options.reflections = args.reflections == "flip" ? ReflectionPolicy::flip_smallest : ReflectionPolicy::refuse;
  options.turns = args.turns;
  const FrameRun frames = select_frames(args.out, shapes[0], args.n_frames, common, args.inputs);
  if (frames.compute.empty()) return nothing_to_write(common);
  const AffinePlan plan = make_affine_plan(shapes[0].V, shapes[1].V, options);
  const auto ts = pick(frame_times(args.n_frames), frames.compute);
  const Backend backend = open_backend(common);
  check_precision_range(shapes, backend);
  if (!common.quiet) {
    std::fprintf(stderr, "morphcl: affine map of rank %d, rotation %.6g degrees%s\n", plan.rank,
                 rotation_angle(plan.decomposition == Decomposition::svd ? plan.Ra : plan.R, plan.turns) * 180 /
                     kPi,
                 plan.flipped ? " (a reflection, flipped along the smallest singular direction)" : "");
  }
  return write_frames(
      backend, shapes[0], frames, args.out, common,
      [&](const FrameSink& sink) { affine(backend, plan, shapes[0].V, ts, sink); },
      [&](int first, int count) {
        return affine_frames_reference(plan, shapes[0].V,
                                       std::vector<double>(ts.begin() + first, ts.begin() + first + count));
      });
}

}  // namespace

Command add_affine_command(CLI::App& app, Common& common) {
  auto args = std::make_shared<AffineArgs>();
  AffineArgs& a = *args;
  CLI::App* sub = app.add_subcommand("affine", "orientation-aware interpolation: A(t) = R^t ((1-t) I + t S) (eq. 4.5)");
  sub->add_option("shapes", a.inputs, "source and target: .obj .off .ply (meshes, skeletons), .msh .mesh .node/.ele .vtu (tetrahedral meshes), .txt .xy (polygons)")
      ->required()
      ->expected(2);
  sub->add_option("-n,--count", a.n_frames, "number of frames: t = i/(N-1)")
      ->required()
      ->check(kDecimal)
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--decomposition", a.decomposition,
                  "polar (eq. 4.5, default), svd (R_a^t ((1-t) I + t D) R_b^t) or linear ((1-t) I + t A)")
      ->check(CLI::IsMember({"polar", "svd", "linear"}));
  sub->add_option("--fit", a.fit, "svd (default: handles flat and collinear shapes) or normal")
      ->check(CLI::IsMember({"svd", "normal"}));
  sub->add_option("--turns", a.turns, "extra full turns of the rotation (0: the short way round)")
      ->check(kDecimal)
      ->check(CLI::Range(-1000, 1000));
  sub->add_option("--reflections", a.reflections,
                  "refuse (default) mirror-image shapes, or flip the smallest singular direction")
      ->check(CLI::IsMember({"refuse", "flip"}));
  add_output(*sub, a.out);
  add_common(*sub, common);
  return {sub, [args, &common] { return run_affine(*args, common); }};
}

}  // namespace morphcl::cli
