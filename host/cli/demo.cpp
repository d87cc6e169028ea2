// The built-in demo: a sphere morphing into a bumpy, rotated copy, globally, locally and three ways.
#include "cli/demo.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>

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

struct Job {
  std::string name, what, output;
  BlendProblem problem;
  std::shared_ptr<AffinePlan> affine;  ///< set for the affine jobs, which ignore `problem` but its frame count
  std::shared_ptr<IntrinsicPlan> intrinsic;  ///< set for the 2-D intrinsic job, likewise
  std::function<void(const FrameSink&)> produce;  ///< set for jobs that make their frames themselves
};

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
  {
    Job j{"linear", "sphere to bumpy copy, linear blend (eq. 4.1)", dir + "/linear", {}, {}, {}, {}};
    j.problem.shapes = {sphere.V, bumpy.V};
    j.problem.weights = two_shape_weights(kFrames);
    jobs.push_back(std::move(j));
  }
  {
    // A local morph: only the upper cap changes, fading in across the equator.
    Job j{"local", "the same, only the upper cap (per-vertex transition state from mask.txt)", dir + "/local", {}, {}, {}, {}};
    j.problem.shapes = {sphere.V, bumpy.V};
    j.problem.weights = two_shape_weights(kFrames);
    j.problem.mask.resize(sphere.n_vertices());
    std::string mask_text = "# per-vertex transition factor m_i in [0, 1], one per line, vertex order of the mesh\n";
    for (int i = 0; i < sphere.n_vertices(); ++i) {
      j.problem.mask(i) = smoothstep(std::clamp((sphere.V(i, 2) + 0.1) / 0.5, 0.0, 1.0));
      char line[32];
      std::snprintf(line, sizeof line, "%.6g\n", j.problem.mask(i));
      mask_text += line;
    }
    jobs.push_back(std::move(j));
    write_text(dir + "/local/mask.txt", mask_text);
  }
  {
    // Three shapes around a closed loop: sphere -> bumpy -> squashed -> sphere.
    Job j{"three-way", "sphere, bumpy and squashed copies, 3-way blend along weights.txt", dir + "/three-way.npy", {}, {}, {}, {}};
    j.problem.shapes = {sphere.V, bumpy.V, squashed.V};
    const int n = 3 * kFrames;
    j.problem.weights.resize(n, 3);
    std::string weights_text = "# one row per frame, one column per shape: sphere bumpy squashed\n";
    for (int f = 0; f < n; ++f) {
      const double s = 3.0 * f / n;
      const int leg = static_cast<int>(s);
      const double t = s - leg;
      Eigen::RowVector3d w = Eigen::RowVector3d::Zero();
      w(leg) = 1.0 - t;
      w((leg + 1) % 3) = t;
      j.problem.weights.row(f) = w;
      char line[64];
      std::snprintf(line, sizeof line, "%.6g %.6g %.6g\n", w(0), w(1), w(2));
      weights_text += line;
    }
    jobs.push_back(std::move(j));
    write_text(dir + "/three-way-weights.txt", weights_text);
  }

  {
    // Turned by 150 degrees: the polar decomposition keeps the volume, the linear path shrinks it mid-way.
    const Shape turned = bumpy_copy(sphere, 150.0 * 3.14159265358979323846 / 180.0);
    for (const auto& [name, decomposition] : {std::pair<const char*, Decomposition>{"affine", Decomposition::polar},
                                              std::pair<const char*, Decomposition>{"affine-linear", Decomposition::linear}}) {
      AffineOptions options;
      options.decomposition = decomposition;
      Job j{name,
            decomposition == Decomposition::polar ? "sphere to a copy turned by 150 degrees, polar (eq. 4.5)"
                                                  : "the same with A(t) = (1-t) I + t A, for comparison",
            dir + "/" + name,
            {},
            {},
            {},
            {}};
      j.problem.weights = two_shape_weights(kFrames);
      j.affine = std::make_shared<AffinePlan>(make_affine_plan(sphere.V, turned.V, options));
      jobs.push_back(std::move(j));
    }
  }

  {
    // The local morph again in differential coordinates: the cap's shape changes, and it stays attached. A mask is
    // separable: one solve, then the frames by the blend kernel.
    const Eigen::VectorXd mask = jobs[1].problem.mask;
    Job j{"differential", "the same local morph in differential coordinates (section 4.3): one solve, then the blend",
          dir + "/differential", {}, {}, {}, {}};
    j.problem.weights = two_shape_weights(kFrames);
    const Eigen::MatrixXd state = mask_state(mask, kFrames);
    auto plan = std::make_shared<DifferentialPlan>(make_differential_plan(sphere, bumpy, state));
    j.produce = [plan, state, &backend](const FrameSink& sink) {
      DifferentialSolveOptions options;
      options.tolerance = backend.precision == Precision::f64 ? 1e-10 : 1e-5;
      differential(backend, *plan, state, options, sink);  // separable: found and used
    };
    jobs.push_back(std::move(j));
  }
  {
    // A wave across the sphere (each vertex starts at its own time): every frame solved by the batched PCG.
    Eigen::VectorXd onset(sphere.n_vertices());
    for (int i = 0; i < sphere.n_vertices(); ++i) onset(i) = 0.35 * (sphere.V(i, 0) + 1);
    Job j{"differential-wave", "a wave of the same morph across the sphere, every frame by the batched PCG",
          dir + "/differential-wave", {}, {}, {}, {}};
    j.problem.weights = two_shape_weights(kFrames);
    const Eigen::MatrixXd state = onset_state(onset, 0.3, kFrames);
    auto plan = std::make_shared<DifferentialPlan>(make_differential_plan(sphere, bumpy, state));
    j.produce = [plan, state, &backend](const FrameSink& sink) {
      DifferentialSolveOptions options;
      options.tolerance = backend.precision == Precision::f64 ? 1e-10 : 1e-5;
      differential(backend, *plan, state, options, sink, nullptr, std::nullopt, true);
    };
    jobs.push_back(std::move(j));
  }

  // 2-D: an arm bent by 150 degrees straightens; intrinsic interpolation keeps its length, linear shortens it.
  const Shape bent = bent_arm(150.0 * 3.14159265358979323846 / 180.0, 40), straight = bent_arm(0.0, 40);
  {
    Job j{"intrinsic", "a 2-D arm bent by 150 degrees straightens, edge lengths and angles (section 4.2)",
          dir + "/intrinsic", {}, {}, {}, {}};
    j.problem.weights = two_shape_weights(kFrames);
    j.intrinsic = std::make_shared<IntrinsicPlan>(make_intrinsic_plan(bent.V, straight.V, IntrinsicOptions{Anchor::vertex, 0}));
    jobs.push_back(std::move(j));
  }
  {
    Job j{"intrinsic-linear", "the same arm by linear vertex interpolation, for comparison", dir + "/intrinsic-linear",
          {}, {}, {}, {}};
    j.problem.shapes = {bent.V, straight.V};
    j.problem.weights = two_shape_weights(kFrames);
    jobs.push_back(std::move(j));
  }

  for (const Job& job : jobs) {
    const auto start = std::chrono::steady_clock::now();
    const bool flat = job.intrinsic || job.problem.dim() == 2;
    const Shape& topology = flat ? bent : sphere;
    const OutputSpec spec = make_output_spec(job.output, "", "frame", topology, job.problem.n_frames());
    FrameWriter writer(spec, topology, job.problem.n_frames());
    // A preview of every job: 8 frames, the first and the last among them.
    PreviewCapture capture(preview_frame_indices(job.problem.n_frames(), 8));
    const FrameSink sink = [&](const FrameBlock& block) {
      writer.write(block);
      capture(block);
    };
    if (job.produce) job.produce(sink);
    else if (job.affine) affine(backend, *job.affine, sphere.V, uniform_ts(job.problem.n_frames()), sink);
    else if (job.intrinsic) intrinsic(backend, *job.intrinsic, uniform_ts(job.problem.n_frames()), sink);
    else blend(backend, job.problem, sink);
    const auto paths = writer.finish();
    const std::string preview_path = dir + "/preview-" + job.name + ".png";
    const bool previewed = preview || !topology.is_polygon();
    if (preview) preview(preview_path, topology, capture.indices(), capture.frames());
    else if (previewed) write_preview(preview_path, topology, capture.indices(), capture.frames());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    char line[512];
    std::snprintf(line, sizeof line, "  %-16s %3d frames in %7.3f s  %s\n                   -> %s%s\n", job.name.c_str(),
                  job.problem.n_frames(), seconds, job.what.c_str(), paths.front().c_str(),
                  paths.size() > 1 ? (" ... " + paths.back()).c_str() : "");
    report << line;
    if (previewed) report << "                   -> " << preview_path << "\n";
  }
  {
    // A planar strip whose far half turns by 150 degrees about a joint, as rigid as possible and linearly: on a
    // topology of its own, so it runs apart from the jobs above.
    const Shape straight_strip = bending_strip(0.0, 60, 6), bent_strip = bending_strip(150.0 * 3.14159265358979323846 / 180.0, 60, 6);
    const ArapPlan plan = make_arap_plan(straight_strip, bent_strip);
    BlendProblem linear_problem;
    linear_problem.shapes = {straight_strip.V, bent_strip.V};
    linear_problem.weights = two_shape_weights(kFrames);
    for (const bool rigid : {true, false}) {
      const std::string name = rigid ? "arap" : "arap-linear";
      const auto start = std::chrono::steady_clock::now();
      const OutputSpec spec = make_output_spec(dir + "/" + name, "", "frame", straight_strip, kFrames);
      FrameWriter writer(spec, straight_strip, kFrames);
      PreviewCapture capture(preview_frame_indices(kFrames, 8));
      const FrameSink sink = [&](const FrameBlock& block) {
        writer.write(block);
        capture(block);
      };
      if (rigid) arap(backend, plan, uniform_ts(kFrames), sink);
      else blend(backend, linear_problem, sink);
      const auto paths = writer.finish();
      const std::string preview_path = dir + "/preview-" + name + ".png";
      if (preview) preview(preview_path, straight_strip, capture.indices(), capture.frames());
      else write_preview(preview_path, straight_strip, capture.indices(), capture.frames());
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      char line[512];
      std::snprintf(line, sizeof line, "  %-16s %3d frames in %7.3f s  %s\n                   -> %s%s\n", name.c_str(),
                    kFrames, seconds,
                    rigid ? "a strip bending by 150 degrees, as rigid as possible (batched PCG)"
                          : "the same strip by linear vertex interpolation: the joint shrinks",
                    paths.front().c_str(), paths.size() > 1 ? (" ... " + paths.back()).c_str() : "");
      report << line << "                   -> " << preview_path << "\n";
    }
  }
  report << "  example inputs: " << dir << "/local/mask.txt, " << dir << "/three-way-weights.txt\n";
}

}  // namespace morphcl
