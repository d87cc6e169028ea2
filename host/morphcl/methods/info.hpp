#pragma once
// What `morphcl info` reports: a shape's counts, extent and topology (components, boundary loops, defects),
// whether shapes correspond, and what a run of N frames will need in output files and device memory.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "morphcl/shape.hpp"

namespace morphcl {

struct ShapeInfo {
  std::string source;
  int n_vertices = 0, n_faces = 0, dim = 0;
  Eigen::VectorXd lo, hi;  ///< dim each: the bounding box (empty for a shape without vertices)
  /// Connected components of the face-edge graph (an isolated vertex is a component, as for the differential
  /// method's anchors); for a polygon, 1.
  int components = 0;
  int isolated_vertices = 0;  ///< vertices in no face (meshes)
  int n_edges = 0;            ///< distinct undirected edges (a polygon's #V)
  /// Edge count of each boundary loop (edges in exactly one face, chained along the faces' orientation), in
  /// the order of their lowest half-edge; a polygon is one loop of #V edges. An open chain (where orientations
  /// disagree) counts as a loop of its edges.
  std::vector<int> boundary_loops;
  /// Faces with a repeated vertex index or zero area (|e1 x e2| <= 1e-12 |e1| |e2|); for a polygon, vertices equal to
  /// their successor (a zero-length edge).
  std::vector<int> degenerate_faces;
  std::vector<std::pair<int, int>> duplicate_faces;     ///< (earlier, later): the same three vertices, any order
  std::vector<std::pair<int, int>> non_manifold_edges;  ///< (a, b), a < b: edges shared by more than two faces
  /// A skeleton's (Shape::E): its segments, the vertices at one segment (ends) and at three or more (branches),
  /// segments whose two vertices are one or lie at one point, and (earlier, later) segments joining the same
  /// two vertices, either way round. Components and isolated vertices are then those of the segment graph.
  bool skeleton = false;
  int n_segments = 0, end_vertices = 0, branch_vertices = 0;
  std::vector<int> degenerate_segments;
  std::vector<std::pair<int, int>> duplicate_segments;
  /// A tetrahedral mesh's (Shape::T): its tetrahedra, total volume (the sum of |signed volume|), the triangles of
  /// its boundary surface, tetrahedra with negative signed volume (inverted: tet_volumes), degenerate ones (an index
  /// out of range, a repeated vertex, or |volume| <= 1e-12 times the longest edge cubed), and (earlier, later) ones
  /// with the same four vertices. Components and isolated vertices are then those of the tetrahedra's edge graph,
  /// n_edges their distinct edges.
  bool tet_mesh = false;
  int n_tets = 0, n_boundary_faces = 0;
  double volume = 0;
  std::vector<int> inverted_tets, degenerate_tets;
  std::vector<std::pair<int, int>> duplicate_tets;
};

/// Analyses one shape; never throws on a malformed topology (indices out of range are reported as degenerate).
ShapeInfo analyze_shape(const Shape& shape);

/// Why shapes do not correspond, one line per difference against shapes[0] (dimension, vertex count, face count,
/// the first differing face and how many differ); empty when they correspond.
std::vector<std::string> correspondence_differences(const std::vector<Shape>& shapes);

/// What a run of n_frames needs.
struct RunEstimate {
  int n_frames = 0;
  /// (format, bytes) of all the output files in float precision, without normals: exact for npy, ply, pc2 and
  /// mdd; an upper bound for the text formats (obj, off, txt, vtu, msh: numbers written %.9g, at most 15 characters)
  /// and for glb (its binary chunk exact, its JSON bounded); a glb past 4 GiB is one the writer refuses.
  std::vector<std::pair<std::string, std::uint64_t>> output_bytes;
  struct Device {
    std::string precision;          ///< "float" or "double"
    int block_frames = 0;           ///< frames per block (at most 16 MiB of frames; a device may allow fewer)
    std::uint64_t block_bytes = 0;  ///< the block's frame buffer
    std::uint64_t input_bytes = 0;  ///< the shapes and per-block weights of a two-shape run
  };
  std::vector<Device> device;  ///< float, then double
};

/// The estimate for topology (a shape of the run) and n_frames >= 1, with n_shapes input shapes.
RunEstimate estimate_run(const Shape& topology, int n_shapes, int n_frames);

}  // namespace morphcl
