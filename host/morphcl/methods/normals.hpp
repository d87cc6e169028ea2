#pragma once
// Per-frame area-weighted vertex normals, recomputed for every frame on a device (kernels/normals.cl) or by
// the Eigen reference.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "morphcl/runtime/backend.hpp"
#include "morphcl/frames.hpp"

namespace morphcl {

/// The reference, in double: n_i = s_i / |s_i| with s_i = sum over the faces (a, b, c) around vertex i, in face order,
/// of (V_b - V_a) x (V_c - V_a) (twice the face's area times its unit normal); n_i = 0 where s_i = 0.
///   @param[in] V  #V by 3 vertex positions
///   @param[in] F  #F by 3 vertex indices
///   @return #V by 3 unit (or zero) normals
Eigen::MatrixXd vertex_normals_reference(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

/// The reference for every frame of a block (3-D): block.n_frames by #V by 3 values, row-major.
std::vector<double> vertex_normals_reference(const FrameBlock& block, const Eigen::MatrixXi& F);

/// How a device lays out the work: `automatic` takes `vector_of_frames` on CPU devices and `frame_per_item` elsewhere.
enum class NormalsKernel { automatic, frame_per_item, vector_of_frames };

/// Normals for blocks of frames on a backend: a device computes them in its precision, gathering over a vertex ->
/// face list (no atomics), with one work-item per (frame, vertex) or, on CPU devices, per (vertex, vector of
/// frames) over positions transposed on the device; the reference backend uses vertex_normals_reference. The
/// normals come in the block's precision.
class FrameNormals {
 public:
  /// F: #F by 3 indices in [0, n_vertices) (Error(data) otherwise).
  FrameNormals(const Backend& backend, const Eigen::MatrixXi& F, int n_vertices,
               NormalsKernel kernel = NormalsKernel::automatic);
  ~FrameNormals();
  FrameNormals(const FrameNormals&) = delete;
  FrameNormals& operator=(const FrameNormals&) = delete;

  /// `block` (3-D, n_vertices) with normals_f32 or normals_f64 set; they stay valid until the next call.
  FrameBlock add_normals(const FrameBlock& block);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace morphcl
