// `morphcl linear`: the n-way linear blend (eq. 4.1), with a mask or a weights file.
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include "cli/frame_command.hpp"
#include "morphcl/methods/blend.hpp"

namespace morphcl::cli {
namespace {

struct LinearArgs {
  std::vector<std::string> inputs;
  int n_frames = 0;
  std::string weights, mask;
  OutputArgs out;
};

int run_linear(const LinearArgs& args, const Common& common) {
  const auto shapes = read_corresponding(args.inputs);
  BlendProblem problem;
  for (const auto& s : shapes) problem.shapes.push_back(s.V);
  if (!args.weights.empty()) {
    if (args.n_frames != 0) throw Error(Exit::usage, "give either -n/--count or --weights, not both");
    problem.weights = read_weights(args.weights, static_cast<int>(shapes.size()));
    for (Eigen::Index f = 0; f < problem.weights.rows(); ++f)
      if (std::abs(problem.weights.row(f).sum() - 1.0) > 1e-6 && !common.quiet) {
        std::fprintf(stderr,
                     "morphcl: note: %s: frame %ld's weights sum to %.6g, not 1: eq. 4.1 is applied as written, so "
                     "the shape is scaled about the origin\n",
                     args.weights.c_str(), static_cast<long>(f + 1), problem.weights.row(f).sum());
        break;
      }
  } else {
    if (shapes.size() != 2)
      throw Error(Exit::usage, "blending " + std::to_string(shapes.size()) +
                                   " shapes needs --weights FILE (one row per frame, one column per shape)");
    if (args.n_frames < 1) throw Error(Exit::usage, "-n/--count N (N >= 1) or --weights FILE is required");
    problem.weights = two_shape_weights(args.n_frames);
  }
  const int n_total = static_cast<int>(problem.weights.rows());
  std::vector<std::string> inputs = args.inputs;
  inputs.push_back(args.weights);
  inputs.push_back(args.mask);
  const FrameRun frames = select_frames(args.out, shapes[0], n_total, common, inputs);
  if (frames.compute.empty()) return nothing_to_write(common);
  problem.weights = pick_rows(problem.weights, frames.compute);
  if (!args.mask.empty()) problem.mask = read_mask(args.mask, shapes[0].n_vertices());
  validate(problem);

  const Backend backend = open_backend(common);
  check_precision_range(shapes, backend);
  // A frame's coordinates are at most sum_k |w_fk| max|V_k|: where that overflows the precision, so may the frame.
  double largest = 0;
  for (const auto& shape : shapes) largest = std::max(largest, shape.V.size() ? shape.V.cwiseAbs().maxCoeff() : 0.0);
  const double limit = backend.precision == Precision::f32 && !backend.is_reference() ? FLT_MAX : DBL_MAX;
  for (Eigen::Index f = 0; f < problem.weights.rows(); ++f) {
    const double bound = problem.weights.row(f).cwiseAbs().sum() * largest;
    if (!(bound <= limit))
      throw Error(
          Exit::data,
          (args.weights.empty() ? std::string("the weights") : args.weights) + ": frame " +
              std::to_string(frames.compute[static_cast<std::size_t>(f)] + 1) + "'s weights (absolute sum " +
              std::to_string(problem.weights.row(f).cwiseAbs().sum()) + ") times coordinates up to " +
              std::to_string(largest) + " overflow " +
              (limit == FLT_MAX ? "float: use --precision double or smaller weights" : "double: use smaller weights"));
  }
  return write_frames(
      backend, shapes[0], frames, args.out, common, [&](const FrameSink& sink) { blend(backend, problem, sink); },
      [&](int first, int count) { return blend_reference(problem, first, count); });
}

}  // namespace

Command add_linear_command(CLI::App& app, Common& common) {
  auto args = std::make_shared<LinearArgs>();
  LinearArgs& a = *args;
  CLI::App* sub = app.add_subcommand("linear", "n-way linear blend (eq. 4.1) with per-vertex transition states");
  sub->add_option("shapes", a.inputs, "corresponding shapes: .obj .off .ply (meshes, skeletons), .msh .mesh .node/.ele .vtu (tetrahedral meshes), .txt .xy (polygons)")
      ->required()
      ->expected(2, 1 << 20);
  sub->add_option("-n,--count", a.n_frames, "number of frames for two shapes: t = i/(N-1)")
      ->check(kDecimal)
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--weights", a.weights, "weights file: one row per frame, one column per shape");
  sub->add_option("--mask", a.mask, "per-vertex transition factors in [0, 1], one per line");
  add_output(*sub, a.out);
  add_common(*sub, common);
  return {sub, [args, &common] { return run_linear(*args, common); }};
}

}  // namespace morphcl::cli
