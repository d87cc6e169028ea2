#pragma once
// Intrinsic interpolation of closed 2-D polygons (section 4.2, after Sederberg et al. 1993): edge lengths and
// edge headings are interpolated, and the polygon is closed by the smallest weighted change of the edge lengths.
// Open 2-D polylines (IntrinsicOptions::open) interpolate the same way with nothing to close: every edge keeps its
// interpolated length, and the walk from vertex 0 is placed by its anchor.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "morphcl/runtime/backend.hpp"
#include "morphcl/frames.hpp"

namespace morphcl {

struct IntrinsicOptions {
  Anchor anchor = Anchor::centroid;
  int anchor_vertex = 0;
  /// An open polyline (edges i to i + 1 for i < n - 1, none from the last vertex back to the first), which needs
  /// no closure, may cross itself and has no orientation to match; at least 2 vertices.
  bool open = false;
};

/// Everything a frame needs, computed once in double. Edge i runs from vertex i to vertex i + 1 (mod n); an open
/// polyline has no edge n - 1.
struct IntrinsicPlan {
  int n = 0;                   ///< vertices, >= 3 (closed) or >= 2 (open)
  bool open = false;           ///< an open polyline: n - 1 edges, nothing to close
  Eigen::VectorXd LP, LQ;      ///< n_edges() edge lengths of P and Q
  Eigen::VectorXd alphaP;      ///< n_edges() headings of P's edges: atan2 of edge 0, then accumulated signed exterior angles
  Eigen::VectorXd alphaQ;      ///< n_edges() headings of Q's edges, likewise, edge 0's taken within pi of P's
  /// n_edges() closure weights w_i = max(|LP_i - LQ_i|, L_tol)^2; 0 for an open polyline, whose closure system is
  /// then zero and its length changes S with it
  Eigen::VectorXd w;
  Eigen::RowVector2d anchorP, anchorQ;  ///< P's and Q's anchor points (centroid or vertex K)
  Anchor anchor = Anchor::centroid;
  int anchor_vertex = 0;

  int n_edges() const { return open ? n - 1 : n; }
};

/// Builds the plan. P, Q: #V by 2 closed polygons (the last vertex connects to the first), same #V >= 3.
/// Throws Error(Exit::data) naming the problem for: sizes that differ, fewer than 3 vertices, NaN/Inf, a repeated
/// vertex (a zero-length edge: names it), a self-intersecting polygon (names two crossing edges), and polygons of
/// opposite orientation (one clockwise, one counter-clockwise: mirror images whose correspondence would turn
/// inside out; reverse one of them and its correspondence). With options.open, P and Q are open polylines of the
/// same #V >= 2, and only sizes, NaN/Inf and zero-length edges are errors.
IntrinsicPlan make_intrinsic_plan(const Eigen::MatrixXd& P, const Eigen::MatrixXd& Q, const IntrinsicOptions& options = {});

/// The length changes S (n) that close the polygon of lengths L(t) and headings alpha(t), by eq. 4.15:
/// S_i = -1/2 w_i (lambda1 cos alpha_i + lambda2 sin alpha_i), (lambda1, lambda2) from the 2 by 2 system of the two
/// closure conditions; a singular system (all headings parallel) takes its least-squares (pseudo-inverse) solution.
Eigen::VectorXd closing_length_changes(const IntrinsicPlan& plan, double t);

/// The reference, in double: #ts by n by 2 values, row-major. Every sum along the polygon (the closure sums, the
/// vertex walk, the centroid) is compensated, so the frames are exact to double rounding at any vertex count.
std::vector<double> intrinsic_frames_reference(const IntrinsicPlan& plan, const std::vector<double>& ts);

/// Every frame on `backend`, block by block, in order (kernels/intrinsic.cl on a device, where the sums along
/// the polygon are compensated too and add no error that grows with the vertex count; what remains is each edge's
/// own rounding, see walk_tolerance in check.hpp).
/// work_group: work-items per frame on a device (kernels/intrinsic.cl's intrinsic_frames), a power of two; 0 chooses:
/// on CPU devices a vector of frames per work-item (intrinsic_frames_lanes) where the blocks have frames enough to
/// fill a vector on every core, else 1; on other devices up to 256 with at least 8 edges per work-item.
void intrinsic(const Backend& backend, const IntrinsicPlan& plan, const std::vector<double>& ts, const FrameSink& sink,
               int work_group = 0);

}  // namespace morphcl
