// As-rigid-as-possible frames on a device: kernels/arap.cl assembles every frame's right-hand side and warm
// start, the batched PCG solves all frames' columns at once; or the factor-once reference.
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <morphcl/solvers/batched_pcg.hpp>
#include <morphcl/solvers/reorder.hpp>
#include <string>
#include <vector>

#include "runtime/device_frames.hpp"
#include "runtime/device_uploads.hpp"
#include "methods/frame_solve.hpp"
#include "morphcl/check.hpp"
#include "morphcl/solvers/frame_order.hpp"
#include "morphcl/parallel_rows.hpp"
#include "morphcl/methods/arap.hpp"
#include "morphcl/runtime/pcg_device.hpp"

namespace morphcl {
namespace {

// The right-hand-side kernels' work-group size (runtime/cl_runtime.hpp's group_size).
constexpr std::size_t kGroup = 64;
// A projected pass that needed no more iterations than this leaves the block's remaining frames to passes of at
// most kPassBytes of double per block.
constexpr int kFewIterations = 3;
constexpr std::size_t kPassBytes = std::size_t(8) << 20;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The inputs of arap_rhs, in the device precision.
struct RhsInputs {
  cl::Buffer corner_ptr, corner_face, corner_g, faces, start0, start1;
  int n_faces = 0;  // faces with a free corner, numbered as the device rows reach them
  std::vector<double> s0, s1;  // start0 and start1 on the host (#rows by dim): the neighbours start's blends
};

using HostBlock = OpenclPcgBackend::HostBlock;
using BlockMap = Eigen::Map<HostBlock>;

// The device's numbering of the free vertices: row r of the solved system is free vertex free[order[r]] (reverse
// Cuthill–McKee, so that a row's neighbours are nearby rows and the product reads them from cache), and K in it.
struct Renumbered {
  std::vector<int> order;  // #free: the plan's free index (row of plan.K) of device row r
  Eigen::SparseMatrix<double, Eigen::RowMajor> K;
};

Renumbered renumber(const ArapPlan& plan) {
  Renumbered r;
  r.order = reverse_cuthill_mckee(plan.K);
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> to_new(plan.n_free());
  for (int k = 0; k < plan.n_free(); ++k) to_new.indices()(r.order[static_cast<std::size_t>(k)]) = k;
  r.K = plan.K.twistedBy(to_new);
  return r;
}

// The kernel's inputs with its rows in the device numbering: the corner CSR and the linear blend's end points are
// laid out by device row, so the kernel writes renumbered rows as it is.
RhsInputs upload_inputs(const DeviceUploads& up, const ArapPlan& plan, const Renumbered& rn) {
  const int dim = plan.dim;
  RhsInputs in;
  std::vector<int> corner_ptr{0}, corner_face;
  std::vector<double> g;
  corner_face.reserve(plan.corner_face.size());
  g.reserve(plan.corner_face.size() * static_cast<std::size_t>(dim));
  // The faces too are numbered in the order the device rows first reach them (`face_order`: the plan's face of
  // device face k), so that neighbouring rows read neighbouring faces' parameters and turns: in the plan's order
  // they lay scattered over a block of turns larger than the caches.
  std::vector<int> device_face(static_cast<std::size_t>(plan.n_faces()), -1), face_order;
  face_order.reserve(static_cast<std::size_t>(plan.n_faces()));
  for (const int o : rn.order) {
    for (int k = plan.corner_ptr[static_cast<std::size_t>(o)]; k < plan.corner_ptr[static_cast<std::size_t>(o) + 1];
         ++k) {
      const int face = plan.corner_face[static_cast<std::size_t>(k)];
      int& renumbered = device_face[static_cast<std::size_t>(face)];
      if (renumbered < 0) {
        renumbered = static_cast<int>(face_order.size());
        face_order.push_back(face);
      }
      corner_face.push_back(renumbered);
      for (int d = 0; d < dim; ++d) g.push_back(plan.G(face, plan.corner_local[static_cast<std::size_t>(k)] * dim + d));
    }
    corner_ptr.push_back(static_cast<int>(corner_face.size()));
  }
  in.corner_ptr = up.ints(corner_ptr);
  in.corner_face = up.ints(corner_face);
  in.corner_g = up.reals(g);
  const int stride = dim == 2 ? 4 : 10;
  // Only faces with a free corner are reached (every face has one: a component keeps a single pin), and only they
  // need turns.
  in.n_faces = static_cast<int>(face_order.size());
  std::vector<double> faces(face_order.size() * stride);
  for (std::size_t k = 0; k < face_order.size(); ++k) {
    const int f = face_order[k];
    double* p = faces.data() + k * stride;
    *p++ = plan.angle(f);
    if (dim == 3)
      for (int c = 0; c < 3; ++c) *p++ = plan.axis(f, c);
    for (int i = 0; i < dim; ++i)
      for (int j = i; j < dim; ++j) *p++ = plan.S(f, i * dim + j);
  }
  in.faces = up.reals(faces);
  // The linear blend relative to the component's pin, which the solve holds at 0.
  std::vector<double> s0(static_cast<std::size_t>(plan.n_free()) * dim), s1(s0.size());
  for (int r = 0; r < plan.n_free(); ++r) {
    const int i = plan.free[static_cast<std::size_t>(rn.order[static_cast<std::size_t>(r)])];
    const int p = plan.pins[static_cast<std::size_t>(plan.component(i))];
    for (int d = 0; d < dim; ++d) {
      s0[static_cast<std::size_t>(r) * dim + d] = plan.V0(i, d) - plan.V0(p, d);
      s1[static_cast<std::size_t>(r) * dim + d] = plan.V1(i, d) - plan.V1(p, d);
    }
  }
  in.start0 = up.reals(s0);
  in.start1 = up.reals(s1);
  in.s0 = std::move(s0);
  in.s1 = std::move(s1);
  return in;
}

// Frames [first, first + count) placed from the block's solution (#free by count * dim, device rows) and handed
// to sink in blocks of at most kMaxBlockBytes of doubles (as the reference hands them), in `space`.
void deliver(const ArapPlan& plan, const Renumbered& rn, const Eigen::Ref<const HostBlock>& X,
             const std::vector<double>& ts, int first, int count, const FrameSink& sink, Space& space) {
  const std::size_t per_frame = static_cast<std::size_t>(plan.n_vertices) * static_cast<std::size_t>(plan.output_dim);
  const int chunk = static_cast<int>(std::clamp<std::size_t>(
      kMaxBlockBytes / std::max<std::size_t>(1, per_frame * sizeof(double)), 1, static_cast<std::size_t>(count)));
  double* const values = space.values(per_frame * static_cast<std::size_t>(chunk));
  for (int at = 0; at < count; at += chunk) {
    const int n = std::min(chunk, count - at);
    // A frame at a time on each of the host's threads (every frame is placed whole by one: the same sums every
    // run).
    parallel_rows(n, static_cast<Eigen::Index>(per_frame), host_threads(), [&](Eigen::Index begin, Eigen::Index end,
                                                                               int) {
      // The frame's positions in vertex order (the pins' rows stay 0), then placed straight into the block.
      std::vector<double> positions(static_cast<std::size_t>(plan.n_vertices) * static_cast<std::size_t>(plan.dim));
      for (auto k = begin; k < end; ++k) {
        const Eigen::Index f = at + k;
        for (int r = 0; r < plan.n_free(); ++r) {
          const auto vertex = static_cast<std::size_t>(plan.free[static_cast<std::size_t>(rn.order[r])]);
          for (int d = 0; d < plan.dim; ++d) positions[vertex * plan.dim + d] = X(r, f * plan.dim + d);
        }
        arap_place_into(plan, positions.data(), ts[static_cast<std::size_t>(first + f)],
                        values + per_frame * static_cast<std::size_t>(k));
      }
    });
    FrameBlock block;
    block.first_frame = first + at;
    block.n_frames = n;
    block.n_vertices = plan.n_vertices;
    block.dim = plan.output_dim;
    block.f64 = values;
    sink(block);
  }
}

}  // namespace

void arap(const Backend& backend, const ArapPlan& plan, const std::vector<double>& ts, const FrameSink& sink,
          ArapSolveStats* stats, double tolerance, ArapWarmStart warm_start, Preconditioner preconditioner,
          Residency residency) {
  if (ts.empty()) throw Error(Exit::usage, "no frames to compute");
  for (double t : ts)
    if (!std::isfinite(t)) throw Error(Exit::data, "a transition parameter is not finite");
  const int n_frames = static_cast<int>(ts.size());
  ArapSolveStats local;
  ArapSolveStats& st = stats ? *stats : local;
  st = ArapSolveStats{};
  if (backend.is_reference()) {
    // As arap_frames_reference, with K factored once for the whole run rather than once per block.
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
    if (plan.n_free() > 0) {
      ldlt.compute(Eigen::SparseMatrix<double>(plan.K));
      if (ldlt.info() != Eigen::Success)
        throw Error(Exit::software,
                    "the factorisation of the ARAP system (" + std::to_string(plan.n_free()) + " unknowns) failed");
    }
    const std::size_t per_frame = static_cast<std::size_t>(plan.n_vertices) * plan.output_dim;
    reference_blocks(
        n_frames, plan.n_vertices, plan.output_dim,
        [&](int first, int count) {
          std::vector<double> values(per_frame * static_cast<std::size_t>(count));
          Eigen::MatrixXd x(plan.n_free(), plan.dim);
          for (int f = 0; f < count; ++f) {
            const double t = ts[static_cast<std::size_t>(first + f)];
            if (plan.n_free() > 0) x = ldlt.solve(arap_rhs(plan, t));
            const Eigen::MatrixXd frame = arap_place(plan, x, t);
            for (int i = 0; i < plan.n_vertices; ++i)
              for (int c = 0; c < plan.output_dim; ++c)
                values[per_frame * f + static_cast<std::size_t>(i) * plan.output_dim + c] = frame(i, c);
          }
          return values;
        },
        sink);
    return;
  }
  const Device& device = backend.device;
  device.require(backend.precision);
  const int dim = plan.dim, n_free = plan.n_free();
  if (n_free == 0) {
    Space out_space;
    for (int first = 0; first < n_frames; ++first)
      deliver(plan, Renumbered{}, HostBlock(0, dim), ts, first, 1, sink, out_space);
    return;
  }
  const double tol = tolerance > 0 ? tolerance : solve_tolerance(backend.precision);
  const bool refine = backend.precision == Precision::f32 && tolerance <= 0;
  // Resident blocks are double: a float run keeps them only when it refines in double.
  if (residency == Residency::device) device.require(Precision::f64);
  const bool resident = (residency == Residency::device || (residency == Residency::automatic &&
                                                            device.info().fp64 && !device.is_cpu())) &&
                        (refine || backend.precision == Precision::f64);
  st.resident = resident;
  const DeviceUploads up(device, backend.precision, "ARAP");
  // Frames per solve: a block of #free by frames * dim stays within kMaxSolveBlockBytes (the solver keeps six).
  const std::size_t frame_bytes = static_cast<std::size_t>(n_free) * dim * up.real_size();
  const int block_frames = std::min(
      n_frames, static_cast<int>(std::max<std::size_t>(1, kMaxSolveBlockBytes / std::max<std::size_t>(1, frame_bytes))));

  const Renumbered rn = renumber(plan);
  const RhsInputs in = upload_inputs(up, plan, rn);
  cl::Kernel kernel, turns_kernel;
  with_cl_errors("preparing the ARAP right-hand sides on " + device.info().name, [&] {
    const cl::Program& program = device.impl().program("arap.cl", backend.precision);
    kernel = cl::Kernel(program, dim == 2 ? "arap_rhs_2d" : "arap_rhs_3d");
    turns_kernel = cl::Kernel(program, "arap_turns");
  });
  const std::size_t block_values = static_cast<std::size_t>(n_free) * block_frames * dim;
  const auto rhs_block = up.scratch(block_values), guess_block = up.scratch(block_values);
  // The kernels take the frames in chunks of a vector of reals (kernels/arap.cl's ARAP_CHUNKS).
  const int lanes = realv_width(device, backend.precision);
  const auto chunks = [lanes](int frames) { return realv_chunks(frames, lanes); };
  // Every face's cosines and sines of its turn in every frame of a pass, made once per pass rather than per corner.
  const auto turns_block = up.scratch(static_cast<std::size_t>(std::max(1, in.n_faces)) * 2 * chunks(block_frames) *
                                      static_cast<std::size_t>(lanes));
  const cl::Buffer &rhs = rhs_block->buffer, &guess = guess_block->buffer, &turns = turns_block->buffer;

  // Float corrections are checked against the true residual in double: the device may solve them equilibrated.
  FrameSolver solver(device, backend.precision, rn.K, preconditioner,
                     warm_start == ArapWarmStart::projection ? projection_capacity(n_frames, dim) : 0, refine);
  st.solver = solver.describe();
  PcgOptions options;
  options.tolerance = tol;
  // Jacobi CG on this Laplacian takes about 6 sqrt(#free) iterations (1 406 at 50 625 vertices); the cap leaves room
  // for meshes worse than that without letting a column that cannot converge run on for 4 #free iterations.
  options.max_iterations = std::max(2000, static_cast<int>(30 * std::sqrt(static_cast<double>(n_free))));
  // One pinned vertex per component leaves K with cond ~ #V log #V, and CG's residual norm then plateaus for
  // hundreds of iterations while the error still falls (a 224 by 224 grid: no 1% gain in 100 iterations at 4.5e-4,
  // in double as in float): a stagnation test would stop it there. Double runs to the tolerance; float, whose
  // residual has a floor (see frame_solve.cpp's refine), stops after a window without gain and is refined.
  options.stagnation_window = refine ? 600 : 0;

  // Solves the frames `which` (run indices; column k * dim + c of B and X is coordinate c of frame which[k]) from
  // X, refined in float; X becomes the solution, and the passes' iterations are added to `iterations`. B and X are
  // host blocks, or resident ones (on the device in double: FrameSolver::resident()).
  Space r_space(device), dx_space(device);
  const auto solve = [&](const std::vector<int>& which, const auto& B, auto& X, int& iterations) {
    const auto fail = [&](Eigen::Index j, const std::string& what) {
      const int frame = which[static_cast<std::size_t>(j / dim)];
      throw Error(Exit::software, "the ARAP solve of frame " + std::to_string(frame + 1) + " (t = " +
                                      pcg_ops::number(ts[static_cast<std::size_t>(frame)]) + "), coordinate " +
                                      std::string(1, "xyz"[j % dim]) + " stopped: " + what);
    };
    constexpr bool on_device = std::is_same_v<std::decay_t<decltype(X)>, OpenclPcgBackend::Block>;
    if (!refine) {
      // A host block goes up with its start and comes back solved.
      if constexpr (!on_device)
        st.moved_bytes += 3 * static_cast<std::size_t>(X.size()) * up.real_size();
      const PcgResult result = solver.solve(B, X, options);
      iterations += result.iterations;
      st.products += result.spmm_count;
      st.column_products += result.spmm_columns;
      for (std::size_t j = 0; j < result.columns.size(); ++j) {
        const auto& c = result.columns[j];
        if (c.status != PcgStatus::converged && c.status != PcgStatus::zero_rhs)
          fail(static_cast<Eigen::Index>(j), column_status(c));
        st.worst_residual = std::max(st.worst_residual, c.relative_residual);
      }
      return;
    }
    // Float: every pass, the first included, solves for a correction of the current X (the warm start first), so
    // that float's rounding floor scales with the correction rather than with the positions.
    Refinement refined;
    if constexpr (on_device)
      refined = morphcl::refine_resident(solver, B, X, options, tol, fail);
    else
      refined = morphcl::refine(solver, rn.K, B, X, options, tol, r_space, dx_space, fail);
    iterations += refined.iterations;
    st.moved_bytes += refined.moved_bytes;
    st.products += refined.products;
    st.column_products += refined.column_products;
    st.refinements += refined.corrections;
    st.promoted += refined.promoted ? 1 : 0;
    for (std::size_t j = 0; j < refined.relative.size(); ++j) {
      if (refined.relative[j] > tol)
        fail(static_cast<Eigen::Index>(j), "the true relative residual is " + pcg_ops::number(refined.relative[j]) +
                                               " after " + std::to_string(refined.passes) +
                                               " passes in float; try --precision double or --device reference");
      st.worst_residual = std::max(st.worst_residual, refined.relative[j]);
    }
  };

  // The merged rest of a block goes in passes of at most kPassBytes of double per block: measured on the bent tube
  // (26 000 vertices, 64 frames), passes of 11 to 14 frames ran about 10% faster than one of 55 (3 iterations
  // each, but half the page faults and 295-324 MiB at the peak instead of 518).
  const int pass_frames = static_cast<int>(std::max<std::size_t>(
      1, kPassBytes / (static_cast<std::size_t>(n_free) * static_cast<std::size_t>(dim) * sizeof(double))));
  // Each pass's right-hand sides and linear blends are made for its own frames, in its own layout (#free by
  // #frames * dim): the solver takes them as they are read, and no block of every frame is kept beside X.
  double assembling = 0;  // wall time in assemble, which solve_seconds leaves out
  // B and L: the host blocks the right-hand sides and linear blends are read into; null leaves them in rhs and guess
  // (#free rows of #which * dim values each).
  const auto assemble = [&](const std::vector<int>& which, BlockMap* B, BlockMap* L) {
    const int w = static_cast<int>(which.size());
    // Padded to whole chunks (the last chunk's extra lanes are computed and not used).
    std::vector<double> t(chunks(w) * static_cast<std::size_t>(lanes), 0.0);
    for (std::size_t k = 0; k < which.size(); ++k) t[k] = ts[static_cast<std::size_t>(which[k])];
    const auto start = std::chrono::steady_clock::now();
    const cl::Buffer t_values = up.reals(t);
    cl::Event turns_event, event;
    with_cl_errors("assembling the ARAP right-hand sides on " + device.info().name, [&] {
      int arg = 0;
      turns_kernel.setArg(arg++, in.faces);
      turns_kernel.setArg(arg++, dim == 2 ? 4 : 10);
      turns_kernel.setArg(arg++, t_values);
      turns_kernel.setArg(arg++, turns);
      turns_kernel.setArg(arg++, in.n_faces);
      turns_kernel.setArg(arg++, w);
      const std::size_t turns_group = group_size(device.impl(), turns_kernel, kGroup);
      device.impl().queue.enqueueNDRangeKernel(
          turns_kernel, cl::NullRange,
          cl::NDRange(round_up(chunks(w) * static_cast<std::size_t>(in.n_faces), turns_group)),
          cl::NDRange(turns_group), nullptr, &turns_event);
      arg = 0;
      const std::initializer_list<const cl::Buffer*> buffers{&in.corner_ptr, &in.corner_face, &in.corner_g,
                                                             &in.faces,      &turns,          &t_values,
                                                             &in.start0,     &in.start1,      &rhs,
                                                             &guess};
      for (const cl::Buffer* b : buffers) kernel.setArg(arg++, *b);
      kernel.setArg(arg++, n_free);
      kernel.setArg(arg++, w);
      const std::size_t group = group_size(device.impl(), kernel, kGroup);
      device.impl().queue.enqueueNDRangeKernel(
          kernel, cl::NullRange,
          cl::NDRange(round_up(chunks(w) * static_cast<std::size_t>(n_free), group)),
          cl::NDRange(group), nullptr, &event);
      event.wait();
    });
    st.rhs_seconds += event_seconds(turns_event) + event_seconds(event);
    if (B) up.read_into(rhs, B->data(), static_cast<std::size_t>(B->size()));
    if (L) up.read_into(guess, L->data(), static_cast<std::size_t>(L->size()));
    st.moved_bytes += (B ? static_cast<std::size_t>(B->size()) : 0) * up.real_size() +
                      (L ? static_cast<std::size_t>(L->size()) : 0) * up.real_size();
    assembling += seconds_since(start);
  };

  // On a CPU device every host block of a run lies in the device's pool (see Space), which keeps it for the next.
  Space b_space(device), x_space(device), solved_space(device), out_space(device);
  for (int first = 0; first < n_frames; first += block_frames) {
    const int count = std::min(block_frames, n_frames - first);
    const Eigen::Index m = static_cast<Eigen::Index>(count) * dim;
    const auto solve_start = std::chrono::steady_clock::now();
    assembling = 0;
    Space::BlockMap X = solved_space.block(n_free, m);
    // Solves the block's frames `which` (run indices) from their linear blends plus, for a frame f of `between`,
    // the mean of frames f - 1's and f + 1's departures from theirs (both solved already).
    bool learn_after = true;  // projection: whether frames solved after this pass will use its solutions
    const auto pass = [&](const std::vector<int>& which, bool between, int& iterations) {
      if (which.empty()) return;
      ++st.passes;
      st.widest_pass = std::max(st.widest_pass, static_cast<int>(which.size()));
      const bool project = warm_start == ArapWarmStart::projection;
      const Eigen::Index w = static_cast<Eigen::Index>(which.size()) * dim;
      BlockMap X0 = x_space.block(n_free, w);
      // For a frame f of `between`, the mean of frames f - 1's and f + 1's departures from their linear blends.
      const auto add_between = [&] {
        for (Eigen::Index i = 0; i < n_free; ++i)
          for (std::size_t k = 0; k < which.size(); ++k) {
            const int f = which[k];
            const double before = ts[static_cast<std::size_t>(f - 1)], after = ts[static_cast<std::size_t>(f + 1)];
            const Eigen::Index to = static_cast<Eigen::Index>(k) * dim, at = static_cast<Eigen::Index>(f - first) * dim;
            for (int c = 0; c < dim; ++c) {
              const std::size_t h = static_cast<std::size_t>(i) * dim + static_cast<std::size_t>(c);
              const double l_before = (1 - before) * in.s0[h] + before * in.s1[h];
              const double l_after = (1 - after) * in.s0[h] + after * in.s1[h];
              X0(i, to + c) += 0.5 * (X(i, at - dim + c) - l_before + X(i, at + dim + c) - l_after);
            }
          }
      };
      if (resident) {
        // B and the start go from the kernels' buffers into double blocks on the device, and only the solution
        // comes back.
        OpenclPcgBackend& r64 = solver.resident();
        OpenclPcgBackend::Block Bd = r64.scratch_block(n_free, w), Xd = r64.scratch_block(n_free, w);
        assemble(which, nullptr, nullptr);
        r64.import_block(*rhs_block, backend.precision, w, nullptr, Bd);
        r64.import_block(*guess_block, backend.precision, w, nullptr, Xd);
        const std::size_t x_bytes = static_cast<std::size_t>(X0.size()) * sizeof(double);
        if (between) {
          r64.download_into(Xd, X0);
          add_between();
          r64.write_block(X0, Xd);
          st.moved_bytes += 2 * x_bytes;
        }
        if (project) solver.start(Bd, Xd);
        solve(which, Bd, Xd, iterations);
        if (backend.precision == Precision::f64) {
          r64.download_into(Xd, X0);
          st.moved_bytes += x_bytes;
        } else {
          // A float run's solutions come back in float, through the right-hand sides' buffer (done with): half
          // the bytes, and a rounding of 6e-8 relative, far below the 1e-5 residual's error.
          r64.export_block(Xd, nullptr, Precision::f32, *rhs_block, w);
          up.read_into(rhs, X0.data(), static_cast<std::size_t>(X0.size()));
          st.moved_bytes += x_bytes / 2;
        }
      } else {
        BlockMap Bp = b_space.block(n_free, w);
        assemble(which, &Bp, &X0);
        if (between) add_between();
        if (project) solver.start(Bp, X0);
        solve(which, Bp, X0, iterations);
      }
      if (project && learn_after) solver.learn(X0);
      parallel_rows(n_free, X0.cols(), host_threads(), [&](Eigen::Index begin, Eigen::Index end, int) {
        for (Eigen::Index i = begin; i < end; ++i)
          for (std::size_t k = 0; k < which.size(); ++k)
            for (int c = 0; c < dim; ++c)
              X(i, static_cast<Eigen::Index>(which[k] - first) * dim + c) =
                  X0(i, static_cast<Eigen::Index>(k) * dim + c);
      });
    };
    if (warm_start == ArapWarmStart::projection) {
      // The first and last frame, then halfway between solved ones, each pass projected onto those before it;
      // once a projected pass needs few iterations, the frames between solved ones need no more, and the rest go
      // in passes of pass_frames (each pass has costs of its own: a projection, true residuals in double, device
      // launches, and the memory its blocks touch).
      std::vector<FramePass> schedule = bisection_schedule(first, count, n_frames);
      std::size_t merged = schedule.size();  // the first of the merged rest's passes, which teach the basis nothing
      for (std::size_t p = 0; p < schedule.size(); ++p) {
        // The merged rest's passes start from the same basis: only the last teaches it, for a next block.
        learn_after = schedule[p].more_follow && (p < merged || p + 1 == schedule.size());
        const bool cold = schedule[p].first_of_run;
        int iterations = 0;
        pass(schedule[p].frames, false, iterations);
        st.iterations += iterations;
        if (!cold) st.second_pass_iterations += iterations;
        if (!cold && iterations <= kFewIterations && p + 1 < merged) {
          schedule = split_pass(merge_passes_from(std::move(schedule), p + 1), p + 1, pass_frames);
          merged = p + 1;
        }
      }
    } else if (warm_start == ArapWarmStart::neighbours && count >= 3) {
      // Every other frame (and the block's last) first; then each frame between two solved ones.
      std::vector<int> even, odd;
      for (int f = first; f < first + count; ++f)
        ((f - first) % 2 == 0 || f == first + count - 1 ? even : odd).push_back(f);
      pass(even, false, st.iterations);
      int second = 0;
      pass(odd, true, second);
      st.second_pass_iterations += second;
      st.iterations += second;
    } else {
      std::vector<int> all;
      for (int f = first; f < first + count; ++f) all.push_back(f);
      pass(all, false, st.iterations);
    }
    st.solve_seconds += seconds_since(solve_start) - assembling;
    st.columns += static_cast<int>(m);

    const auto place_start = std::chrono::steady_clock::now();
    deliver(plan, rn, X, ts, first, count, sink, out_space);
    st.place_seconds += seconds_since(place_start);
  }
  st.moved_bytes += solver.basis_bytes();
}

}  // namespace morphcl
