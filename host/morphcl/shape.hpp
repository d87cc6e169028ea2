#pragma once
// A shape: vertex coordinates plus the structure that every corresponding shape shares.
#include <Eigen/Core>
#include <string>

namespace morphcl {

struct Shape {
  /// #V by dim (2 for polygons, 3 for meshes) vertex positions; row i is vertex i of every corresponding shape.
  Eigen::MatrixXd V;
  /// #F by 3 triangle vertex indices (0-based); 0 rows for a 2-D polygon, whose edges are (i, i+1 mod #V).
  Eigen::MatrixXi F;
  /// Where the shape came from (a path, or "<built-in ...>"), for messages.
  std::string source;

  int n_vertices() const { return static_cast<int>(V.rows()); }
  int n_faces() const { return static_cast<int>(F.rows()); }
  int dim() const { return static_cast<int>(V.cols()); }
  bool is_polygon() const { return V.cols() == 2; }
};

}  // namespace morphcl
