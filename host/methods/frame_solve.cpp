// The shared frame solver of the differential and ARAP device solves (see frame_solve.hpp).
#include "methods/frame_solve.hpp"

#include <algorithm>
#include <cmath>

#include "morphcl/parallel_rows.hpp"
#include "morphcl/solvers/refinement.hpp"
#include "runtime/cl_runtime.hpp"

namespace morphcl {

namespace {

// S = diag(K)^-1/2 (1 where a diagonal entry is not positive: batched_pcg reports that matrix as not SPD).
Eigen::VectorXd equilibration(const FrameSolver::HostMatrix& K) {
  Eigen::VectorXd s = K.diagonal();
  for (Eigen::Index i = 0; i < s.size(); ++i) s(i) = s(i) > 0 && std::isfinite(s(i)) ? 1 / std::sqrt(s(i)) : 1.0;
  return s;
}

// In float, K applied to positions of size |x| rounds each row by about eps |K| |x|, while b's rows at interior
// vertices are only O(h^2): on fine meshes float CG stalls above a relative residual of 1e-5 (a 224 by 224 grid near
// 4.5e-4), and its iterate may drift off again (its recursive residual goes on falling while the true one does
// not); even the exact solution rounded to float has a true relative residual of 2e-5 to 2e-4 on a 26 000-vertex
// tube, so X stays in double. A float solve is a sequence of corrections refined in double, starting from the
// warm start: the true residual R = B - K X is formed in double, K D = R is solved on the device in float, X += D;
// each pass gains up to three digits (kInnerTolerance) because D is small, and no more than the column furthest
// from the goal needs (so a good warm start saves iterations), until every column's true relative residual is
// within tolerance, in at most kPasses passes (up to kMaxPasses while each halves the worst).
constexpr int kPasses = 5, kMaxPasses = 20;
constexpr double kInnerTolerance = 1e-3;
constexpr double kMargin = 0.3, kCoarsest = 0.1;

}  // namespace

Space::Space(const Device& device) {
  if (device.is_cpu()) device_ = device;
}

Space::~Space() { unmap(); }

void Space::unmap() noexcept {
  if (!buffer_ || !data_) return;
  void* mapped = data_;
  data_ = nullptr;
  try {
    device_->impl().queue.enqueueUnmapMemObject(buffer_->buffer, mapped);
    device_->impl().queue.finish();
  } catch (...) {  // an unmap that fails leaves the buffer to the pool as it is
  }
}

void Space::grow(std::size_t n) {
  const std::size_t count = std::max<std::size_t>(1, n);
  if (!device_) {
    host_.reset(new double[count]);
    data_ = host_.get();
    size_ = n;
    return;
  }
  unmap();
  buffer_.reset();
  size_ = 0;
  const std::size_t bytes = count * sizeof(double);
  with_cl_errors("mapping " + std::to_string(bytes) + " bytes of host blocks on " + device_->info().name, [&] {
    buffer_ = device_->impl().take_buffer(bytes);
    data_ = static_cast<double*>(device_->impl().queue.enqueueMapBuffer(
        buffer_->buffer, CL_TRUE, CL_MAP_READ | CL_MAP_WRITE, 0, buffer_->bytes));
  });
  size_ = buffer_->bytes / sizeof(double);
}

FrameSolver::FrameSolver(const Device& device, Precision precision, const HostMatrix& K,
                         Preconditioner preconditioner, int projection_vectors, bool equilibrate,
                         OpenclPcgBackend::Layout layout)
    : device_(device), layout_(layout), host_K_(K) {
  if (equilibrate) {
    scale_ = equilibration(K);
    inverse_scale_ = scale_.cwiseInverse();
    scaled_ = scale_.asDiagonal() * K * scale_.asDiagonal();
  }
  // S K S has the near-null vector S^-1 1 where K has the constant.
  if (preconditioner == Preconditioner::amg)
    hierarchy_ = equilibrate ? amg_setup(scaled_, AmgOptions{}, scale_.cwiseInverse()) : amg_setup(K);
  upload(precision);
  // The basis (up to 2 #n by projection_vectors doubles) in the device's pool too, on a CPU device (see Space).
  if (projection_vectors > 0) {
    auto space = std::make_shared<Space>(device_);
    projection_.emplace(host_K_, projection_vectors, [space](std::size_t n) { return space->values(n); });
  }
}

void FrameSolver::upload(Precision precision) {
  amg_.reset();
  backend_ = std::make_unique<OpenclPcgBackend>(device_, precision, layout_);
  K_ = backend_->upload_matrix(system());
  if (hierarchy_) amg_ = std::make_unique<AmgPreconditioner<OpenclPcgBackend>>(*backend_, *hierarchy_);
}

bool FrameSolver::promote() {
  if (promoted_ || backend_->precision() == Precision::f64 || !device_.info().fp64) return false;
  upload(Precision::f64);
  promoted_ = true;
  return true;
}

PcgResult FrameSolver::pcg(const OpenclPcgBackend::Block& B, OpenclPcgBackend::Block& X, const PcgOptions& options) {
  return amg_ ? batched_pcg(*backend_, K_, B, X, options, amg_.get()) : batched_pcg(*backend_, K_, B, X, options);
}

PcgResult FrameSolver::solve(const Eigen::Ref<const HostBlock>& B, Eigen::Ref<HostBlock> X,
                             const PcgOptions& options) {
  const bool scaled = scale_.size() > 0;
  // Scaled as they are converted: no host block of their own.
  const auto b = scaled ? backend_->upload_block(B, scale_) : backend_->upload_block(B);
  auto x = options.zero_start ? backend_->make_block(X.rows(), X.cols())
           : scaled  ? backend_->upload_block(X, inverse_scale_)
                     : backend_->upload_block(X);
  const PcgResult result = pcg(b, x, options);
  backend_->download_into(x, X);
  if (scaled)
    parallel_rows(X.rows(), X.cols(), host_threads(), [&](Eigen::Index begin, Eigen::Index end, int) {
      auto rows = X.middleRows(begin, end - begin);
      rows = scale_.segment(begin, end - begin).asDiagonal() * rows;
    });
  return result;
}

PcgResult FrameSolver::solve(const OpenclPcgBackend::Block& B, OpenclPcgBackend::Block& X,
                             const PcgOptions& options) {
  if (scale_.size() > 0)
    throw Error(Exit::software, "FrameSolver::solve: device blocks of an equilibrated system");
  return pcg(B, X, options);
}

void FrameSolver::reserve(int columns) {
  // A solve holds B, X and batched_pcg's R, Z, P and Q, and the V-cycle a scratch on the finest level.
  backend_->reserve_blocks(host_K_.rows(), columns, 7);
}

void FrameSolver::start(const Eigen::Ref<const HostBlock>& B, Eigen::Ref<HostBlock> X) const {
  if (projection_) projection_->improve(B, X);
}

void FrameSolver::learn(const Eigen::Ref<const HostBlock>& X) {
  if (projection_ && projection_->size() < projection_->capacity()) projection_->add(X);
}

std::string FrameSolver::describe() const {
  return hierarchy_ ? "AMG: " + hierarchy_->describe() : std::string("Jacobi");
}

OpenclPcgBackend& FrameSolver::resident() {
  if (backend_->precision() == Precision::f64 && !promoted_) return *backend_;
  if (!resident_) {
    device_.require(Precision::f64);
    resident_ = std::make_unique<OpenclPcgBackend>(device_, Precision::f64, layout_);
  }
  return *resident_;
}

const OpenclPcgBackend::Matrix& FrameSolver::resident_K() {
  OpenclPcgBackend& r64 = resident();
  // A double solver without equilibration solves host_K_ itself: its K_ serves.
  if (&r64 == backend_.get() && scale_.size() == 0) return K_;
  if (!resident_K_ready_) {
    resident_K_ = r64.upload_matrix(host_K_);
    resident_K_ready_ = true;
  }
  return resident_K_;
}

void FrameSolver::start(const OpenclPcgBackend::Block& B, OpenclPcgBackend::Block& X) {
  if (!projection_ || projection_->size() == 0) return;
  OpenclPcgBackend& r64 = resident();
  const Eigen::Index n = host_K_.rows(), capacity = projection_->capacity();
  const std::size_t column_bytes = static_cast<std::size_t>(n) * sizeof(double);
  if (!device_basis_) {
    with_cl_errors("keeping the projection's basis on " + device_.info().name, [&] {
      device_basis_ = device_.impl().take_buffer(column_bytes * static_cast<std::size_t>(capacity));
      device_k_basis_ = device_.impl().take_buffer(column_bytes * static_cast<std::size_t>(capacity));
    });
  }
  // The columns added since the last start (the basis only grows, and its columns never move).
  const int size = projection_->size();
  if (size > device_basis_size_) {
    const std::size_t offset = column_bytes * static_cast<std::size_t>(device_basis_size_);
    const std::size_t bytes = column_bytes * static_cast<std::size_t>(size - device_basis_size_);
    with_cl_errors("uploading the projection's basis to " + device_.info().name, [&] {
      device_.impl().queue.enqueueWriteBuffer(device_basis_->buffer, CL_TRUE, offset, bytes,
                                              projection_->basis().data() + offset / sizeof(double));
    });
    // K W made on the device from the columns sent (its K in double), not sent beside them.
    r64.basis_times(resident_K(), *device_basis_, device_basis_size_, size - device_basis_size_, *device_k_basis_);
    device_basis_size_ = size;
    basis_bytes_ += bytes;
  }
  const Eigen::MatrixXd C = r64.basis_coefficients(*device_basis_, *device_k_basis_, size, B, X);
  r64.basis_add(*device_basis_, C, X);
}

PcgResult FrameSolver::correct(const OpenclPcgBackend::Block& R, OpenclPcgBackend::Block& dX,
                               OpenclPcgBackend::Block& X, const PcgOptions& options) {
  OpenclPcgBackend& r64 = resident();
  if (scale_.size() > 0 && !resident_scale_.data)
    resident_scale_ = r64.upload_vector(std::vector<double>(scale_.data(), scale_.data() + scale_.size()));
  const OpenclPcgBackend::Vector* scale = scale_.size() > 0 ? &resident_scale_ : nullptr;
  OpenclPcgBackend::Block b = backend_->scratch_block(R.rows, R.cols);
  r64.export_block(R, scale, backend_->precision(), *b.data, b.pitch);
  OpenclPcgBackend::Block y = backend_->make_block(R.rows, R.cols);
  const PcgResult result = pcg(b, y, options);
  r64.add_scaled(*y.data, backend_->precision(), y.pitch, scale, dX, X);
  return result;
}

std::string column_status(const PcgColumnResult& c) {
  return std::string(to_string(c.status)) + (c.reason.empty() ? "" : " (" + c.reason + ")") + " after " +
         std::to_string(c.iterations) + " iterations at a relative residual of " + pcg_ops::number(c.relative_residual);
}

namespace {

// The passes of refine() and refine_resident(), wherever their blocks lie. Steps: residual() forms R = B - K X and
// returns its column norms; undo(worse, finished) takes the last correction back from the columns `worse` (X and
// R) and zeroes the finished columns' R; correct(options) solves K dx = R from zero and adds dx to X; finite(j)
// says whether column j of dx is finite.
template <class Steps>
Refinement refine_passes(FrameSolver& solver, const std::vector<double>& b_norm, const PcgOptions& options,
                         double tolerance, Steps& steps,
                         const std::function<void(Eigen::Index, const std::string&)>& fail) {
  const std::size_t m = b_norm.size();
  Refinement out;
  std::vector<double>& relative = out.relative;
  relative.assign(m, HUGE_VAL);
  std::vector<unsigned char> better(m), finished(m);
  double previous_worst = HUGE_VAL;
  for (int pass = 0;; ++pass) {
    const std::vector<double> r_norm = steps.residual();
    bool done = true;
    double worst = 0;
    // The correction's tolerance: what the column furthest from the goal needs (with a margin of kMargin), but no
    // finer than float reaches (kInnerTolerance) and no coarser than kCoarsest.
    double needed = kCoarsest;
    for (std::size_t j = 0; j < m; ++j) {
      const double r = b_norm[j] > 0 ? r_norm[j] / b_norm[j] : 0.0;
      // A correction that made a column worse is undone: every pass keeps each column's best.
      better[j] = r <= relative[j];
      if (better[j]) relative[j] = r;
      finished[j] = relative[j] <= tolerance;
      if (!finished[j]) {
        done = false;
        needed = std::min(needed, kMargin * tolerance / relative[j]);
      }
      worst = std::max(worst, relative[j]);
    }
    // The columns that got worse lose their last correction (and get their residual back), and the finished
    // columns' residuals are zeroed (the inner solve skips them as zero right-hand sides).
    std::vector<Eigen::Index> worse;
    for (std::size_t j = 0; j < m; ++j)
      if (!better[j]) worse.push_back(static_cast<Eigen::Index>(j));
    steps.undo(worse, finished);
    // kPasses passes, and more while each still halves the worst residual, up to kMaxPasses. Where float stops
    // gaining (a system it cannot resolve, such as one with a tiny triangle), the corrections go on in double on
    // a device with fp64.
    const bool progressing = worst <= 0.5 * previous_worst;
    previous_worst = worst;
    out.passes = pass;
    if (done || pass == kMaxPasses) break;
    if (!progressing && pass >= 1 && !solver.promoted() && solver.promote()) {
      out.promoted = true;
    } else if (pass >= kPasses && !progressing) {
      break;
    }
    PcgOptions inner_options = options;
    inner_options.tolerance = std::max(solver.promoted() ? 1e-8 : kInnerTolerance, needed);
    inner_options.zero_start = true;  // a correction starts from zero
    const PcgResult inner = steps.correct(inner_options);
    // A correction is only a step: the true residual in double decides. So a float breakdown of p^T K p (a
    // direction float can no longer resolve, as next to a tiny triangle) keeps the iterate it reached, and only a
    // correction that is not finite fails.
    for (std::size_t j = 0; j < inner.columns.size(); ++j)
      if (inner.columns[j].status == PcgStatus::breakdown && !steps.finite(static_cast<Eigen::Index>(j)))
        fail(static_cast<Eigen::Index>(j),
             "breakdown in refinement pass " + std::to_string(pass + 1) + ": " + column_status(inner.columns[j]));
    out.iterations += inner.iterations;
    out.products += inner.spmm_count;
    out.column_products += inner.spmm_columns;
    ++out.corrections;
  }
  return out;
}

// The host's steps: R and dx in the spaces given, K products on the host's threads (solvers/refinement.hpp).
struct HostSteps {
  FrameSolver& solver;
  const FrameSolver::HostMatrix& K;
  const Eigen::Ref<const OpenclPcgBackend::HostBlock>& B;
  Eigen::Ref<OpenclPcgBackend::HostBlock> X;
  Space::BlockMap R, dx;

