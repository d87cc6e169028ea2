#pragma once
// Shapes the program makes itself: for the demo, the tests and the benchmarks.
#include "morphcl/shape.hpp"

namespace morphcl {

/// The unit icosphere: an icosahedron whose faces are split in four `subdivisions` times, vertices projected
/// onto the sphere: 10 * 4^s + 2 vertices, 20 * 4^s faces, counter-clockwise seen from outside.
Shape icosphere(int subdivisions);

/// A corresponding copy of `sphere`, deformed by smooth bumps, stretched, and rotated by `angle` radians about z.
Shape bumpy_copy(const Shape& sphere, double angle);

/// A corresponding copy squashed along z and widened along x.
Shape squashed_copy(const Shape& sphere);

/// A closed 2-D polygon: the outline of an arm (a strip of width 0.12 along a unit-length centreline) bent at its
/// middle by `bend` radians, over `segments` centreline segments: 2 (segments + 1) vertices, counter-clockwise.
/// Every bend gives the same vertex count, so arms with different bends correspond.
Shape bent_arm(double bend, int segments);

/// A triangulated strip in the plane z = 0 (#V by 3, z = 0): width 0.12 along a unit-length centreline from the
/// origin, bent like bent_arm's centreline by `bend` radians about a joint over its middle 40%; (segments + 1) by
/// (across + 1) vertices, 2 segments across triangles, counter-clockwise. Strips with different bends correspond.
Shape bending_strip(double bend, int segments, int across);

/// A 3-D skeleton like a hand: a trunk of `segments` unit-length-total segments up the z axis, and three fingers
/// of `segments` segments each (length 0.6) from its top, spread 120 degrees apart and leaning out by 30 degrees,
/// each curled inwards by `curl` radians in all, spread evenly over its joints: (4 segments + 1) vertices,
/// 4 segments segments (trunk first, then each finger from its base). Skeletons with different curls correspond,
/// and every segment keeps its length.
Shape curling_hand(double curl, int segments);

/// A tetrahedral mesh of a bar: length 6 along x from the origin, a unit square cross-section centred on the x axis,
/// cut into nx by ny by nz cubes of 6 tetrahedra each (Kuhn's subdivision along every cube's main diagonal, so
/// neighbouring cubes share their faces' triangles): (nx + 1)(ny + 1)(nz + 1) vertices, 6 nx ny nz positively
/// oriented tetrahedra, cube-major. The cross-section at x turns about the x axis by twist * x / 6 radians.
/// Bars with different twists correspond; every nx, ny, nz >= 1 (Error(usage) otherwise).
Shape twisting_bar(double twist, int nx, int ny, int nz);

}  // namespace morphcl
