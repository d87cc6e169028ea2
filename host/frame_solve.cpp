// The shared frame solver of the differential and ARAP device solves (see frame_solve.hpp).
#include "frame_solve.hpp"

namespace morphcl {

FrameSolver::FrameSolver(const Device& device, Precision precision, const HostMatrix& K,
                         Preconditioner preconditioner, int projection_vectors)
    : backend_(device, precision), K_(backend_.upload_matrix(K)), host_K_(K) {
  if (preconditioner == Preconditioner::amg) {
    hierarchy_ = amg_setup(K);
    amg_ = std::make_unique<AmgPreconditioner<OpenclPcgBackend>>(backend_, *hierarchy_);
  }
  if (projection_vectors > 0) projection_.emplace(host_K_, projection_vectors);
}

PcgResult FrameSolver::solve(const HostBlock& B, HostBlock& X, const PcgOptions& options) {
  const auto b = backend_.upload_block(B);
  auto x = backend_.upload_block(X);
  const PcgResult result =
      amg_ ? batched_pcg(backend_, K_, b, x, options, amg_.get()) : batched_pcg(backend_, K_, b, x, options);
  X = backend_.download_block(x);
  return result;
}

FrameSolver::HostBlock FrameSolver::start(const HostBlock& B, const HostBlock& L) const {
  return projection_ ? projection_->guess(B, L) : L;
}

void FrameSolver::learn(const HostBlock& X) {
  if (projection_ && projection_->size() < projection_->capacity()) projection_->add(X);
}

std::string FrameSolver::describe() const {
  return hierarchy_ ? "AMG: " + hierarchy_->describe() : std::string("Jacobi");
}

}  // namespace morphcl
