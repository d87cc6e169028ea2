#pragma once
// As-rigid-as-possible interpolation of corresponding triangulations (Alexa, Cohen-Or and Levin 2000): every
// triangle's affine map is split into a rotation and a stretch, the two are interpolated apart with rotation angles
// made consistent across neighbouring triangles, and each frame is the vertex set whose own per-triangle maps come
// closest to the interpolated ones, sum_T area_T |B_T(V) - A_T(t)|_F^2, with the translation fixed.
//
// The 3-D construction. A triangle alone does not fix a 3 by 3 map; the target map of triangle T is
//   A_T = [e1' e2' n'] [e1 e2 n]^-1,
// e1 = p1 - p0, e2 = p2 - p0 its source edges, n = e1 x e2 / |e1 x e2| its unit normal, and likewise for the
// target: the normal goes to the normal, unscaled. det A_T = area'/area > 0, so a 3-D triangle map is never a
// reflection. The map the unknown vertices define is B_T(V) = [v1 - v0, v2 - v0] [e1 e2]^+ (the gradient of the
// piecewise-linear map), which sends n to 0; since B_T n = 0 the normal column adds only a constant
// |A_T(t) n|^2 to the energy, so the minimiser depends on A_T(t)'s action within the source triangle's plane,
// while the third column still decides A_T's polar rotation (how the triangle turns out of its plane).
// In 2-D (shapes with two columns, or both with every z exactly 0) A_T = [e1' e2'] [e1 e2]^-1 is 2 by 2.
//
// Tetrahedral meshes (Shape::T). A tetrahedron fixes its map exactly, A_T = [e1' e2' e3'] [e1 e2 e3]^-1 (no normal
// column), B_T(V) = V_T^T G_T with G_T the 4 by 3 gradients of its hat functions, the weights are volumes, and
// rotation angles propagate over shared triangles (then shared vertices) as triangles' do over shared edges. The
// system is the same K x_c = b_c, K now the volumetric stiffness (linear finite elements), solved by the same
// kernels and solvers; a tetrahedron that B turns inside out (det A_T < 0) is refused.
//
// The system. B_T(V) = V_T^T G_T with G_T the 3 by dim gradients of T's hat functions, so the normal equations
// are K x_c = b_c per coordinate c with K = sum_T area_T G_T G_T^T (the cotangent Laplacian, independent of t)
// and b_k = sum over the triangles T at vertex k (corner j) of A_T(t) g_Tj, g_Tj = area_T G_T(j, :)^T. One vertex
// per connected component is pinned at 0 (K is singular by the translations), the rest is solved, and every
// component is then translated into place: its vertex centroid on the linear path (1 - t) c0 + t c1 (the default),
// or, for the component of --anchor vertex:K, vertex K on (1 - t) a_K + t b_K.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <string>
#include <vector>

#include "morphcl/runtime/backend.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/shape.hpp"
#include "morphcl/solvers/solve_options.hpp"

