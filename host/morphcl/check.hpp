#pragma once
// Comparing frames computed on a device with the reference's, with the tolerances every test and --check use.
#include <algorithm>
#include <cmath>
#include <string>

#include "morphcl/frames.hpp"

namespace morphcl {

/// Normwise relative tolerances: max |device - reference| / max |reference| over the frames compared. Float
/// keeps about 7 digits; a blend of a few shapes loses a few ulps more, so 1e-5 is ~80 ulps of headroom.
constexpr double kFloatTolerance = 1e-5;
constexpr double kDoubleTolerance = 1e-12;
inline double tolerance(Precision precision) {
  return precision == Precision::f32 ? kFloatTolerance : kDoubleTolerance;
}

/// Frames built as a walk along their edges (the intrinsic method). The sums along the walk are compensated, so
/// they add a few ulps whatever the number of edges; what remains is each edge vector's own rounding in the
/// device's precision: its heading rounded (|alpha| u, u the unit roundoff; the unwrapped headings of a simple
/// polygon mostly stay within 4 pi), its sine and cosine and the products, about 5 u of its length L_i (rms),
/// independent from edge to edge. The walk adds these up like a random walk, closed into a bridge by the closure
/// and moved by the anchor: about 8 u sqrt(sum_i L_i^2) at most in a coordinate. Relative to the frame's size this
/// shrinks like 1 / sqrt(n) on a smooth curve (L_i ~ perimeter / n), far below the plain tolerance at any n; on a
/// jagged outline whose edges are a fair part of its size it grows like sqrt(n) and passes the plain float
/// tolerance from some thousands of edges (the tests' random stars, edges 0.23 of the size on average, measured on
/// PoCL: 0.47 u sqrt(n) of the size at 10^5 and 10^6 edges); in double, from about a million edges as long as
/// the polygon is wide.
constexpr double kWalkRounding = 8;
/// `walk` = sqrt(sum_i L_i^2) of the frame's edges, `size` its size as compare() measures it (largest |coordinate|).
inline double walk_tolerance(Precision precision, double walk, double size) {
  const double unit_roundoff = precision == Precision::f32 ? 0x1p-24 : 0x1p-53;
  return std::max(tolerance(precision), size > 0 ? kWalkRounding * unit_roundoff * walk / size : 0.0);
}

/// The relative residual every frame's iterative solve reaches by default (differential and ARAP frames on a
/// device): float carries about 7 digits and its CG stalls not far below 1e-5 on fine meshes; double goes to 1e-10.
constexpr double kFloatSolveTolerance = 1e-5;
constexpr double kDoubleSolveTolerance = 1e-10;
inline double solve_tolerance(Precision precision) {
  return precision == Precision::f32 ? kFloatSolveTolerance : kDoubleSolveTolerance;
}

/// --check's tolerance for frames made by an iterative solve to solve_tolerance: positions carry about cond(K)
/// times the relative residual (see solution_difference_bound); these allow cond(K) up to 100 at solve_tolerance.
constexpr double kFloatSolvedFrameTolerance = 1e-3;
constexpr double kDoubleSolvedFrameTolerance = 1e-6;
inline double solved_frame_tolerance(Precision precision) {
  return precision == Precision::f32 ? kFloatSolvedFrameTolerance : kDoubleSolvedFrameTolerance;
}

/// Iterative solves stop on their recurrence's residual, which drifts from the true residual ‖b − K x‖ by
/// rounding; the true relative residual is held to this multiple of the solver's tolerance.
constexpr double kTrueResidualMargin = 10;

/// How far apart two solutions of an SPD system K x = b may be, given bounds on their residuals r = b − K x:
/// x₁ − x₂ = K⁻¹ (r₂ − r₁), so ‖x₁ − x₂‖ ≤ (‖r₁‖ + ‖r₂‖) / λ_min(K) (2-norms, one column). With relative residuals
/// ρ (‖r‖ ≤ ρ ‖b‖, ρ = kTrueResidualMargin × the solver tolerance) and ‖b‖ ≤ λ_max(K) ‖x‖ that is a relative
/// difference of at most 2 ρ κ(K): the tolerance that device solves are held to against each other and against
/// the reference, λ_min computed for the matrix at hand.
inline double solution_difference_bound(double residual_norm_1, double residual_norm_2, double lambda_min) {
  return (residual_norm_1 + residual_norm_2) / lambda_min;
}

struct Discrepancy {
  double max_abs = 0;    ///< largest |device - reference|
  double scale = 0;      ///< largest |reference|
  int frame = -1;        ///< where max_abs is (frame index in the whole run), -1 when nothing was compared
  int vertex = -1;
  int coord = -1;
  double device_value = 0, reference_value = 0;
  long long compared = 0;
  bool finite = true;    ///< false when the device produced a NaN or Inf

  double relative() const { return scale > 0 ? max_abs / scale : max_abs; }
  bool within(double tol) const { return finite && relative() <= tol; }
  /// Adds another block's comparison.
  void merge(const Discrepancy& other);
  /// "max abs error 1.2e-07, max rel error 3.4e-08 at frame 3, vertex 17, coordinate y (device ..., reference ...)".
  std::string describe() const;
};

/// Compares block (device output) with reference, block.n_frames by block.n_vertices by block.dim doubles.
Discrepancy compare(const FrameBlock& block, const double* reference);

}  // namespace morphcl
