#pragma once
// A shape: vertex coordinates plus the structure that every corresponding shape shares.
#include <Eigen/Core>
#include <string>

namespace morphcl {

struct Shape {
  /// #V by dim (2 for polygons, 3 for meshes) vertex positions; row i is vertex i of every corresponding shape.
  Eigen::MatrixXd V;
  /// #F by 3 triangle vertex indices (0-based); 0 rows for a 2-D polygon, whose edges are (i, i+1 mod #V), and
  /// for a skeleton.
  Eigen::MatrixXi F;
  /// #E by 2 segment vertex indices (0-based) of a skeleton or an open curve (a graph of line segments, 2-D or 3-D,
  /// from OBJ 'l' elements); 0 rows for meshes and polygons.
  Eigen::MatrixXi E;
  /// #T by 4 tetrahedron vertex indices (0-based) of a tetrahedral mesh (a volume; 3-D only); 0 rows otherwise. A
  /// tetrahedral mesh has no faces and no segments: its boundary surface is derived where one is needed
  /// (boundary_faces in methods/info.hpp).
  Eigen::MatrixXi T;
  /// Where the shape came from (a path, or "<built-in ...>"), for messages.
  std::string source;

  int n_vertices() const { return static_cast<int>(V.rows()); }
  int n_faces() const { return static_cast<int>(F.rows()); }
  int dim() const { return static_cast<int>(V.cols()); }
  int n_segments() const { return static_cast<int>(E.rows()); }
  int n_tets() const { return static_cast<int>(T.rows()); }
  /// A closed 2-D polygon: two columns and no segment list.
  bool is_polygon() const { return V.cols() == 2 && E.rows() == 0 && T.rows() == 0; }
  /// A skeleton or open curve: segments instead of faces.
  bool is_skeleton() const { return E.rows() > 0; }
  /// A tetrahedral mesh: tetrahedra instead of faces.
  bool is_tet_mesh() const { return T.rows() > 0; }
};

}  // namespace morphcl
