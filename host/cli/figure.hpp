#pragma once
// Pictures the command line draws with cairo (kept out of the library, which needs no drawing).
#include <ostream>
#include <string>
#include <vector>

namespace morphcl {

/// The chapter's Figure 4.4: one triangle taken to a rotated, stretched and sheared copy by (a) linear vertex
/// interpolation, (b) the SVD decomposition, (c) the same with 2 pi taken from its rotation, (d) the polar
/// decomposition (eq. 4.5); each row overlays the frames and plots the vertex paths. Writes <stem>.svg and
/// <stem>.png (each via <name>.part, renamed when complete) and returns their paths.
std::vector<std::string> write_triangle_figure(const std::string& stem);

/// Intrinsic interpolation (section 4.2) next to linear interpolation of the same pair: a bent arm that
/// straightens, frames overlaid from blue (t = 0) to red (t = 1). Writes <stem>.svg and <stem>.png.
std::vector<std::string> write_arm_figure(const std::string& stem);

}  // namespace morphcl
