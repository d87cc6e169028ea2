// The shared frame solver of the differential and ARAP device solves (see frame_solve.hpp).
#include "methods/frame_solve.hpp"

#include <cmath>

#include "morphcl/parallel_rows.hpp"
#include "runtime/cl_runtime.hpp"

namespace morphcl {

namespace {

// S = diag(K)^-1/2 (1 where a diagonal entry is not positive: batched_pcg reports that matrix as not SPD).
Eigen::VectorXd equilibration(const FrameSolver::HostMatrix& K) {
  Eigen::VectorXd s = K.diagonal();
  for (Eigen::Index i = 0; i < s.size(); ++i) s(i) = s(i) > 0 && std::isfinite(s(i)) ? 1 / std::sqrt(s(i)) : 1.0;
  return s;
}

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
                         Preconditioner preconditioner, int projection_vectors, bool equilibrate)
    : device_(device), host_K_(K) {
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
  backend_ = std::make_unique<OpenclPcgBackend>(device_, precision);
  K_ = backend_->upload_matrix(system());
  if (hierarchy_) amg_ = std::make_unique<AmgPreconditioner<OpenclPcgBackend>>(*backend_, *hierarchy_);
}

bool FrameSolver::promote() {
  if (promoted_ || backend_->precision() == Precision::f64 || !device_.info().fp64) return false;
  upload(Precision::f64);
  promoted_ = true;
  return true;
}

PcgResult FrameSolver::solve(const Eigen::Ref<const HostBlock>& B, Eigen::Ref<HostBlock> X,
                             const PcgOptions& options) {
  const bool scaled = scale_.size() > 0;
  // Scaled as they are converted: no host block of their own.
  const auto b = scaled ? backend_->upload_block(B, scale_) : backend_->upload_block(B);
  auto x = options.zero_start ? backend_->make_block(X.rows(), X.cols())
           : scaled  ? backend_->upload_block(X, inverse_scale_)
                     : backend_->upload_block(X);
  const PcgResult result =
      amg_ ? batched_pcg(*backend_, K_, b, x, options, amg_.get()) : batched_pcg(*backend_, K_, b, x, options);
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
  return amg_ ? batched_pcg(*backend_, K_, B, X, options, amg_.get()) : batched_pcg(*backend_, K_, B, X, options);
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

}  // namespace morphcl
