#pragma once
// What the frame solves of the differential and ARAP methods share in their options.
#include <string>

#include "morphcl/error.hpp"

namespace morphcl {

/// The preconditioner of the batched PCG.
enum class Preconditioner {
  amg,     ///< smoothed-aggregation algebraic multigrid, one V-cycle (amg.hpp): iterations independent of the mesh
  jacobi,  ///< the inverse diagonal: iterations grow with the mesh, and explode with few anchors
};

/// The preconditioner called `name` ("amg" or "jacobi", as the command line and the Python module spell them);
/// Error(usage) for any other name.
inline Preconditioner preconditioner_named(const std::string& name) {
  if (name == "amg") return Preconditioner::amg;
  if (name == "jacobi") return Preconditioner::jacobi;
  throw Error(Exit::usage, "preconditioner '" + name + "': expected amg or jacobi");
}

/// Basis vectors the projection warm start keeps at most (projection.hpp).
constexpr int kProjectionVectors = 96;

}  // namespace morphcl
