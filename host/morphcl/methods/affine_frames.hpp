#pragma once
// Applying one affine matrix per frame to every vertex: the kernel apply_affine_frames and its reference.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "morphcl/methods/affine_math.hpp"
#include "morphcl/runtime/backend.hpp"
#include "morphcl/frames.hpp"

namespace morphcl {

/// Frame f, vertex i: v_f,i = M_f[:, 0:dim] source_i + M_f[:, dim] + ts[f] * residual_i.
///   source, residual  #V by dim
///   matrices          #frames of dim by (dim + 1)
///   ts                #frames
/// Returns #frames by #V by dim values, row-major, in double.
std::vector<double> apply_affine_reference(const Eigen::MatrixXd& source, const Eigen::MatrixXd& residual,
                                           const std::vector<Eigen::MatrixXd>& matrices, const std::vector<double>& ts);

class DeviceAffine {
 public:
  /// Uploads source and residual (#V by dim) once; frames come in blocks of at most block_frames() of n_frames.
  DeviceAffine(const Device& device, Precision precision, const Eigen::MatrixXd& source,
               const Eigen::MatrixXd& residual, int n_frames, int max_block_frames = 0);
  ~DeviceAffine();
  DeviceAffine(const DeviceAffine&) = delete;
  DeviceAffine& operator=(const DeviceAffine&) = delete;

  int block_frames() const;
  /// Computes frames [first, first + matrices.size()); waits and returns the kernel's seconds.
  double compute(int first, const std::vector<Eigen::MatrixXd>& matrices, const std::vector<double>& ts);
  /// Maps the block computed last, hands it to sink, unmaps.
  void deliver(const FrameSink& sink);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};


/// Every frame of an affine morph (one per t in ts) on `backend`, block by block, in order: the host makes
/// affine_frame_matrix(plan, t) per frame, the device (or apply_affine_reference) applies it to every vertex.
///   @param[in] V0  #V by dim, the source the plan was made from
void affine(const Backend& backend, const AffinePlan& plan, const Eigen::MatrixXd& V0, const std::vector<double>& ts,
            const FrameSink& sink);

}  // namespace morphcl
