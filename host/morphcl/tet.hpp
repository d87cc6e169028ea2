#pragma once
// Tetrahedral meshes: signed volumes, the boundary surface and the edge graph, shared by the readers, the methods
// and the previews.
#include <Eigen/Core>

namespace morphcl {

/// #T signed volumes det[b - a, c - a, d - a] / 6 of the tetrahedra (a b c d) of T (#T by 4) over V (#V by 3):
/// positive for a tetrahedron whose fourth vertex lies on the side of (a, b, c) that their right-hand turn points
/// to. Indices must be in range.
Eigen::VectorXd tet_volumes(const Eigen::MatrixXd& V, const Eigen::MatrixXi& T);

/// The boundary surface of T: every triangle that is a face of exactly one tetrahedron, #B by 3, ordered so that
/// its right-hand normal points out of that tetrahedron (for a positively oriented one), in the order of the
/// tetrahedra and their faces (opposite vertex 3, 2, 1, 0).
Eigen::MatrixXi boundary_faces(const Eigen::MatrixXi& T);

/// The distinct edges of T's tetrahedra (six per tetrahedron, shared ones once), #E by 2 with (i, j), i < j,
/// in increasing order.
Eigen::MatrixXi tet_edges(const Eigen::MatrixXi& T);

}  // namespace morphcl