namespace morphcl {

struct ArapOptions {
  /// The triangle whose rotation angle seeds the propagation; -1 chooses the largest-area triangle. Parts of the
  /// mesh not joined to it by edges or vertices get their own largest-area seed.
  int seed_face = -1;
  /// Full turns added to every seed's rotation angle, as in AffineOptions::turns (rotation_angle).
  int turns = 0;
  /// What places each frame: Anchor::centroid (every connected component's vertex centroid moves linearly) or
  /// Anchor::vertex (anchor_vertex moves linearly, and places its component; the others by their centroids).
  Anchor anchor = Anchor::centroid;
  int anchor_vertex = 0;
};

/// Everything a frame needs, computed once in double.
struct ArapPlan {
  int n_vertices = 0;      ///< #V
  int dim = 0;             ///< 2 (in the plane) or 3: the dimension of the triangle maps and the solve
  int output_dim = 0;      ///< the inputs' columns (3 for a planar OBJ: frames keep z = 0)
  Eigen::MatrixXd V0, V1;  ///< #V by dim source and target
  /// #F by 3 triangles, or (a tetrahedral mesh) #F by 4 tetrahedra: the elements, each with its own map; "face"
  /// below means element
  Eigen::MatrixXi F;
  Eigen::VectorXd area;    ///< #F source triangle areas, or tetrahedron volumes (> 0)
  /// #F by dim*dim row-major target maps A_T (see the header comment for the 3-D construction)
  Eigen::MatrixXd A;
  /// #F by dim*dim row-major symmetric stretches S_T of A_T = R_T S_T (polar_svd)
  Eigen::MatrixXd S;
  /// #F rotation angles of R_T with their 2 pi branch made consistent across neighbours (may exceed pi):
  /// 2-D, about +z; 3-D, about axis.row(T)
  Eigen::VectorXd angle;
  Eigen::MatrixXd axis;  ///< #F by 3 unit rotation axes (3-D); 0 rows in 2-D
  /// #F by corners*dim: g_Tj = area_T * (gradient of T's hat function j), entry (T, j*dim + d)
  Eigen::MatrixXd G;
  std::vector<int> seeds;     ///< the seed triangle of each separately seeded part, the first one options.seed_face
  Eigen::VectorXi component;  ///< #V connected component ids (of the faces' edge graph; see connected_components)
  std::vector<int> pins;      ///< #components: the vertex pinned at 0 in each component's solve
  Eigen::MatrixXd c0, c1;     ///< #components by dim vertex centroids of each component in V0 and V1
  std::vector<int> free;      ///< #free unknown vertices, ascending (every vertex but the pins)
  Eigen::VectorXi slot;       ///< #V: index into free, -1 for a pin
  /// #free by #free SPD system sum_T area_T G_T G_T^T restricted to the free vertices
  Eigen::SparseMatrix<double, Eigen::RowMajor> K;
  /// The corners at each free vertex, for a gather without atomics: free vertex r's corners are
  /// [corner_ptr[r], corner_ptr[r + 1]); corner k is corner corner_local[k] of triangle corner_face[k].
  std::vector<int> corner_ptr, corner_face, corner_local;
  Anchor anchor = Anchor::centroid;
  int anchor_vertex = 0;

