#pragma once
// What the frame solves of the differential and ARAP methods share in their options.

namespace morphcl {

/// The preconditioner of the batched PCG.
enum class Preconditioner {
  amg,     ///< smoothed-aggregation algebraic multigrid, one V-cycle (amg.hpp): iterations independent of the mesh
  jacobi,  ///< the inverse diagonal: iterations grow with the mesh, and explode with few anchors
};

/// Basis vectors the projection warm start keeps at most (projection.hpp).
constexpr int kProjectionVectors = 96;

}  // namespace morphcl
