#pragma once
// Local morphing by interpolating differential (Laplacian) coordinates (section 4.3): every vertex has its own
// transition state, the differential coordinates of the two shapes are interpolated per vertex, and each frame is
// reconstructed from them with anchored vertices following their linear paths.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "morphcl/runtime/backend.hpp"
#include "morphcl/methods/blend.hpp"
#include "morphcl/runtime/device.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/shape.hpp"
#include "morphcl/solvers/solve_options.hpp"

namespace morphcl {

/// The operator L = I - D^-1 A: A is the (weighted) adjacency of the mesh graph, D its row sums.
enum class LaplacianKind {
  uniform,    ///< the "umbrella" operator: A_ij = 1 for every edge (the default)
  cotangent,  ///< A_ij = (cot alpha_ij + cot beta_ij) / 2 of the source shape, guarded (see cotangent_laplacian)
};

/// How a frame is reconstructed from its differential coordinates.
enum class Solve {
  dirichlet,      ///< anchors fixed, (D - A)_ff x_f = (D delta)_f - (D - A)_fa x_a on the free vertices (default)
  /// Soft anchors: minimise |L x - delta|^2 + w^2 |x_a - a|^2 over every vertex (normal equations
  /// L^T L + w^2 P^T P). L^T L squares the condition number: exact data are recovered to about 2e-12 relative at
  /// 642 vertices and 5e-9 at 40 962.
  least_squares,
};

struct DifferentialOptions {
  LaplacianKind laplacian = LaplacianKind::uniform;
  Solve solve = Solve::dirichlet;
  /// Explicit anchor vertices (any order, repeats ignored); empty chooses the default anchors: every vertex whose
  /// transition state is 0 in every frame, plus, in a connected component that has none, its lowest vertex.
  std::vector<int> anchors;
  /// w of the least-squares form: the weight of an anchor's distance from its path against the Laplacian residual
  /// (both are lengths, so 1 weighs an anchor like one vertex's differential coordinate; must be > 0).
  double anchor_weight = 1.0;
};

/// The uniform Laplacian L = I - D^-1 A of the graph of F's edges: #V by #V, n_vertices = #V; F: #F by 3 triangles
/// (or #T by 4 tetrahedra: their six edges each), indices in [0, n_vertices). Row i of an isolated vertex (in no
/// face) is zero, so L * ones = 0 always holds.
Eigen::SparseMatrix<double> uniform_laplacian(const Eigen::MatrixXi& F, int n_vertices);

/// The cotangent Laplacian L = I - D^-1 W of V (#V by 3) and F (#F by 3): W_ij = (cot alpha + cot beta) / 2 over
/// the (one or two) triangles at edge ij. Guards against degenerate triangles: a cotangent uses
/// |u x v| >= 1e-12 |u| |v| and is clamped to [-1e3, 1e3] (angles down to about 0.06 degrees), and every edge
/// weight is floored at 1e-6 times the mean |weight|, so that W keeps the uniform operator's pattern and D - W
/// stays a positive-weighted graph Laplacian (SPD once every component is anchored) even where obtuse angles
/// would make cot alpha + cot beta negative. Isolated vertices have zero rows. With F #T by 4 tetrahedra the weights
/// are the volumetric ones, W_ij = -sum_T vol_T grad phi_i . grad phi_j (the linear elements' stiffness:
/// (1/6) l cot theta over the dihedral angles theta at the edges opposite ij), floored likewise; a tetrahedron flatter
/// than 1e-12 times its longest edge cubed adds nothing.
Eigen::SparseMatrix<double> cotangent_laplacian(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

/// Connected components of the graph of F's edges (triangles' or tetrahedra's) over n_vertices vertices: #V component ids in [0, #components),
/// numbered in the order of their lowest vertex (vertex 0 is in component 0); an isolated vertex is a component.
Eigen::VectorXi connected_components(const Eigen::MatrixXi& F, int n_vertices);

/// x^2 (3 - 2 x), for x in [0, 1].
double smoothstep(double x);

/// The transition state of a mask: #frames by #V with t_i(f) = mask_i * ts_f, ts_f = f / (n_frames - 1) (0 for a
/// single frame). mask: #V values in [0, 1] (Error(data) otherwise); n_frames >= 1 (Error(usage) otherwise).
Eigen::MatrixXd mask_state(const Eigen::VectorXd& mask, int n_frames);

/// The transition state of an onset schedule: #frames by #V with t_i(f) = smoothstep(clamp((ts_f - onset_i) /
/// duration, 0, 1)), ts_f as in mask_state. onset: #V finite values (Error(data) otherwise); duration > 0 and
/// n_frames >= 1 (Error(usage) otherwise).
Eigen::MatrixXd onset_state(const Eigen::VectorXd& onset, double duration, int n_frames);

/// Everything a frame needs, computed once. Vertices are split into free ones (the unknowns of the solve) and
/// anchors; with Solve::least_squares every vertex is free (the anchors are soft) and anchors lists the softly
/// anchored ones.
struct DifferentialPlan {
  LaplacianKind laplacian = LaplacianKind::uniform;
  Solve solve = Solve::dirichlet;
  int n_vertices = 0;                    ///< #V
  int dim = 0;                           ///< 3 for meshes, 2 for polygons (whose graph is the cycle)
  Eigen::MatrixXd V0, V1;                ///< #V by dim: the source A and the target B
  Eigen::SparseMatrix<double> L;         ///< #V by #V: I - D^-1 A
  Eigen::VectorXd degree;                ///< #V: D_ii, the (weighted) degree
  Eigen::MatrixXd delta0, delta1;        ///< #V by dim: L V0 and L V1
  Eigen::VectorXi component;             ///< #V connected component ids (see connected_components)
  std::vector<int> free;                 ///< #free vertex indices, ascending
  std::vector<int> anchors;              ///< #anchors vertex indices, ascending
  Eigen::VectorXi slot;                  ///< #V: index into free (Dirichlet: anchors get -1 - index into anchors)
  /// The SPD system matrix, #free by #free: (D - A)_ff (Dirichlet) or L^T L + w^2 P^T P (least squares).
  Eigen::SparseMatrix<double, Eigen::RowMajor> K;
  /// #free by #anchors: (D - A)_fa, the anchors' coupling in the Dirichlet right-hand side; empty for least squares.
  Eigen::SparseMatrix<double, Eigen::RowMajor> K_fa;
  double anchor_weight = 1.0;            ///< w of the least-squares form

  int n_free() const { return static_cast<int>(free.size()); }
  int n_anchors() const { return static_cast<int>(anchors.size()); }
};

/// Builds the plan. A, B: corresponding shapes (same #V by dim, same F, E and T; a 2-D polygon has no faces and its
/// graph is the cycle (i, i + 1 mod #V); a skeleton's graph is its segments E, a tetrahedral mesh's its tetrahedra's
/// edges); state: #frames by #V transition
/// states in [0, 1].
/// Throws Error(data) for shapes that differ in size, faces or segments, NaN/Inf, face indices out of range, a 3-D
/// shape with neither faces nor segments, a state of the wrong size or with values outside [0, 1], an anchor out of
/// range, and a connected component without an anchor (named by its size and lowest vertex); Error(usage) for no
/// frames, a cotangent Laplacian of a polygon or a skeleton, or anchor_weight <= 0.
DifferentialPlan make_differential_plan(const Shape& A, const Shape& B, const Eigen::MatrixXd& state,
                                        const DifferentialOptions& options = {});

/// The interpolated differential coordinates of frame f: #V by dim, row i = (1 - t_i) delta0_i + t_i delta1_i.
Eigen::MatrixXd interpolated_delta(const DifferentialPlan& plan, const Eigen::MatrixXd& state, int frame);

/// Where the anchors are in frame f: #anchors by dim, row k = (1 - t_a) V0_a + t_a V1_a with a = anchors[k].
Eigen::MatrixXd anchor_positions(const DifferentialPlan& plan, const Eigen::MatrixXd& state, int frame);

/// The right-hand side of frame f: #free by dim, (D delta)_f - (D - A)_fa x_a (Dirichlet) or
/// L^T delta + w^2 P^T a (least squares).
Eigen::MatrixXd differential_rhs(const DifferentialPlan& plan, const Eigen::MatrixXd& state, int frame);

/// Frame f from the free vertices' solution: #V by dim; free_positions: #free by dim. Dirichlet anchors are put on
/// their paths; with least squares every vertex comes from free_positions.
Eigen::MatrixXd assemble_frame(const DifferentialPlan& plan, const Eigen::MatrixXd& free_positions,
                               const Eigen::MatrixXd& state, int frame);

/// The linear blend with the same transition state, restricted to the free vertices: #free by dim,
/// row k = (1 - t_i) V0_i + t_i V1_i with i = free[k] (an iterative solver's warm start).
Eigen::MatrixXd linear_warm_start(const DifferentialPlan& plan, const Eigen::MatrixXd& state, int frame);

/// The reference, in double: K factored once (Eigen::SimplicialLDLT), every frame's dim columns back-substituted;
/// #frames by #V by dim values, row-major. Throws Error(software) if the factorisation fails.
std::vector<double> differential_frames_reference(const DifferentialPlan& plan, const Eigen::MatrixXd& state);

/// The same reference a block at a time: K factored once at construction (Error(software) if it is not positive
/// definite), frames [first, first + count) of `state` back-substituted per call, #count by #V by dim values.
/// The plan is kept by reference.
class DifferentialReference {
 public:
  explicit DifferentialReference(const DifferentialPlan& plan);
  std::vector<double> frames(const Eigen::MatrixXd& state, int first, int count) const;

 private:
  struct Factor;  // Eigen's LDLT, kept out of this header
  const DifferentialPlan& plan_;
  std::shared_ptr<const Factor> factor_;
};

/// Solver statistics of a device solve.
struct DifferentialSolveStats {
  int columns = 0;                 ///< #frames * dim right-hand sides
  int iterations = 0;              ///< the most any column took (in the first pass with neighbours or bisection)
  int second_pass_iterations = 0;  ///< neighbours / bisection: the most any column of a later pass took
  long products = 0;               ///< block matrix products
  long column_iterations = 0;      ///< the sum over products of the columns still iterating: the work done
  /// largest relative residual ||b - K x|| / ||b|| the solver reached: its recurrence's (in float the true one is
  /// checked on the first pass: checked_residual)
  double worst_residual = 0;
  std::vector<int> unconverged;    ///< with allow_unconverged: the frames (0-based) kept short of the tolerance
  std::string solver;              ///< the preconditioner: "Jacobi", or the AMG hierarchy's levels and setup
  int basis = 0;                   ///< projection: the basis vectors at the end
  double setup_seconds = 0;        ///< device: renumbering, the preconditioner's setup and K's upload
  int passes = 0;                  ///< device: solves of frames one after another (over every block)
  int widest_pass = 0;             ///< device: the most frames one pass solved together
  /// device, Dirichlet systems without projection: the kernels that make the passes' right-hand sides and starts
  /// and keep their solutions (device event time)
  double rhs_seconds = 0;
  /// float: the first pass's largest true relative residual, recomputed in double from its frames (0: not
  /// checked). Past kTrueResidualMargin times the tolerance (float's rounding floor: a near-Neumann system such as
  /// one anchor per component), a device with fp64 solves every frame in double instead (solved_in_double).
  double checked_residual = 0;
  /// float on a device with fp64: the relative residual that rounding a few frames (their linear blends) to float
  /// leaves on its own, formed in double before any solve (0: not formed). Past kTrueResidualMargin times the
  /// tolerance, float's true residual cannot come within the margin and no float solve is tried: every frame is
  /// solved in double (solved_in_double, checked_residual 0).
  double rounding_floor = 0;
  bool solved_in_double = false;
};

/// Where the iterative solve starts.
enum class WarmStart {
  zero,        ///< x = 0
  linear,      ///< the linear blend with the same transition state (exact for a uniform state)
  neighbours,  ///< every other frame from its linear blend first, then each frame between two solved ones from its
               ///< linear blend plus the mean of its neighbours' departures from theirs (two passes)
  bisection,   ///< frames every s apart first (s the largest power of two with 16 s <= #frames), then the frames
               ///< halfway between solved ones from their neighbours' departures, halving s down to 1 (the
               ///< default: with AMG the fastest on a 26k-vertex wave, where projection saves no iterations, README)
  projection,  ///< the first and last frame, then the frames halfway between solved ones, each pass from its linear
               ///< blend plus the K-orthogonal projection of the rest onto every frame solved so far
               ///< (solvers/morphcl/projection.hpp)
};

/// The warm start called `name` ("zero", "linear", "neighbours", "bisection" or "projection", as the command line
/// and the Python module spell them); Error(usage) for any other name.
WarmStart warm_start_named(const std::string& name);

/// Every frame on an OpenCL device: the frames' right-hand sides (#free by #frames * dim) as blocks solved by the
/// batched PCG (solvers/; AMG-preconditioned by default, see DifferentialSolveOptions) on the device, to a
/// relative residual of `tolerance` per column, from `warm_start` (bisection by default: measured fastest on the wave benchmark, see README). Returns #frames by #V
/// by dim values, row-major; throws Error(software) naming the frame, the coordinate and the reason when a column
/// does not converge.
std::vector<double> differential_frames_device(const Device& device, Precision precision, const DifferentialPlan& plan,
                                               const Eigen::MatrixXd& state, double tolerance,
                                               DifferentialSolveStats* stats = nullptr,
                                               WarmStart warm_start = WarmStart::bisection);

/// How the device solve runs (see differential_frames_device).
struct DifferentialSolveOptions {
  double tolerance = 1e-5;                     ///< relative residual per column
  WarmStart warm_start = WarmStart::bisection;
  Preconditioner preconditioner = Preconditioner::amg;
  int max_block_frames = 0;                    ///< 0: differential_block_frames
  int max_iterations = 0;                      ///< per pass; 0: max(1000, 4 #free)
  /// Keep a column that stagnates or runs out of iterations short of the tolerance, its frame listed in
  /// stats->unconverged, instead of throwing (a breakdown, NaN or Inf, still throws).
  bool allow_unconverged = false;
};

/// The streamed solve with every option: frames go to `sink` in blocks of consecutive frames (f64).
void differential_frames_device(const Device& device, Precision precision, const DifferentialPlan& plan,
                                const Eigen::MatrixXd& state, const DifferentialSolveOptions& options,
                                const FrameSink& sink, DifferentialSolveStats* stats = nullptr);

/// The same, streamed: frames go to `sink` in blocks of consecutive frames (f64), each block solved on its own
/// (its own passes with WarmStart::neighbours or bisection) so that memory is bounded by the block, not the run.
/// max_block_frames = 0 sizes blocks by differential_block_frames.
void differential_frames_device(const Device& device, Precision precision, const DifferentialPlan& plan,
                                const Eigen::MatrixXd& state, double tolerance, const FrameSink& sink,
                                DifferentialSolveStats* stats = nullptr, WarmStart warm_start = WarmStart::bisection,
                                int max_block_frames = 0);

/// How many frames the solver's five #free by 3 * frames blocks may hold at once on `device`: a quarter of its
/// memory, at most 2 GiB, and no buffer past its allocation limit.
int differential_block_frames(const Device& device, Precision precision, const DifferentialPlan& plan);


/// A transition state that is a sum of K separable terms, state(f, i) = sum_k curves(f, k) masks(i, k): a mask
/// times one per-frame curve (what --mask makes) is K = 1. The reconstruction is linear in the state, so
/// frame f = A + sum_k curves(f, k) (X_k - A), where X_k is the frame whose state is masks.col(k): K solves, then
/// every frame is an n-way blend of {A, X_1, ..., X_K} (exact, and as fast as the blend kernel).
struct SeparableState {
  Eigen::MatrixXd masks;   ///< #V by K
  Eigen::MatrixXd curves;  ///< #frames by K

  int n_terms() const { return static_cast<int>(masks.cols()); }
  int n_frames() const { return static_cast<int>(curves.rows()); }
  /// The full #frames by #V state.
  Eigen::MatrixXd expand() const { return curves * masks.transpose(); }
};

/// The rank-one form of `state` (#frames by #V) when every frame's row is a multiple of one mask to within
/// `tolerance` per entry, with the mask taken from the frame of the largest entry (so it stays in [0, 1] and its
/// curve value there is 1); empty otherwise. A state of zeros is the mask 0 with the curve 0.
std::optional<SeparableState> separable_form(const Eigen::MatrixXd& state, double tolerance = 1e-12);

/// The K basis frames X_k (#V by dim each): by the LDLT reference when `backend` is the reference, else by the
/// batched PCG on its device, all K * dim columns in one block: in double to min(tolerance, 1e-10) where the
/// device has fp64, else in the backend's precision to `tolerance`.
std::vector<Eigen::MatrixXd> separable_basis(const Backend& backend, const DifferentialPlan& plan,
                                             const SeparableState& separable, double tolerance,
                                             DifferentialSolveStats* stats = nullptr);

/// The blend that makes every frame from the basis: shapes {A, X_1, ..., X_K}, frame f's weights
/// (1 - sum_k curves(f, k), curves(f, 1), ..., curves(f, K)).
BlendProblem separable_blend_problem(const DifferentialPlan& plan, const SeparableState& separable,
                                     const std::vector<Eigen::MatrixXd>& basis);

/// The differential method as a whole, the way the command line and the demo run it: every frame of `state`
/// (#frames by #V) to `sink`, in blocks of consecutive frames (f64).
///   - separable: when given (a mask's state, for instance, with its curves for these frames), or when
///     separable_form finds the state rank-one and per_frame is false: separable_basis's K solves, then the frames
///     by the blend kernel (exact: the reconstruction is linear in the state).
///   - otherwise on a device: differential_frames_device with `options` (AMG-preconditioned batched PCG).
///   - otherwise on the reference: K factored once (Eigen LDLT), each block of frames back-substituted.
/// stats (device solves only; zeros on the reference) says what was solved; separable_terms > 0 when the
/// separable path ran.
struct DifferentialRun {
  DifferentialSolveStats stats;
  int separable_terms = 0;  ///< K of the separable path; 0 when every frame was solved
};
void differential(const Backend& backend, const DifferentialPlan& plan, const Eigen::MatrixXd& state,
                  const DifferentialSolveOptions& options, const FrameSink& sink, DifferentialRun* run = nullptr,
                  const std::optional<SeparableState>& separable = std::nullopt, bool per_frame = false);

}  // namespace morphcl
