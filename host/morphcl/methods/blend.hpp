#pragma once
// n-way linear blending of corresponding shapes (eq. 4.1) with per-vertex transition states.
#include <memory>
#include <vector>

#include "morphcl/runtime/backend.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/shape.hpp"

namespace morphcl {

/// Frame f is V_f = sum_k weights(f, k) * shapes[k] (eq. 4.1, used as written: weights that do not sum to 1
/// scale the result about the origin, and weights outside [0, 1] extrapolate).
/// With a mask, vertex i blends between the source and that frame: V_f,i = S_0,i + m_i (sum_k w_fk S_k,i - S_0,i),
/// i.e. its weights are m_i w_f + (1 - m_i) e_0 (for two shapes, t_i = m_i t).
/// With vertex_weights (the full transition state), vertex i of frame f has its own weights; weights and mask
/// are then ignored.
struct BlendProblem {
  std::vector<Eigen::MatrixXd> shapes;  ///< #shapes (>= 2) of #V by dim
  Eigen::MatrixXd weights;              ///< #frames by #shapes
  Eigen::VectorXd mask;                 ///< #V transition factors in [0, 1], or empty
  Eigen::MatrixXd vertex_weights;       ///< (#frames * #V) by #shapes, row f * #V + i; or empty

  int n_shapes() const { return static_cast<int>(shapes.size()); }
  int n_vertices() const { return shapes.empty() ? 0 : static_cast<int>(shapes[0].rows()); }
  int dim() const { return shapes.empty() ? 0 : static_cast<int>(shapes[0].cols()); }
  int n_frames() const;
  bool per_vertex() const { return vertex_weights.size() > 0; }
};

/// #frames by 2 weights (1 - t, t) with t = f / (n_frames - 1); a single frame has t = 0.
Eigen::MatrixXd two_shape_weights(int n_frames);

/// Throws Error(data) when sizes disagree or values are not finite; Error(usage) when there is nothing to do.
void validate(const BlendProblem& problem);

/// The reference, in double: frames [first, first + count) as count by #V by dim values, row-major.
std::vector<double> blend_reference(const BlendProblem& problem, int first, int count);

/// The blend on an OpenCL device: inputs uploaded once, frames computed a block at a time into one output buffer
/// that leaves the device by mapping.
class DeviceBlend {
 public:
  /// `problem` must outlive this object. max_block_frames = 0 sizes the block to the device's memory (at most
  /// kMaxBlockBytes, 16 MiB, of frames).
  DeviceBlend(const Device& device, Precision precision, const BlendProblem& problem, int max_block_frames = 0);
  ~DeviceBlend();
  DeviceBlend(const DeviceBlend&) = delete;
  DeviceBlend& operator=(const DeviceBlend&) = delete;

  int block_frames() const;
  /// Computes frames [first, first + count), count <= block_frames(); waits and returns the kernel's seconds.
  double compute(int first, int count);
  /// Maps the block computed last, hands it to sink, unmaps.
  void deliver(const FrameSink& sink);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Every frame of the problem on `backend`, block by block, in order.
void blend(const Backend& backend, const BlendProblem& problem, const FrameSink& sink);

}  // namespace morphcl