  std::vector<double> residual() { return residual_into(K, B, X, R); }
  void undo(const std::vector<Eigen::Index>& worse, const std::vector<unsigned char>& finished) {
    undo_corrections(K, dx, worse, finished, X, R);
  }
  std::size_t moved_bytes = 0;

  PcgResult correct(const PcgOptions& options) {
    // R goes up and dx comes down, in the solver's precision.
    moved_bytes += 2 * static_cast<std::size_t>(R.size()) *
                   (solver.backend().precision() == Precision::f64 ? sizeof(double) : sizeof(float));
    const PcgResult inner = solver.solve(R, dx, options);
    parallel_rows(X.rows(), X.cols(), host_threads(), [&](Eigen::Index begin, Eigen::Index end, int) {
      X.middleRows(begin, end - begin) += dx.middleRows(begin, end - begin);
    });
    return inner;
  }
  bool finite(Eigen::Index j) const { return dx.col(j).allFinite(); }
};

// The device's steps: every block in double on the resident backend, only column norms read back.
struct ResidentSteps {
  FrameSolver& solver;
  OpenclPcgBackend& r64;
  const OpenclPcgBackend::Block& B;
  OpenclPcgBackend::Block& X;
  OpenclPcgBackend::Block R, dx;
  std::vector<double> dx_norms;  // of the last correction, once asked

