#pragma once
// The solver that the differential and ARAP device solves share: K (renumbered) on the device, the preconditioner
// (smoothed-aggregation AMG by default, or Jacobi), and the K-orthonormal basis of the frames solved so far whose
// projection starts every later frame (solvers/morphcl/projection.hpp).
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "morphcl/solvers/amg.hpp"
#include "morphcl/solvers/batched_pcg.hpp"
#include "morphcl/runtime/pcg_device.hpp"
#include "morphcl/solvers/projection.hpp"
#include "morphcl/solvers/solve_options.hpp"

namespace morphcl {

struct PooledBuffer;

/// Host memory that the passes of a run reuse: a pass's blocks are maps of its front, so passes no wider than the
/// widest so far touch no new pages (a fresh page costs about a microsecond), whatever the allocator does with
/// large blocks; and none is touched before a pass writes it. Made for a CPU device, the space is a mapped buffer
/// of the device's pool (Device::kept_bytes), which the next run on the device takes again with its pages in place
/// (a run's host blocks would otherwise come from fresh memory every run, and on a virtual machine that returns
/// freed memory to its host, at several times the cost of a fault); on other devices, host memory.
class Space {
 public:
  using BlockMap = Eigen::Map<OpenclPcgBackend::HostBlock>;
  Space() = default;
  explicit Space(const Device& device);
  Space(const Space&) = delete;
  Space& operator=(const Space&) = delete;
  ~Space();
  /// A rows by cols block over this space (uninitialised), which grows it if it is too small.
  BlockMap block(Eigen::Index rows, Eigen::Index cols) {
    return BlockMap(values(static_cast<std::size_t>(rows * cols)), rows, cols);
  }
  /// n values (uninitialised), growing the space if it is too small; what it held is kept unless it grows.
  double* values(std::size_t n) {
    if (n > size_ || !data_) grow(n);
    return data_;
  }

 private:
  void grow(std::size_t n);
  void unmap() noexcept;

  std::optional<Device> device_;  // a CPU device whose pool holds the space
  std::unique_ptr<double[]> host_;
  std::shared_ptr<PooledBuffer> buffer_;
  double* data_ = nullptr;
  std::size_t size_ = 0;
};

class FrameSolver {
 public:
  using HostBlock = OpenclPcgBackend::HostBlock;
  using HostMatrix = OpenclPcgBackend::HostMatrix;

  /// K: #n by #n SPD in the device numbering, kept by reference. projection_vectors = 0: no projection.
  /// equilibrate: the device solves S K S Y = S B with S = diag(K)^-1/2 and X = S Y, so that rows of very
  /// different scale (the cotangent weights of a tiny triangle) round alike in float; the tolerance then holds
  /// for ||S (B - K X)|| / ||S B||, which is for callers that check the true residual themselves.
  /// layout: of every backend the solver makes (automatic: the device's own; the tests run both on one device).
  FrameSolver(const Device& device, Precision precision, const HostMatrix& K, Preconditioner preconditioner,
              int projection_vectors, bool equilibrate = false,
              OpenclPcgBackend::Layout layout = OpenclPcgBackend::Layout::automatic);

  /// Readies the device memory of solves of up to `columns` columns (see OpenclPcgBackend::reserve_blocks): the
  /// first solve of a width then finds its blocks' pages touched already.
  void reserve(int columns);
  /// K X = B on the device from X (the start; zero, whatever X holds, with options.zero_start), to options; X
  /// becomes the solution.
  PcgResult solve(const Eigen::Ref<const HostBlock>& B, Eigen::Ref<HostBlock> X, const PcgOptions& options);
  /// The same for blocks already on the device (made by backend()); only for a solver without equilibration.
  PcgResult solve(const OpenclPcgBackend::Block& B, OpenclPcgBackend::Block& X, const PcgOptions& options);
  /// The start of frames with right-hand sides B from X, their linear blends, in place: X + W W^T (B - K X) once
  /// frames are known.
  void start(const Eigen::Ref<const HostBlock>& B, Eigen::Ref<HostBlock> X) const;
  /// Adds solved frames to the projection's basis.
  void learn(const Eigen::Ref<const HostBlock>& X);
  bool projects() const { return projection_.has_value(); }
  /// Goes on in double (a new backend, K and hierarchy on the same device) where the device has fp64 and the
  /// solver works in float; false otherwise.
  bool promote();
  bool promoted() const { return promoted_; }
  int basis_size() const { return projection_ ? projection_->size() : 0; }
  /// Bytes of the basis copied to the device for resident starts so far.
  std::size_t basis_bytes() const { return basis_bytes_; }
  /// "AMG: 3 levels (...)" or "Jacobi".
  std::string describe() const;
  OpenclPcgBackend& backend() { return *backend_; }

