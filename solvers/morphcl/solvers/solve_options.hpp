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

/// Where a device run keeps a pass's blocks (right-hand sides, starts, solutions, the float refinement's residuals
/// and corrections) between its solves.
enum class Residency {
  automatic,  ///< on the device where it has fp64 and is not a CPU device (nothing crosses the bus but the
              ///< solutions), on the host otherwise (measured: PERFORMANCE.md)
  host,       ///< on the host, in double: the blocks go up and down around every solve, the residuals formed there
  device,     ///< on the device, in double: needs fp64 (Error(unavailable) otherwise)
};

/// The residency called `name` ("auto", "host" or "device"); Error(usage) for any other name.
inline Residency residency_named(const std::string& name) {
  if (name == "auto") return Residency::automatic;
  if (name == "host") return Residency::host;
  if (name == "device") return Residency::device;
  throw Error(Exit::usage, "blocks '" + name + "': expected auto, host or device");
}

/// Basis vectors the projection warm start keeps at most (projection.hpp).
constexpr int kProjectionVectors = 96;

/// The basis a run of `frames` frames of `dim` coordinates can fill: no more vectors than the columns it solves
/// (the basis's storage is sized by it: 2 #n by 96 doubles, 1.5 GB at 10^6 rows, for a run that may learn 24).
inline int projection_capacity(int frames, int dim) {
  const long columns = static_cast<long>(frames) * dim;
  return static_cast<int>(columns < kProjectionVectors ? columns : kProjectionVectors);
}

}  // namespace morphcl
