// `morphcl intrinsic`: intrinsic interpolation of 2-D polygons (section 4.2) and of open 2-D polylines.
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include "cli/frame_command.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/methods/intrinsic.hpp"

namespace morphcl::cli {
namespace {

struct IntrinsicArgs {
  std::vector<std::string> inputs;
  int n_frames = 0;
  std::string anchor = "centroid";
  bool open = false;
  OutputArgs out;
};

// Whether a skeleton is one open chain in vertex order: segment i joins vertex i and i + 1 (either way round).
bool is_chain(const Shape& s) {
  if (s.n_segments() != s.n_vertices() - 1) return false;
  for (int e = 0; e < s.n_segments(); ++e)
    if (std::min(s.E(e, 0), s.E(e, 1)) != e || std::max(s.E(e, 0), s.E(e, 1)) != e + 1) return false;
  return true;
}

// The frames' topology: a polygon as read, or an open polyline as a 2-D skeleton chain (so that its frames go to
// the formats that keep segments, and previews draw it open).
Shape open_topology(const Shape& s) {
  Shape chain;
  chain.V = s.V.leftCols(2);
  chain.E.resize(std::max(0, s.n_vertices() - 1), 2);
  for (int e = 0; e + 1 < s.n_vertices(); ++e) chain.E.row(e) << e, e + 1;
  chain.source = s.source;
  return chain;
}

int run_intrinsic(const IntrinsicArgs& args, const Common& common) {
  const auto shapes = read_corresponding(args.inputs);
  bool open = args.open;
  if (shapes[0].is_skeleton()) {
    // A skeleton qualifies when it is a planar open chain: an open polyline.
    if (!is_chain(shapes[0]))
      throw Error(Exit::usage, shapes[0].source +
                                   ": intrinsic interpolation of a skeleton needs one open chain whose segment i joins "
                                   "vertex i and i + 1 (a polyline in vertex order); this skeleton branches, has gaps "
                                   "or is numbered otherwise");
    for (const Shape& s : shapes)
      if (s.dim() == 3 && s.V.col(2).cwiseAbs().maxCoeff() != 0)
        throw Error(Exit::data, s.source + ": intrinsic interpolation is 2-D, and this polyline leaves the plane z = 0");
    open = true;
  } else if (!shapes[0].is_polygon()) {
    throw Error(Exit::usage, shapes[0].source +
                                 ": intrinsic interpolation is for 2-D polygons (.txt or .xy files) and open 2-D "
                                 "polylines (those with --open, or an .obj of one chain of 'l' segments in the plane)");
  }
  const Shape topology = open ? open_topology(shapes[0]) : shapes[0];
  IntrinsicOptions options;
  options.open = open;
  parse_anchor(args.anchor, shapes[0].n_vertices(), options.anchor, options.anchor_vertex);
  const FrameRun frames = select_frames(args.out, topology, args.n_frames, common, args.inputs);
  if (frames.compute.empty()) return nothing_to_write(common);
  const IntrinsicPlan plan =
      make_intrinsic_plan(shapes[0].V.leftCols(2), shapes[1].V.leftCols(2), options);
  const auto ts = pick(frame_times(args.n_frames), frames.compute);
  const Backend backend = open_backend(common);
  check_precision_range(shapes, backend);
  return write_frames(
      backend, topology, frames, args.out, common, [&](const FrameSink& sink) { intrinsic(backend, plan, ts, sink); },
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
  sub->add_option("shapes", a.inputs,
                  "source and target polygons (.txt or .xy), or open polylines (with --open, or .obj chains of 'l' "
                  "segments in the plane z = 0)")
      ->required()
      ->expected(2);
  sub->add_flag("--open", a.open,
                "the polygons are open polylines: no edge from the last vertex back to the first, nothing to close; "
                "frames then go to the formats of skeletons (obj, npy, pc2, mdd)");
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