  std::vector<double> norms(const OpenclPcgBackend::Block& Y) {
    std::vector<double> out;
    r64.dots(Y, Y, out, OpenclPcgBackend::Mask(static_cast<std::size_t>(Y.cols), 1));
    for (double& v : out) v = std::sqrt(v);
    return out;
  }
  std::vector<double> residual() {
    r64.residual(solver.resident_K(), B, X, R);
    return norms(R);
  }
  void undo(const std::vector<Eigen::Index>& worse, const std::vector<unsigned char>& finished) {
    const std::size_t m = finished.size();
    if (!worse.empty()) {
      OpenclPcgBackend::Mask mask(m, 0);
      for (const Eigen::Index j : worse) mask[static_cast<std::size_t>(j)] = 1;
      r64.axpy_columns(OpenclPcgBackend::Columns(m, -1.0), dx, X, mask);
      r64.residual_columns(solver.resident_K(), B, X, R, mask);
    }
    if (std::find(finished.begin(), finished.end(), 1) != finished.end()) r64.zero_columns(R, finished);
  }
  PcgResult correct(const PcgOptions& options) {
    dx_norms.clear();
    return solver.correct(R, dx, X, options);
  }
  bool finite(Eigen::Index j) {
    if (dx_norms.empty()) dx_norms = norms(dx);
    return std::isfinite(dx_norms[static_cast<std::size_t>(j)]);
  }
};

}  // namespace

Refinement refine(FrameSolver& solver, const FrameSolver::HostMatrix& K,
                  const Eigen::Ref<const OpenclPcgBackend::HostBlock>& B, Eigen::Ref<OpenclPcgBackend::HostBlock> X,
                  const PcgOptions& options, double tolerance, Space& r_space, Space& dx_space,
                  const std::function<void(Eigen::Index, const std::string&)>& fail) {
  const Eigen::Index n = B.rows(), m = B.cols();
  // dx: the last correction (none yet), which undoing a column subtracts again.
  HostSteps steps{solver, K, B, X, r_space.block(n, m), dx_space.block(n, m)};
  steps.dx.setZero();
  Refinement out = refine_passes(solver, column_norms(B), options, tolerance, steps, fail);
  out.moved_bytes = steps.moved_bytes;
  return out;
}

Refinement refine_resident(FrameSolver& solver, const OpenclPcgBackend::Block& B, OpenclPcgBackend::Block& X,
                           const PcgOptions& options, double tolerance,
                           const std::function<void(Eigen::Index, const std::string&)>& fail) {
  OpenclPcgBackend& r64 = solver.resident();
  ResidentSteps steps{solver, r64, B, X, r64.scratch_block(B.rows, B.cols), r64.make_block(B.rows, B.cols), {}};
  return refine_passes(solver, steps.norms(B), options, tolerance, steps, fail);
}

}  // namespace morphcl
