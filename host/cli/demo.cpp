// The built-in demo: a sphere morphing into a bumpy, rotated copy, globally, locally and three ways; a 2-D arm, a
// bending strip, a skeleton hand and a twisting tetrahedral bar.
#include "cli/demo.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>

#include "morphcl/frames.hpp"
#include "morphcl/check.hpp"
#include "morphcl/methods/affine_frames.hpp"
#include "morphcl/methods/arap.hpp"
#include "morphcl/methods/blend.hpp"
#include "morphcl/methods/differential.hpp"
#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/methods/intrinsic.hpp"
#include "morphcl/io/io.hpp"
#include "morphcl/io/preview.hpp"

namespace morphcl {
namespace {

constexpr int kSubdivisions = 4;  // 2562 vertices, 5120 faces
constexpr int kFrames = 24;

/// One method's run of the demo: its frames go to `output` (a folder, or a single file), with a contact sheet.
struct Job {
  std::string name, what, output;
  const Shape* topology = nullptr;  ///< the faces (and dimension) of the frames
  int n_frames = kFrames;
  std::function<void(const FrameSink&)> produce;
};

/// A job whose frames are a linear blend.
Job blend_job(std::string name, std::string what, std::string output, const Shape& topology, const Backend& backend,
              BlendProblem problem) {
  auto shared = std::make_shared<BlendProblem>(std::move(problem));
  const int n_frames = shared->n_frames();
  return {std::move(name), std::move(what), std::move(output), &topology, n_frames,
          [shared, &backend](const FrameSink& sink) { blend(backend, *shared, sink); }};
}

/// A job whose frames are the differential method's for `state` (per_frame: solve every frame even when the
/// state is separable).
Job differential_job(std::string name, std::string what, std::string output, const Shape& source, const Shape& target,
                     const Eigen::MatrixXd& state, const Backend& backend, bool per_frame) {
  auto plan = std::make_shared<DifferentialPlan>(make_differential_plan(source, target, state));
  return {std::move(name), std::move(what), std::move(output), &source, static_cast<int>(state.rows()),
          [plan, state, per_frame, &backend](const FrameSink& sink) {
            DifferentialSolveOptions options;
            options.tolerance = solve_tolerance(backend.precision);
            differential(backend, *plan, state, options, sink, nullptr, std::nullopt, per_frame);
          }};
}

void write_text(const std::string& path, const std::string& text) {
  std::error_code error;
  std::filesystem::create_directories(std::filesystem::path(path).parent_path(), error);
  if (error) throw Error(Exit::cant_create, "cannot create the folder of " + path + ": " + error.message());
  const std::string part = create_temporary(path);
  {
    std::ofstream out(part, std::ios::binary);
    out << text;
    if (!out.flush()) {
      std::remove(part.c_str());
      throw Error(Exit::cant_create, "cannot write " + part);
    }
  }
  if (std::rename(part.c_str(), path.c_str()) != 0) {
    std::remove(part.c_str());
    throw Error(Exit::cant_create, "cannot rename " + part + " to " + path);
  }
}

}  // namespace

void run_demo(const Backend& backend, const std::string& dir, std::ostream& report, const PreviewWriter& preview) {
  const Shape sphere = icosphere(kSubdivisions);
  const Shape bumpy = bumpy_copy(sphere, 0.6);
  const Shape squashed = squashed_copy(sphere);
  report << "morphcl demo on " << backend.describe() << ": " << sphere.n_vertices() << " vertices, "
         << sphere.n_faces() << " faces\n";

  std::vector<Job> jobs;
  Eigen::VectorXd local_mask;  // the local morph's mask, again in differential coordinates
  {
    BlendProblem problem;
    problem.shapes = {sphere.V, bumpy.V};
    problem.weights = two_shape_weights(kFrames);
    jobs.push_back(blend_job("linear", "sphere to bumpy copy, linear blend (eq. 4.1)", dir + "/linear", sphere, backend,
                             std::move(problem)));
  }
  {
    // A local morph: only the upper cap changes, fading in across the equator.
    BlendProblem problem;
    problem.shapes = {sphere.V, bumpy.V};
    problem.weights = two_shape_weights(kFrames);
    problem.mask.resize(sphere.n_vertices());
    std::string mask_text = "# per-vertex transition factor m_i in [0, 1], one per line, vertex order of the mesh\n";
    for (int i = 0; i < sphere.n_vertices(); ++i) {
      problem.mask(i) = smoothstep(std::clamp((sphere.V(i, 2) + 0.1) / 0.5, 0.0, 1.0));
      char line[32];
      std::snprintf(line, sizeof line, "%.6g\n", problem.mask(i));
      mask_text += line;
    }
    local_mask = problem.mask;
    jobs.push_back(blend_job("local", "the same, only the upper cap (per-vertex transition state from mask.txt)",
                             dir + "/local", sphere, backend, std::move(problem)));
    write_text(dir + "/local/mask.txt", mask_text);
  }
  {
    // Three shapes around a closed loop: sphere -> bumpy -> squashed -> sphere.
    BlendProblem problem;
    problem.shapes = {sphere.V, bumpy.V, squashed.V};
    const int n = 3 * kFrames;
    problem.weights.resize(n, 3);
    std::string weights_text = "# one row per frame, one column per shape: sphere bumpy squashed\n";
    for (int f = 0; f < n; ++f) {
      const double s = 3.0 * f / n;
      const int leg = static_cast<int>(s);
      const double t = s - leg;
      Eigen::RowVector3d w = Eigen::RowVector3d::Zero();
      w(leg) = 1.0 - t;
      w((leg + 1) % 3) = t;
      problem.weights.row(f) = w;
      char line[64];
      std::snprintf(line, sizeof line, "%.6g %.6g %.6g\n", w(0), w(1), w(2));
      weights_text += line;
    }
    jobs.push_back(blend_job("three-way", "sphere, bumpy and squashed copies, 3-way blend along weights.txt",
                             dir + "/three-way.npy", sphere, backend, std::move(problem)));
    write_text(dir + "/three-way-weights.txt", weights_text);
  }

  {
    // Turned by 150 degrees: the polar decomposition keeps the volume, the linear path shrinks it mid-way.
    const Shape turned = bumpy_copy(sphere, 150.0 * kPi / 180.0);
    for (const auto& [name, decomposition] : {std::pair<const char*, Decomposition>{"affine", Decomposition::polar},
                                              std::pair<const char*, Decomposition>{"affine-linear", Decomposition::linear}}) {
      AffineOptions options;
      options.decomposition = decomposition;
      auto plan = std::make_shared<AffinePlan>(make_affine_plan(sphere.V, turned.V, options));
      jobs.push_back({name,
                      decomposition == Decomposition::polar ? "sphere to a copy turned by 150 degrees, polar (eq. 4.5)"
                                                            : "the same with A(t) = (1-t) I + t A, for comparison",
                      dir + "/" + name, &sphere, kFrames, [plan, &sphere, &backend](const FrameSink& sink) {
                        affine(backend, *plan, sphere.V, frame_times(kFrames), sink);
                      }});
    }
  }

  {
    // The local morph again in differential coordinates: the cap's shape changes, and it stays attached. A mask is
    // separable: one solve, then the frames by the blend kernel.
    // separable: found and used
    jobs.push_back(differential_job("differential",
                                    "the same local morph in differential coordinates (section 4.3): one solve, "
                                    "then the blend",
                                    dir + "/differential", sphere, bumpy, mask_state(local_mask, kFrames), backend,
                                    false));
  }
  {
    // A wave across the sphere (each vertex starts at its own time): every frame solved by the batched PCG.
    Eigen::VectorXd onset(sphere.n_vertices());
    for (int i = 0; i < sphere.n_vertices(); ++i) onset(i) = 0.35 * (sphere.V(i, 0) + 1);
    jobs.push_back(differential_job("differential-wave",
                                    "a wave of the same morph across the sphere, every frame by the batched PCG",
                                    dir + "/differential-wave", sphere, bumpy, onset_state(onset, 0.3, kFrames),
                                    backend, true));
  }

  // 2-D: an arm bent by 150 degrees straightens; intrinsic interpolation keeps its length, linear shortens it.
  const Shape bent = bent_arm(150.0 * kPi / 180.0, 40), straight = bent_arm(0.0, 40);
  {
    auto plan = std::make_shared<IntrinsicPlan>(
        make_intrinsic_plan(bent.V, straight.V, IntrinsicOptions{Anchor::vertex, 0}));
    jobs.push_back({"intrinsic", "a 2-D arm bent by 150 degrees straightens, edge lengths and angles (section 4.2)",
                    dir + "/intrinsic", &bent, kFrames, [plan, &backend](const FrameSink& sink) {
                      intrinsic(backend, *plan, frame_times(kFrames), sink);
                    }});
    BlendProblem problem;
    problem.shapes = {bent.V, straight.V};
    problem.weights = two_shape_weights(kFrames);
    jobs.push_back(blend_job("intrinsic-linear", "the same arm by linear vertex interpolation, for comparison",
                             dir + "/intrinsic-linear", bent, backend, std::move(problem)));
  }

  // A planar strip whose far half turns by 150 degrees about a joint, as rigid as possible and linearly.
  const Shape straight_strip = bending_strip(0.0, 60, 6), bent_strip = bending_strip(150.0 * kPi / 180.0, 60, 6);
  {
    auto plan = std::make_shared<ArapPlan>(make_arap_plan(straight_strip, bent_strip));
    jobs.push_back({"arap", "a strip bending by 150 degrees, as rigid as possible (batched PCG)", dir + "/arap",
                    &straight_strip, kFrames,
                    [plan, &backend](const FrameSink& sink) { arap(backend, *plan, frame_times(kFrames), sink); }});
    BlendProblem problem;
    problem.shapes = {straight_strip.V, bent_strip.V};
    problem.weights = two_shape_weights(kFrames);
    jobs.push_back(blend_job("arap-linear", "the same strip by linear vertex interpolation: the joint shrinks",
                             dir + "/arap-linear", straight_strip, backend, std::move(problem)));
  }

  // A skeleton: a hand's three fingers curl into a fist. Linear interpolation shortens the finger bones mid-way (to
  // 43% of their length); the differential method runs the curl as a wave from the knuckles to the tips (its
  // uniform graph Laplacian does not keep lengths either: 44%).
  const Shape open_hand = curling_hand(0.0, 8), fist = curling_hand(2.4, 8);
  {
    BlendProblem problem;
    problem.shapes = {open_hand.V, fist.V};
    problem.weights = two_shape_weights(kFrames);
    jobs.push_back(blend_job("skeleton", "a skeleton's fingers curl into a fist, linear blend: the bones shrink mid-way",
                             dir + "/skeleton", open_hand, backend, std::move(problem)));
    Eigen::VectorXd onset(open_hand.n_vertices());
    for (int i = 0; i < open_hand.n_vertices(); ++i) onset(i) = std::clamp(0.45 * (open_hand.V(i, 2) - 0.9), 0.0, 1.0);
    jobs.push_back(differential_job("skeleton-wave", "the same curl as a wave in differential coordinates, knuckles first",
                                    dir + "/skeleton-wave", open_hand, fist, onset_state(onset, 0.6, kFrames), backend,
                                    false));
  }

  // A volume: a tetrahedral bar twists by 180 degrees along its length. As rigid as possible, every tetrahedron
  // keeps its volume (within 0.92-1.02 here); linearly, the far end's cross-section passes through the axis at
  // t = 1/2 and its tetrahedra collapse.
  const Shape bar = twisting_bar(0.0, 24, 4, 4), twisted_bar = twisting_bar(kPi, 24, 4, 4);
  {
    auto plan = std::make_shared<ArapPlan>(make_arap_plan(bar, twisted_bar));
    jobs.push_back({"volume", "a tetrahedral bar twisting by 180 degrees, as rigid as possible (batched PCG)",
                    dir + "/volume", &bar, kFrames,
                    [plan, &backend](const FrameSink& sink) { arap(backend, *plan, frame_times(kFrames), sink); }});
    BlendProblem problem;
    problem.shapes = {bar.V, twisted_bar.V};
    problem.weights = two_shape_weights(kFrames);
    jobs.push_back(blend_job("volume-linear", "the same bar by linear vertex interpolation: its far end collapses",
                             dir + "/volume-linear", bar, backend, std::move(problem)));
  }

  for (const Job& job : jobs) {
    const auto start = std::chrono::steady_clock::now();
    const Shape& topology = *job.topology;
    const OutputSpec spec = make_output_spec(job.output, "", "frame", topology, job.n_frames);
    FrameWriter writer(spec, topology, job.n_frames);
    // A preview of every job: 8 frames, the first and the last among them.
    PreviewCapture capture(preview_frame_indices(job.n_frames, 8));
    job.produce([&](const FrameBlock& block) {
      writer.write(block);
      capture(block);
    });
    const auto paths = writer.finish();
    const std::string preview_path = dir + "/preview-" + job.name + ".png";
    // write_preview draws meshes and skeletons; the command line's writer also draws polygons.
    const bool previewed = preview || !topology.is_polygon();
    if (preview && previewed) preview(preview_path, topology, capture.indices(), capture.frames());
    else if (previewed) write_preview(preview_path, topology, capture.indices(), capture.frames());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    char line[512];
    std::snprintf(line, sizeof line, "  %-16s %3d frames in %7.3f s  %s\n                   -> %s%s\n", job.name.c_str(),
                  job.n_frames, seconds, job.what.c_str(), paths.front().c_str(),
                  paths.size() > 1 ? (" ... " + paths.back()).c_str() : "");
    report << line;
    if (previewed) report << "                   -> " << preview_path << "\n";
  }
  report << "  example inputs: " << dir << "/local/mask.txt, " << dir << "/three-way-weights.txt\n";
}

}  // namespace morphcl