  // ---- Resident solves: a pass's blocks stay on the device, in double (Residency::device) ----

  /// The double backend of resident blocks: backend() itself where the solver works in double, else one of its
  /// own on the same device (made at the first call); Error(unavailable) without fp64.
  OpenclPcgBackend& resident();
  /// K in double on the device for resident blocks (unequilibrated), uploaded at the first call.
  const OpenclPcgBackend::Matrix& resident_K();
  /// start() on resident blocks: X += W W^T (B - K X) with the basis's copy on the device, which follows the host's.
  void start(const OpenclPcgBackend::Block& B, OpenclPcgBackend::Block& X);
  /// A correction of resident blocks: K D = R solved from zero in the solver's precision (equilibrated where the
  /// solver is), then dX = D and X += D in double on the device.
  PcgResult correct(const OpenclPcgBackend::Block& R, OpenclPcgBackend::Block& dX, OpenclPcgBackend::Block& X,
                    const PcgOptions& options);

 private:
  void upload(Precision precision);
  /// The batched PCG on the solver's backend, with its preconditioner, for blocks of that backend.
  PcgResult pcg(const OpenclPcgBackend::Block& B, OpenclPcgBackend::Block& X, const PcgOptions& options);
  // The resident path's double backend (when the solver works in float), K and S there, and the basis's copy.
  std::unique_ptr<OpenclPcgBackend> resident_;
  OpenclPcgBackend::Matrix resident_K_;
  bool resident_K_ready_ = false;
  OpenclPcgBackend::Vector resident_scale_;
  std::shared_ptr<PooledBuffer> device_basis_, device_k_basis_;
  int device_basis_size_ = 0;
  std::size_t basis_bytes_ = 0;

  Device device_;
  OpenclPcgBackend::Layout layout_;
  std::unique_ptr<OpenclPcgBackend> backend_;
  OpenclPcgBackend::Matrix K_;
  HostMatrix scaled_;  // S K S when equilibrating, else empty (the device solves host_K_ itself)
  const HostMatrix& system() const { return scale_.size() > 0 ? scaled_ : host_K_; }
  const HostMatrix& host_K_;
  Eigen::VectorXd scale_, inverse_scale_;  // S's diagonal and its inverse; empty without equilibration
  std::optional<AmgHierarchy> hierarchy_;
  std::unique_ptr<AmgPreconditioner<OpenclPcgBackend>> amg_;
  std::optional<KProjection> projection_;
  bool promoted_ = false;
};

/// What refine() did: per column its true relative residual ||B_j - K X_j|| / ||B_j|| in double (0 for a zero
/// column), and the work of its correction solves.
struct Refinement {
  std::vector<double> relative;
  int passes = 0;         ///< residuals formed after the start's
  int corrections = 0;    ///< correction solves
  bool promoted = false;  ///< the corrections went on in double (float had stopped gaining)
  int iterations = 0;     ///< over the correction solves, each solve's largest column count
  long products = 0, column_products = 0;
  std::size_t moved_bytes = 0;  ///< residuals up and corrections down between the host and the device
};

/// "converged after 7 iterations at a relative residual of 3.1e-06" (and the reason, where there is one).
std::string column_status(const PcgColumnResult& c);

/// Mixed-precision iterative refinement of K X = B (K the solver's system, on the host in double) from X, for a
/// solver that works in float: every pass forms the true residual R = B - K X in double, solves K D = R on the
/// device in float from zero, and adds D to X in double, until every column's true relative residual is within
/// `tolerance` or float stops gaining (see frame_solve.cpp for the passes' tolerances and limits); the caller
/// decides what a column left above the tolerance means. options: the correction solves' iteration limits and
/// stagnation window. r_space and dx_space hold R and D (#n by #m each). fail(j, what) must throw: it is called
/// for a column whose correction is not finite.
Refinement refine(FrameSolver& solver, const FrameSolver::HostMatrix& K,
                  const Eigen::Ref<const OpenclPcgBackend::HostBlock>& B, Eigen::Ref<OpenclPcgBackend::HostBlock> X,
                  const PcgOptions& options, double tolerance, Space& r_space, Space& dx_space,
                  const std::function<void(Eigen::Index, const std::string&)>& fail);

/// refine() on resident blocks (FrameSolver::resident()'s, #n by #m): B and X in double on the device, the
/// residuals, their norms and the corrections' sums formed there too, the corrections solved as refine()'s; only
/// per-column numbers cross to the host.
Refinement refine_resident(FrameSolver& solver, const OpenclPcgBackend::Block& B, OpenclPcgBackend::Block& X,
                           const PcgOptions& options, double tolerance,
                           const std::function<void(Eigen::Index, const std::string&)>& fail);

}  // namespace morphcl
