#pragma once
// The command line's previews: meshes through the library's rasterizer, 2-D polygons drawn with cairo (which only
// the command line links).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "morphcl/shape.hpp"

namespace morphcl {

/// Writes a contact sheet PNG of the chosen frames (each #V by dim; frame_indices are their 0-based numbers in the
/// run) to path, via <path>.part: a mesh (dim 3) by write_preview, a polygon (dim 2) with cairo: each tile one
/// frame, filled light and outlined, through one view fitted to every frame so the frames compare.
void write_cli_preview(const std::string& path, const Shape& topology, const std::vector<int>& frame_indices,
                       const std::vector<Eigen::MatrixXd>& frames);

}  // namespace morphcl
