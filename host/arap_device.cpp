// As-rigid-as-possible frames on a device: kernels/arap_rhs.cl assembles every frame's right-hand side and warm
// start, the batched PCG solves all frames' columns at once; or the factor-once reference.
#include <morphcl/batched_pcg.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "device_frames.hpp"
#include "morphcl/arap.hpp"
#include "morphcl/pcg_device.hpp"

namespace morphcl {
namespace {

// In float, K applied to positions of size |x| rounds each row by about eps |K| |x|, while b's rows at interior
// vertices are only O(h^2): on fine meshes the relative residual |b - K x| / |b| stalls above 1e-5 (a 224 by 224
// grid at 4.5e-4), even with x as accurate as float can hold it. A float column that stagnates is therefore judged
// by its normwise backward error |b - K x| / (|K|_inf |x| + |b|), recomputed in double on the host.
double backward_errors(const ArapPlan& plan, const OpenclPcgBackend::HostBlock& B, const OpenclPcgBackend::HostBlock& X,
                       std::vector<double>& out) {
  double k_norm = 0;
  for (int r = 0; r < plan.K.outerSize(); ++r) {
    double row = 0;
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(plan.K, r); it; ++it) row += std::abs(it.value());
    k_norm = std::max(k_norm, row);
  }
  const OpenclPcgBackend::HostBlock R = B - plan.K * X;
  out.resize(static_cast<std::size_t>(B.cols()));
  double worst = 0;
  for (Eigen::Index j = 0; j < B.cols(); ++j) {
    const double denominator = k_norm * X.col(j).norm() + B.col(j).norm();
    out[static_cast<std::size_t>(j)] = denominator > 0 ? R.col(j).norm() / denominator : 0.0;
    worst = std::max(worst, out[static_cast<std::size_t>(j)]);
  }
  return worst;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// The inputs of arap_rhs, in the device precision.
struct RhsInputs {
  cl::Buffer corner_ptr, corner_face, corner_g, faces, start0, start1;
};

class RealUploader {
 public:
  RealUploader(const Device& device, Precision precision) : device_(device), precision_(precision) {}
  std::size_t real_size() const { return precision_ == Precision::f64 ? sizeof(double) : sizeof(float); }

  cl::Buffer reals(const std::vector<double>& values, cl_mem_flags flags = CL_MEM_READ_ONLY) const {
    return with_cl_errors("uploading the ARAP inputs to " + device_.info().name, [&] {
      cl::Buffer buffer(device_.impl().context, flags, std::max<std::size_t>(1, values.size()) * real_size());
      if (values.empty()) return buffer;
      auto& queue = device_.impl().queue;
      if (precision_ == Precision::f64) {
        queue.enqueueWriteBuffer(buffer, CL_TRUE, 0, values.size() * sizeof(double), values.data());
      } else {
        const std::vector<float> narrow(values.begin(), values.end());
        queue.enqueueWriteBuffer(buffer, CL_TRUE, 0, narrow.size() * sizeof(float), narrow.data());
      }
      return buffer;
    });
  }
  cl::Buffer ints(const std::vector<int>& values) const {
    return with_cl_errors("uploading the ARAP inputs to " + device_.info().name, [&] {
      cl::Buffer buffer(device_.impl().context, CL_MEM_READ_ONLY, std::max<std::size_t>(1, values.size()) * sizeof(int));
      if (!values.empty())
        device_.impl().queue.enqueueWriteBuffer(buffer, CL_TRUE, 0, values.size() * sizeof(int), values.data());
      return buffer;
    });
  }
  cl::Buffer scratch(std::size_t n) const {
    return with_cl_errors("allocating the ARAP blocks on " + device_.info().name, [&] {
      return cl::Buffer(device_.impl().context, CL_MEM_READ_WRITE, std::max<std::size_t>(1, n) * real_size());
    });
  }
  /// `count` values of `buffer` as a rows by cols row-major double block.
  OpenclPcgBackend::HostBlock read_block(const cl::Buffer& buffer, Eigen::Index rows, Eigen::Index cols) const {
    OpenclPcgBackend::HostBlock block(rows, cols);
    const std::size_t count = static_cast<std::size_t>(rows * cols);
    with_cl_errors("reading the ARAP right-hand sides from " + device_.info().name, [&] {
      auto& queue = device_.impl().queue;
      if (precision_ == Precision::f64) {
        queue.enqueueReadBuffer(buffer, CL_TRUE, 0, count * sizeof(double), block.data());
      } else {
        std::vector<float> narrow(count);
        queue.enqueueReadBuffer(buffer, CL_TRUE, 0, count * sizeof(float), narrow.data());
        std::copy(narrow.begin(), narrow.end(), block.data());
      }
    });
    return block;
  }

