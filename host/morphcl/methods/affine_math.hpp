#pragma once
// Orientation-aware interpolation of two corresponding shapes (chapter 4.1.1, eq. 4.2-4.5), in double: centroids,
// the least-squares affine map and its non-affine residual, the polar decomposition, and A(t) = R^t ((1 - t) I + t S).
//
// Conventions. Shapes are #V by dim (dim = 2 or 3), one vertex per row. The chapter writes the map on row vectors,
// V(0) A ~ V(1); here A acts on column vectors, A p_i ~ q_i, so the chapter's matrix is our A^T and
// V0c A^T ~ V1c for the centred shapes V0c = V0 - 1 c0, V1c = V1 - 1 c1.
#include <Eigen/Core>
#include <vector>

namespace morphcl {

/// How the least-squares affine map is fitted.
enum class FitMethod {
  /// A = (Q^T P)(P^T P)^-1 (eq. 4.3). Squares the condition number: refuses (Error(data)) a source whose centred
  /// vertices are flat to within sqrt(rank_tolerance), i.e. whose P^T P has an eigenvalue ratio below rank_tolerance.
  normal_equations,
  /// The pseudo-inverse through the SVD of P with a relative singular-value threshold, and an explicit map for the
  /// directions the source does not span (see fit_affine). The default, because flat and collinear sources (a planar
  /// mesh in 3-D, a segment in 2-D) have no normal-equation solution but are common inputs.
  svd,
};

/// What to do when the best affine map reflects (det A < 0: the shapes are mirror images of each other).
enum class ReflectionPolicy {
  /// Throw Error(Exit::data). The default: every continuous path from I to a reflection passes through a singular
  /// matrix, so whatever is interpolated, the shape collapses onto a plane (a line in 2-D) somewhere mid-morph.
  refuse,
  /// libigl's polar_svd convention: flip the sign of the column of U that belongs to the smallest singular value,
  /// so R is a rotation and S = V diag(s1, .., -s_min) V^T is indefinite (one negative eigenvalue). The morph then
  /// runs, and (1 - t) I + t S is singular at t = 1 / (1 + s_min): the shape flattens there, as it must.
  flip_smallest,
};

/// How A is interpolated between I (t = 0) and A (t = 1): the variants of the chapter's Figure 4.4.
enum class Decomposition {
  /// A = R S (polar), A(t) = R^t ((1 - t) I + t S) (eq. 4.5): the chapter's choice.
  polar,
  /// A = R_a D R_b (SVD with U and V^T made rotations), A(t) = R_a^t ((1 - t) I + t D) R_b^t.
  svd,
  /// A(t) = (1 - t) I + t A.
  linear,
};

struct AffineOptions {
  FitMethod fit = FitMethod::svd;
  Decomposition decomposition = Decomposition::polar;
  ReflectionPolicy reflections = ReflectionPolicy::refuse;
  /// Extra full turns added to the rotation angle (see rotation_angle); 0 takes the short way round.
  int turns = 0;
  /// Singular values of the centred source below rank_tolerance * sigma_max count as zero; in (0, 1).
  double rank_tolerance = 1e-10;
};

/// The centroid (mean of the rows) of a shape, with one correction pass so that a constant coordinate centres to
/// exactly zero (a planar mesh at z = 7.3 stays exactly planar after centring).
///   @param[in] V  #V by dim vertex positions, #V >= 1
///   @return 1 by dim centroid
Eigen::RowVectorXd centroid(const Eigen::MatrixXd& V);

struct AffineFit {
  Eigen::RowVectorXd c0, c1;  ///< 1 by dim centroids of V0 and V1
  Eigen::MatrixXd A;          ///< dim by dim, A (v0_i - c0) ~ v1_i - c1
  Eigen::MatrixXd E;          ///< #V by dim residual V1c - V0c A^T: the non-affine remainder
  int rank = 0;               ///< numerical rank of V0c: dim when the source spans every direction
};

/// The least-squares affine map between two shapes: both are centred, then A minimises sum_i |A p_i - q_i|^2.
///
/// Rank. A singular value sigma_k of V0c counts as zero when sigma_k <= rank_tolerance * sigma_max, or when it is
/// at the rounding level of the coordinates, sigma_k <= 16 eps sqrt(#V) max|V0|.
///
/// SVD fit, V0c = U Sigma W^T: for each kept direction w_k, A w_k = a_k = V1c^T u_k / sigma_k (the pseudo-inverse).
/// Directions the source does not span are mapped explicitly, so that A is a rotation-plus-stretch consistent with
/// the fitted part and det A > 0:
///   - rank dim - 1 (a planar source in 3-D, a collinear one in 2-D), missing direction n: A n = +-g m, where m is
///     the unit normal of the image of the source's plane (line), m ~ a_0 x a_1 (3-D) or m ~ (-a_0y, a_0x) (2-D),
///     g is the geometric mean of the in-plane singular values of A (sqrt(|a_0 x a_1|) in 3-D, |a_0| in 2-D), and
///     the sign makes det A > 0. For a planar target this sends the source plane's normal to the target plane's
///     normal; a planar shape and its in-plane mirror image are therefore related by a turn out of the plane, not
///     a reflection. When the image is degenerate (|a_0 x a_1| <= rank_tolerance |a_0| |a_1|), A n = 0.
///   - rank 1 in 3-D (a collinear source), direction w: A = |a_0| R_min, R_min the smallest rotation taking w to
///     a_0 / |a_0|: a similarity (A = 0 when a_0 = 0).
///   - rank 0 (a single vertex, or all vertices at one point): there is no affine map; A = I, a pure translation.
/// Normal equations: A = (V1c^T V0c)(V0c^T V0c)^-1 for a full-rank source; rank 0 gives A = I as above; any other
/// rank deficiency, and eigenvalues of V0c^T V0c below rank_tolerance * lambda_max, throw Error(Exit::data).
///
///   @param[in] V0  #V by dim source vertex positions (dim = 2 or 3, finite)
///   @param[in] V1  #V by dim target vertex positions
///   @param[in] method  FitMethod::svd (default) or FitMethod::normal_equations
///   @param[in] rank_tolerance  relative singular-value threshold, in (0, 1)
///   @return centroids, A, residual and rank
/// Throws Error(Exit::data) for sizes that disagree, dim other than 2 or 3, no vertices, NaN or infinity;
/// Error(Exit::usage) for a rank_tolerance outside (0, 1).
AffineFit fit_affine(const Eigen::MatrixXd& V0, const Eigen::MatrixXd& V1, FitMethod method = FitMethod::svd,
                     double rank_tolerance = 1e-10);

struct PolarDecomposition {
  Eigen::MatrixXd R;     ///< dim by dim rotation, det R = +1
  Eigen::MatrixXd S;     ///< dim by dim symmetric; positive semidefinite unless `flipped`
  bool flipped = false;  ///< a reflection was turned into a rotation (flip_smallest): S has one negative eigenvalue
};

/// The polar decomposition A = R S through the SVD A = U Sigma V^T: R = U V^T, S = V Sigma V^T (the reference).
/// When det(U V^T) < 0 and A is a reflection, `reflections` decides (refuse: Error(Exit::data) saying the shapes are
/// mirror images; flip_smallest: libigl's convention, see ReflectionPolicy). A singular A (sigma_min <= 1e-10
/// sigma_max) is not a reflection, whatever the sign of its determinant: U's last column is flipped under either
/// policy, R is a rotation and S stays positive semidefinite to within 1e-10 sigma_max.
///   @param[in] A  dim by dim, dim = 2 or 3
PolarDecomposition polar_svd(const Eigen::MatrixXd& A, ReflectionPolicy reflections = ReflectionPolicy::refuse);

/// The same decomposition by Higham's scaled Newton iteration X <- (zeta X + X^-T / zeta) / 2 from X = A, which
/// converges to the orthogonal polar factor; S = sym(X^T A). Scaling: zeta = (|X^-1|_1 |X^-1|_inf / (|X|_1
/// |X|_inf))^(1/4) while the relative change |X_k+1 - X_k|_F / |X_k+1|_F is at least 1e-2, then zeta = 1.
/// Stopping: one more step after the change drops below 1e-8 (convergence is quadratic, so that step reaches
/// working precision), at a change of 4 eps, or after 100 steps. An orthogonal factor with det -1 (a reflection)
/// is refused, or multiplied by the Householder reflection I - 2 v v^T of S's smallest eigenvector v
/// (flip_smallest, the same result as polar_svd). A matrix with 1-norm condition number >= 1e10 / dim, which
/// includes every matrix polar_svd calls singular, is handed to polar_svd, since Newton needs A^-1.
///   @param[in] A  dim by dim, dim = 2 or 3
PolarDecomposition polar_higham(const Eigen::MatrixXd& A, ReflectionPolicy reflections = ReflectionPolicy::refuse);

/// polar_higham in a fixed size, without allocations: the same iteration, stopping rule, reflection policy and
/// hand-over to polar_svd, for callers that decompose one small matrix per element (the ARAP plan). The factors
/// equal polar_higham's to rounding (fixed-size inverses and products round differently).
template <int Dim>
struct FixedPolarDecomposition {
  Eigen::Matrix<double, Dim, Dim> R;  ///< rotation, det R = +1
  Eigen::Matrix<double, Dim, Dim> S;  ///< symmetric; positive semidefinite unless `flipped`
  bool flipped = false;
};
///   @param[in] A  2 by 2 or 3 by 3 (Dim); NaN or infinite entries throw Error(Exit::data)
template <int Dim>
FixedPolarDecomposition<Dim> polar_higham_fixed(const Eigen::Matrix<double, Dim, Dim>& A,
                                                ReflectionPolicy reflections = ReflectionPolicy::refuse);

struct SvdRotations {
  Eigen::MatrixXd Ra;    ///< dim by dim rotation (U, its last column negated when det U < 0)
  Eigen::VectorXd d;     ///< dim singular values, decreasing; the last negative when `flipped`
  Eigen::MatrixXd Rb;    ///< dim by dim rotation (V^T, its last row negated when det V < 0)
  bool flipped = false;  ///< a reflection was made rotations by negating the smallest singular value
};

/// A = Ra diag(d) Rb with Ra, Rb rotations, from Eigen's JacobiSVD (its sign choices; the decomposition is not
/// unique). det U = det V = -1 negates both last columns. A reflection (det U det V < 0) is refused as in polar_svd,
/// or flipped: the last column of whichever of U, V has det -1 is negated, and so is d's last entry.
///   @param[in] A  dim by dim, dim = 2 or 3
SvdRotations svd_rotations(const Eigen::MatrixXd& A, ReflectionPolicy reflections = ReflectionPolicy::refuse);

/// The angle R^t sweeps by t = 1, plus `turns` full turns. 2-D: theta = atan2(R10, R00) in (-pi, pi], plus
/// 2 pi turns (turns = -1 with theta > 0 goes the other way round). 3-D: Eigen::AngleAxisd's angle in [0, pi] plus
/// 2 pi turns, about Eigen's axis; at an angle of exactly pi both axis signs give R, and Eigen's (from its quaternion
/// conversion) is taken; at angle 0 Eigen's axis is (1, 0, 0), which only matters when turns != 0.
///   @param[in] R  dim by dim rotation; a reflection (det R < 0) throws Error(Exit::software)
double rotation_angle(const Eigen::MatrixXd& R, int turns = 0);

/// R^t: 2-D, the rotation by t * rotation_angle(R, turns); 3-D, the rotation by t * rotation_angle(R, turns) about
/// Eigen's axis of R. t = 0 gives I exactly.
///   @param[in] R  dim by dim rotation; a reflection throws Error(Exit::software)
///   @return dim by dim rotation
Eigen::MatrixXd rotation_power(const Eigen::MatrixXd& R, double t, int turns = 0);

/// Everything needed to make any frame of an affine morph between two shapes.
struct AffinePlan {
  int dim = 0;
  int rank = 0;               ///< numerical rank of the centred source (see fit_affine)
  Eigen::RowVectorXd c0, c1;  ///< 1 by dim centroids; the centroid path c(t) = (1 - t) c0 + t c1 is linear
  Eigen::MatrixXd A;          ///< dim by dim least-squares affine map of the centred shapes
  Eigen::MatrixXd R, S;       ///< dim by dim polar factors of A (polar_svd)
  Eigen::MatrixXd E;          ///< #V by dim residual V1c - V0c A^T
  Eigen::MatrixXd Ra, Rb;     ///< dim by dim rotations of svd_rotations(A)
  Eigen::VectorXd d;          ///< dim singular values of svd_rotations(A)
  Decomposition decomposition = Decomposition::polar;
  int turns = 0;              ///< added to the rotation angle of R (polar) or Ra (svd)
  bool flipped = false;       ///< A was a reflection, made a rotation by flip_smallest
};

/// Fits, decomposes and checks once; every frame then costs one small matrix. The reflection policy applies to every
/// decomposition, linear included (a linear path from I to a reflection is singular somewhere too).
///   @param[in] V0  #V by dim source vertex positions
///   @param[in] V1  #V by dim target vertex positions
/// Throws as fit_affine, and Error(Exit::data) when A is a reflection and options.reflections is refuse.
AffinePlan make_affine_plan(const Eigen::MatrixXd& V0, const Eigen::MatrixXd& V1, const AffineOptions& options = {});

/// A(t): polar R^t ((1 - t) I + t S); svd Ra^t ((1 - t) I + t diag(d)) Rb^t (turns on Ra only); linear
/// (1 - t) I + t A. A(0) = I exactly; A(1) = A to rounding. For shapes that are exact affine images, polar and linear
/// are symmetric: the plan V1 -> V0 at 1 - t makes the frame of V0 -> V1 at t (for polar, unless the angle is
/// exactly pi, and with turns negated); svd is not, since the SVD of A^-1 orders its factors differently.
///   @return dim by dim
Eigen::MatrixXd interpolated_affine(const AffinePlan& plan, double t);

/// The frame transform M(t) = [A(t) | c(t) - A(t) c0]: frame vertex v_f,i = A(t) (v0_i - c0) + c(t) + t e_i
/// = M(t)(:, 0:dim) v0_i + M(t)(:, dim) + t e_i.
///   @return dim by (dim + 1)
Eigen::MatrixXd affine_frame_matrix(const AffinePlan& plan, double t);

/// The reference of the affine frames, in double.
///   @param[in] V0  #V by dim, the source the plan was made from
///   @param[in] ts  #ts transition parameters (finite; values outside [0, 1] extrapolate)
///   @return #ts by #V by dim values, row-major: value (f * #V + i) * dim + c is coordinate c of vertex i at ts[f]
/// Throws Error(Exit::data) when V0 does not match the plan or a t is not finite.
std::vector<double> affine_frames_reference(const AffinePlan& plan, const Eigen::MatrixXd& V0,
                                            const std::vector<double>& ts);

}  // namespace morphcl
