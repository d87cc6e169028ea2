#pragma once
// Shapes the program makes itself: for the demo, the tests and the benchmarks.
#include "shape.hpp"

namespace morphcl {

/// The unit icosphere: an icosahedron whose faces are split in four `subdivisions` times, vertices projected
/// onto the sphere: 10 * 4^s + 2 vertices, 20 * 4^s faces, counter-clockwise seen from outside.
Shape icosphere(int subdivisions);

/// A corresponding copy of `sphere`, deformed by smooth bumps, stretched, and rotated by `angle` radians about z.
Shape bumpy_copy(const Shape& sphere, double angle);

/// A corresponding copy squashed along z and widened along x.
Shape squashed_copy(const Shape& sphere);

}  // namespace morphcl