  int n_faces() const { return static_cast<int>(F.rows()); }
  int corners() const { return static_cast<int>(F.cols()); }  ///< 3 (triangles) or 4 (tetrahedra)
  bool volume() const { return F.cols() == 4; }              ///< a tetrahedral mesh
  int n_free() const { return static_cast<int>(free.size()); }
  int n_components() const { return static_cast<int>(pins.size()); }
};

/// Builds the plan. A, B: corresponding triangulations (same #V by dim, the same #F by 3 faces, dim 2 or 3), or
/// corresponding tetrahedral meshes (the same #T by 4 tetrahedra, 3-D; degenerate and inverted tetrahedra are
/// refused like degenerate and mirrored triangles, named up to 5).
/// Throws Error(Exit::data) for shapes that differ in size or faces, NaN/Inf, no faces (a polygon is not a
/// triangulation), face indices out of range, degenerate triangles (a repeated corner, or |e1 x e2| <= 1e-12 times
/// the longest edge squared, in A or B: names up to 5 of them), and in 2-D triangles that B mirrors (det A_T <= 0:
/// names up to 5); Error(Exit::usage) for a seed face or anchor vertex out of range.
ArapPlan make_arap_plan(const Shape& A, const Shape& B, const ArapOptions& options = {});

/// A_T(t) = R_T(t) ((1 - t) I + t S_T), R_T(t) the rotation by t * angle(T) (about axis(T) in 3-D): dim by dim.
Eigen::MatrixXd arap_element_map(const ArapPlan& plan, int face, double t);

/// The right-hand side of frame t: #free by dim, row r = sum of A_T(t) g_Tj over the corners of free vertex r.
Eigen::MatrixXd arap_rhs(const ArapPlan& plan, double t);

/// Frame t from the free vertices' solution (pins at 0): #V by output_dim, every component translated into place.
///   @param[in] free_positions  #free by dim
Eigen::MatrixXd arap_place(const ArapPlan& plan, const Eigen::MatrixXd& free_positions, double t);
/// arap_place into the caller's memory, the same arithmetic: X holds #V by dim positions in vertex order, row-major,
/// the pins' rows 0 (free vertex r's row is plan.free[r]); out gets #V by output_dim, row-major (z = 0 for a planar
/// run of 3-D inputs).
void arap_place_into(const ArapPlan& plan, const double* X, double t, double* out);

/// The reference, in double: K factored once (Eigen::SimplicialLDLT), every frame's dim columns back-substituted.
///   @return #ts by #V by output_dim values, row-major
/// Throws Error(software) if the factorisation fails, Error(data) for a t that is not finite.
std::vector<double> arap_frames_reference(const ArapPlan& plan, const std::vector<double>& ts);

/// Where a device solve starts.
enum class ArapWarmStart {
  linear,      ///< every frame from the linear blend of its free vertices (relative to the pins)
  neighbours,  ///< every other frame (and each block's last) from its linear blend first, then each frame between
               ///< two solved ones from its linear blend plus the mean of its neighbours' departures from theirs
               ///< (two passes)
  projection,  ///< the first and last frame, then the frames halfway between solved ones, each from its linear
               ///< blend plus the K-orthogonal projection of the rest onto every frame solved so far (the default)
};

/// The warm start called `name` ("projection", "neighbours" or "linear", as the command line and the Python module
/// spell them); Error(usage) for any other name.
ArapWarmStart arap_warm_start_named(const std::string& name);

/// What a device run did and where its time went.
struct ArapSolveStats {
  int columns = 0;     ///< #frames * dim right-hand sides
  int iterations = 0;  ///< PCG iterations run one after another (the slowest column's, summed over passes)
  /// of those, the second pass's (ArapWarmStart::neighbours: the frames between solved ones, corrections included)
  int second_pass_iterations = 0;
  long products = 0;   ///< block matrix products
  long column_products = 0;  ///< the columns those products multiplied (converged ones skipped): the work done
  /// largest relative residual |b - K x| / |b|: the solver's in double, recomputed in double on the host in float
  double worst_residual = 0;
  int refinements = 0;       ///< float correction passes (see arap), over every pass and block of frames
  double rhs_seconds = 0;    ///< the right-hand-side kernels: the faces' turns and the gather (device event time)
  double solve_seconds = 0;  ///< the batched PCG (wall clock, uploads of the blocks included)
  double place_seconds = 0;  ///< placing the frames on the host and handing them to the sink
  std::string solver;        ///< the preconditioner: "Jacobi", or the AMG hierarchy's levels and setup
  int promoted = 0;          ///< float solves whose corrections went on in double (float stopped gaining)
  int passes = 0;            ///< solves of frames one after another (the warm start's passes, over every block)
  int widest_pass = 0;       ///< the most frames one pass solved together
  bool resident = false;     ///< the passes' blocks stayed on the device, in double (Residency)
  /// Bytes the solves moved between host and device memory, counted from the blocks: right-hand sides and starts
  /// read back, blocks uploaded for solves, residuals up and corrections down, solutions read back, the basis's
  /// copy (not the inputs, made once, nor the per-column numbers).
  std::size_t moved_bytes = 0;
};

/// Every frame (one per t in ts) on `backend`, in order. On a device, kernels/arap.cl assembles every frame's
/// right-hand side and its linear blend by a gather over the corners, with the free vertices renumbered by reverse
/// Cuthill–McKee (solvers/morphcl/reorder.hpp, so that the sparse product reads neighbours from cache), and the
/// batched PCG (solvers/; AMG-preconditioned unless `preconditioner` is jacobi) solves the frames' columns from
/// `warm_start` to a relative residual of `tolerance` (0: 1e-5 in float, 1e-10 in double); throws Error(software) naming the frame and coordinate of a
/// column that does not converge. With the default float tolerance the solve is a sequence of corrections refined
/// in double on the host: in float, K applied to positions rounds each row by about eps |K| |x| while b's interior
/// rows are O(h^2), so on fine meshes float CG stalls above 1e-5; starting from the warm start, the true residual
/// R = B - K X formed in double, K D = R solved on the device in float (a gain of 1e-3, or only what the column
/// furthest from 1e-5 needs), X += D, up to five times, until every column's true relative residual is within 1e-5. The
/// reference backend runs arap_frames_reference. Error(usage) for no frames, Error(data) for a t not finite.
void arap(const Backend& backend, const ArapPlan& plan, const std::vector<double>& ts, const FrameSink& sink,
          ArapSolveStats* stats = nullptr, double tolerance = 0,
          ArapWarmStart warm_start = ArapWarmStart::projection, Preconditioner preconditioner = Preconditioner::amg,
          Residency residency = Residency::automatic);

}  // namespace morphcl