 private:
  Device device_;
  Precision precision_;
};

RhsInputs upload_inputs(const RealUploader& up, const ArapPlan& plan) {
  const int dim = plan.dim;
  RhsInputs in;
  in.corner_ptr = up.ints(plan.corner_ptr);
  in.corner_face = up.ints(plan.corner_face);
  std::vector<double> g(plan.corner_face.size() * static_cast<std::size_t>(dim));
  for (std::size_t k = 0; k < plan.corner_face.size(); ++k)
    for (int d = 0; d < dim; ++d) g[k * dim + d] = plan.G(plan.corner_face[k], plan.corner_local[k] * dim + d);
  in.corner_g = up.reals(g);
  const int stride = dim == 2 ? 4 : 10;
  std::vector<double> faces(static_cast<std::size_t>(plan.n_faces()) * stride);
  for (int f = 0; f < plan.n_faces(); ++f) {
    double* p = faces.data() + static_cast<std::size_t>(f) * stride;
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
    const int i = plan.free[static_cast<std::size_t>(r)], p = plan.pins[static_cast<std::size_t>(plan.component(i))];
    for (int d = 0; d < dim; ++d) {
      s0[static_cast<std::size_t>(r) * dim + d] = plan.V0(i, d) - plan.V0(p, d);
      s1[static_cast<std::size_t>(r) * dim + d] = plan.V1(i, d) - plan.V1(p, d);
    }
  }
  in.start0 = up.reals(s0);
  in.start1 = up.reals(s1);
  return in;
}

// Frames [first, first + count) placed from the block's solution (#free by count * dim) and handed to sink.
void deliver(const ArapPlan& plan, const OpenclPcgBackend::HostBlock& X, const std::vector<double>& ts, int first,
             int count, const FrameSink& sink) {
  const std::size_t per_frame = static_cast<std::size_t>(plan.n_vertices) * static_cast<std::size_t>(plan.output_dim);
  std::vector<double> values(per_frame * static_cast<std::size_t>(count));
  Eigen::MatrixXd free_positions(plan.n_free(), plan.dim);
  for (int f = 0; f < count; ++f) {
    if (plan.n_free() > 0) free_positions = X.middleCols(static_cast<Eigen::Index>(f) * plan.dim, plan.dim);
    const Eigen::MatrixXd frame = arap_place(plan, free_positions, ts[static_cast<std::size_t>(first + f)]);
    double* out = values.data() + per_frame * static_cast<std::size_t>(f);
    for (int i = 0; i < plan.n_vertices; ++i)
      for (int c = 0; c < plan.output_dim; ++c) out[static_cast<std::size_t>(i) * plan.output_dim + c] = frame(i, c);
  }
  FrameBlock block;
  block.first_frame = first;
  block.n_frames = count;
  block.n_vertices = plan.n_vertices;
  block.dim = plan.output_dim;
  block.f64 = values.data();
  sink(block);
}

}  // namespace

void arap(const Backend& backend, const ArapPlan& plan, const std::vector<double>& ts, const FrameSink& sink,
          ArapSolveStats* stats, double tolerance) {
  if (ts.empty()) throw Error(Exit::usage, "no frames to compute");
  for (double t : ts)
    if (!std::isfinite(t)) throw Error(Exit::data, "a transition parameter is not finite");
  const int n_frames = static_cast<int>(ts.size());
  ArapSolveStats local;
  ArapSolveStats& st = stats ? *stats : local;
  st = ArapSolveStats{};
  if (backend.is_reference()) {
    reference_blocks(
        n_frames, plan.n_vertices, plan.output_dim,
        [&](int first, int count) {
          return arap_frames_reference(plan, std::vector<double>(ts.begin() + first, ts.begin() + first + count));
        },
        sink);
    return;
  }
  const Device& device = backend.device;
  device.require(backend.precision);
  const int dim = plan.dim, n_free = plan.n_free();
  if (n_free == 0) {
    for (int first = 0; first < n_frames; ++first) deliver(plan, OpenclPcgBackend::HostBlock(0, dim), ts, first, 1, sink);
    return;
  }
  const double tol = tolerance > 0 ? tolerance : (backend.precision == Precision::f64 ? 1e-10 : 1e-5);
  const bool accepts_stagnation = backend.precision == Precision::f32 && tolerance <= 0;
  const RealUploader up(device, backend.precision);
  // Frames per solve: a block of #free by frames * dim stays within kMaxBlockBytes (the solver keeps six).
  const std::size_t frame_bytes = static_cast<std::size_t>(n_free) * dim * up.real_size();
  const int block_frames =
      std::min(n_frames, static_cast<int>(std::max<std::size_t>(1, kMaxBlockBytes / std::max<std::size_t>(1, frame_bytes))));

  const RhsInputs in = upload_inputs(up, plan);
  cl::Kernel kernel = with_cl_errors("preparing the ARAP right-hand sides on " + device.info().name, [&] {
    return cl::Kernel(device.impl().program("arap_rhs.cl", backend.precision), dim == 2 ? "arap_rhs_2d" : "arap_rhs_3d");
  });
  const std::size_t block_values = static_cast<std::size_t>(n_free) * block_frames * dim;
  cl::Buffer rhs = up.scratch(block_values), guess = up.scratch(block_values);

  OpenclPcgBackend solver(device, backend.precision);
  const auto K = solver.upload_matrix(plan.K);
  PcgOptions options;
  options.tolerance = tol;
  options.max_iterations = std::max(1000, 4 * n_free);
  // One pinned vertex per component leaves K with cond ~ #V log #V, and CG's residual norm then plateaus for
  // hundreds of iterations while the error still falls (a 224 by 224 grid: no 1% gain in 100 iterations at 4.5e-4,
  // in double as in float): a stagnation test would stop it there. Double runs to the tolerance; float, whose
  // residual has a floor (see backward_errors), stops at a long window and is judged by its backward error.
  options.stagnation_window = backend.precision == Precision::f64 ? 0 : 400;
  for (int first = 0; first < n_frames; first += block_frames) {
    const int count = std::min(block_frames, n_frames - first);
    const Eigen::Index m = static_cast<Eigen::Index>(count) * dim;
    const std::vector<double> t(ts.begin() + first, ts.begin() + first + count);
    const cl::Buffer t_values = up.reals(t);
    cl::Event event;
    with_cl_errors("assembling the ARAP right-hand sides on " + device.info().name, [&] {
      int arg = 0;
      for (const cl::Buffer* b : std::initializer_list<const cl::Buffer*>{&in.corner_ptr, &in.corner_face, &in.corner_g, &in.faces, &t_values, &in.start0,
                                  &in.start1, &rhs, &guess})
        kernel.setArg(arg++, *b);
      kernel.setArg(arg++, n_free);
      kernel.setArg(arg++, count);
      device.impl().queue.enqueueNDRangeKernel(kernel, cl::NullRange,
                                               cl::NDRange(static_cast<std::size_t>(count), static_cast<std::size_t>(n_free)),
                                               cl::NullRange, nullptr, &event);
      event.wait();
    });
    st.rhs_seconds += event_seconds(event);

    // The blocks go to the solver through the host: OpenclPcgBackend takes host blocks only.
    const auto solve_start = std::chrono::steady_clock::now();
    const OpenclPcgBackend::HostBlock B = up.read_block(rhs, n_free, m);
    const auto b = solver.upload_block(B);
    auto x = solver.upload_block(up.read_block(guess, n_free, m));
    const PcgResult result = batched_pcg(solver, K, b, x, options);
    const OpenclPcgBackend::HostBlock X = solver.download_block(x);
    std::vector<double> backward;
    bool judged = false;
    for (std::size_t j = 0; j < result.columns.size(); ++j) {
      const auto& c = result.columns[j];
      if (c.status == PcgStatus::stagnated && accepts_stagnation) {
        if (!judged) st.worst_backward_error = std::max(st.worst_backward_error, backward_errors(plan, B, X, backward));
        judged = true;
        if (backward[j] <= tol) {
          ++st.stagnated_columns;
          continue;
        }
      }
      if (c.status != PcgStatus::converged && c.status != PcgStatus::zero_rhs)
        throw Error(Exit::software, "the ARAP solve of frame " + std::to_string(first + static_cast<int>(j) / dim + 1) +
                                        " (t = " + pcg_ops::number(t[j / dim]) + "), coordinate " +
                                        std::string(1, "xyz"[j % dim]) + " stopped: " + to_string(c.status) +
                                        (c.reason.empty() ? "" : " (" + c.reason + ")") + " after " +
                                        std::to_string(c.iterations) + " iterations at a relative residual of " +
                                        pcg_ops::number(c.relative_residual) +
                                        (judged ? ", backward error " + pcg_ops::number(backward[j]) : std::string()) +
                                        (backend.precision == Precision::f32
                                             ? "; float runs out of digits on fine meshes: try --precision double or "
                                               "--device reference"
                                             : ""));
    }
    st.solve_seconds += seconds_since(solve_start);
    st.columns += static_cast<int>(m);
    st.iterations = std::max(st.iterations, result.iterations);
    st.products += result.spmm_count;
    for (const auto& c : result.columns) st.worst_residual = std::max(st.worst_residual, c.relative_residual);

    const auto place_start = std::chrono::steady_clock::now();
    deliver(plan, X, ts, first, count, sink);
    st.place_seconds += seconds_since(place_start);
  }
}

}  // namespace morphcl
