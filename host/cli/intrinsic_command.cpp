// `morphcl intrinsic`: intrinsic interpolation of 2-D polygons (section 4.2).
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include "cli/frame_command.hpp"
#include "morphcl/methods/affine_frames.hpp"
#include "morphcl/methods/intrinsic.hpp"

namespace morphcl::cli {
namespace {

struct IntrinsicArgs {
  std::vector<std::string> inputs;
  int n_frames = 0;
  std::string anchor = "centroid";
  OutputArgs out;
};

int run_intrinsic(const IntrinsicArgs& args, const Common& common) {
  const auto shapes = read_corresponding(args.inputs);
  if (!shapes[0].is_polygon())
    throw Error(Exit::usage, shapes[0].source + ": intrinsic interpolation is for 2-D polygons (.txt or .xy files)");
  IntrinsicOptions options;
  parse_anchor(args.anchor, shapes[0].n_vertices(), options.anchor, options.anchor_vertex);
  const FrameRun frames = select_frames(args.out, shapes[0], args.n_frames, common, args.inputs);
  if (frames.compute.empty()) return nothing_to_write(common);
  const IntrinsicPlan plan = make_intrinsic_plan(shapes[0].V, shapes[1].V, options);
  const auto ts = pick(uniform_ts(args.n_frames), frames.compute);
  const Backend backend = open_backend(common);
  check_precision_range(shapes, backend);
  return write_frames(
      backend, shapes[0], frames, args.out, common, [&](const FrameSink& sink) { intrinsic(backend, plan, ts, sink); },
      [&](int first, int count) {
        return intrinsic_frames_reference(plan, std::vector<double>(ts.begin() + first, ts.begin() + first + count));
      });
}

}  // namespace

Command add_intrinsic_command(CLI::App& app, Common& common) {
  auto args = std::make_shared<IntrinsicArgs>();
  IntrinsicArgs& a = *args;
  CLI::App* sub =
      app.add_subcommand("intrinsic", "2-D polygons: edge lengths and headings interpolated, closed (Sederberg)");
  sub->add_option("shapes", a.inputs, "source and target polygons: .txt or .xy")->required()->expected(2);
  sub->add_option("-n,--count", a.n_frames, "number of frames: t = i/(N-1)")
      ->required()
      ->check(kDecimal)
      ->check(CLI::Range(1, 100000000));
  sub->add_option("--anchor", a.anchor, "centroid (default: the vertex centroid moves linearly) or vertex:K");
  add_output(*sub, a.out);
  add_common(*sub, common);
  return {sub, [args, &common] { return run_intrinsic(*args, common); }};
}

}  // namespace morphcl::cli
