// Orientation-aware interpolation (chapter 4.1.1): the affine fit, polar decompositions, A(t), the frame reference.
#include "morphcl/frames.hpp"
#include "morphcl/methods/affine_math.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <string>

#include "morphcl/error.hpp"

namespace morphcl {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
// Below this sigma_min / sigma_max the sign of det A is rounding noise: such an A is singular, not a reflection.
constexpr double kSingular = 1e-10;
constexpr int kMaxNewtonSteps = 100;

std::string size_text(const Eigen::MatrixXd& M) {
  return std::to_string(M.rows()) + " by " + std::to_string(M.cols());
}

void check_transform(const Eigen::MatrixXd& M, const char* who) {
  if (M.rows() != M.cols() || (M.rows() != 2 && M.rows() != 3))
    throw Error(Exit::software, std::string(who) + ": expected a 2 by 2 or 3 by 3 matrix, got " + size_text(M));
  if (!M.allFinite()) throw Error(Exit::data, std::string(who) + ": the matrix has NaN or infinite entries");
}

void check_shapes(const Eigen::MatrixXd& V0, const Eigen::MatrixXd& V1) {
  if (V0.rows() != V1.rows() || V0.cols() != V1.cols())
    throw Error(Exit::data, "the shapes do not correspond: the source is " + size_text(V0) + ", the target " +
                                size_text(V1) + " (#V by dim)");
  if (V0.cols() != 2 && V0.cols() != 3)
    throw Error(Exit::data, "an affine morph needs 2-D or 3-D shapes, got dim " + std::to_string(V0.cols()));
  if (V0.rows() == 0) throw Error(Exit::data, "the shapes have no vertices");
  if (!V0.allFinite()) throw Error(Exit::data, "the source shape has NaN or infinite coordinates");
  if (!V1.allFinite()) throw Error(Exit::data, "the target shape has NaN or infinite coordinates");
}

Error mirror_error(const Eigen::MatrixXd& A) {
  std::ostringstream message;
  message << "the shapes are mirror images: the best affine map is a reflection (det A = " << A.determinant()
          << " < 0), and every path from the identity to a reflection flattens the shape on the way; mirror one "
             "shape first, or allow flip_smallest";
  return Error(Exit::data, message.str());
}

template <class Mat>
double norm_1(const Mat& M) {
  return M.cwiseAbs().colwise().sum().maxCoeff();
}
template <class Mat>
double norm_inf(const Mat& M) {
  return M.cwiseAbs().rowwise().sum().maxCoeff();
}

// Exactly symmetric, so that S's eigenvalues are real and its interpolation stays symmetric; in M's own type.
template <class Mat>
Mat symmetric_part(const Mat& M) {
  return 0.5 * (M + M.transpose());
}

Eigen::MatrixXd rotation_2d(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::MatrixXd R(2, 2);
  R << c, -s, s, c;
  return R;
}

Eigen::AngleAxisd axis_angle(const Eigen::MatrixXd& R) { return Eigen::AngleAxisd(Eigen::Matrix3d(R)); }

// The part of A on the directions the source spans, a_k = V1c^T u_k / sigma_k, completed on the others.
Eigen::MatrixXd fit_svd(const Eigen::MatrixXd& P, const Eigen::MatrixXd& Q, double cut_floor, double tolerance,
                        int& rank) {
  const int dim = static_cast<int>(P.cols());
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(P, Eigen::ComputeThinU | Eigen::ComputeFullV);
  const Eigen::VectorXd& sigma = svd.singularValues();
  const Eigen::MatrixXd& W = svd.matrixV();
  const double cut = std::max(tolerance * sigma(0), cut_floor);
  rank = 0;
  while (rank < dim && sigma(rank) > cut) ++rank;
  if (rank == 0) return Eigen::MatrixXd::Identity(dim, dim);

  Eigen::MatrixXd images(dim, rank);
  for (int k = 0; k < rank; ++k) images.col(k) = Q.transpose() * svd.matrixU().col(k) / sigma(k);
  Eigen::MatrixXd A = images * W.leftCols(rank).transpose();
  if (rank == dim) return A;

  // det(A) det(W) = det[a_0 .. a_r-1, A n]; with A n = orientation * g m and det[a_0 .., m] > 0, det A > 0.
  const double orientation = W.determinant() > 0 ? 1.0 : -1.0;
  if (rank == dim - 1) {
    Eigen::VectorXd normal_image = Eigen::VectorXd::Zero(dim);
    if (dim == 2) {
      // g m = |a_0| (-a_0y, a_0x) / |a_0|.
      normal_image << -images(1, 0), images(0, 0);
    } else {
      const Eigen::Vector3d a0 = images.col(0), a1 = images.col(1);
      const Eigen::Vector3d cross = a0.cross(a1);
      const double area = cross.norm();
      // g m = sqrt(|a_0 x a_1|) (a_0 x a_1) / |a_0 x a_1|, left at zero when the image plane is degenerate.
      if (area > tolerance * a0.norm() * a1.norm()) normal_image = cross / std::sqrt(area);
    }
    A += orientation * normal_image * W.col(dim - 1).transpose();
    return A;
  }
  const Eigen::Vector3d a0 = images.col(0);
  const double stretch = a0.norm();
  if (stretch > 0)
    A = stretch * Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d(W.col(0)), a0).toRotationMatrix();
  return A;
}

Eigen::MatrixXd fit_normal_equations(const Eigen::MatrixXd& P, const Eigen::MatrixXd& Q, double cut_floor,
                                     double tolerance, int& rank) {
  const int dim = static_cast<int>(P.cols());
  const Eigen::MatrixXd G = P.transpose() * P;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(G, Eigen::EigenvaluesOnly);
  const Eigen::VectorXd& lambda = eig.eigenvalues();
  const double cut = std::max(tolerance * lambda(dim - 1), cut_floor * cut_floor);
  rank = static_cast<int>((lambda.array() > cut).count());
  if (lambda(dim - 1) <= cut_floor * cut_floor) {
    rank = 0;
    return Eigen::MatrixXd::Identity(dim, dim);
  }
  if (rank < dim)
    throw Error(Exit::data, "the normal equations are singular: the source's centred vertices span only " +
                                std::to_string(rank) + " of " + std::to_string(dim) +
                                " dimensions (a flat or collinear shape); the SVD fit handles this");
  return G.llt().solve(P.transpose() * Q).transpose();
}

}  // namespace

Eigen::RowVectorXd centroid(const Eigen::MatrixXd& V) {
  if (V.rows() == 0) throw Error(Exit::data, "a shape with no vertices has no centroid");
  Eigen::RowVectorXd c = V.colwise().mean();
  // The mean of the centred rows is the rounding error of the first mean; adding it back makes the centring exact
  // for a constant coordinate.
  c += (V.rowwise() - c).colwise().mean();
  return c;
}

AffineFit fit_affine(const Eigen::MatrixXd& V0, const Eigen::MatrixXd& V1, FitMethod method,
                     double rank_tolerance) {
  check_shapes(V0, V1);
  if (!(rank_tolerance > 0 && rank_tolerance < 1))
    throw Error(Exit::usage, "the rank tolerance must lie in (0, 1), got " + std::to_string(rank_tolerance));
  AffineFit fit;
  fit.c0 = centroid(V0);
  fit.c1 = centroid(V1);
  const Eigen::MatrixXd P = V0.rowwise() - fit.c0, Q = V1.rowwise() - fit.c1;
  // Singular values this small are the rounding of the coordinates themselves, wherever the shape sits.
  const double noise = 16 * kEps * std::sqrt(static_cast<double>(V0.rows())) * V0.cwiseAbs().maxCoeff();
  fit.A = method == FitMethod::svd ? fit_svd(P, Q, noise, rank_tolerance, fit.rank)
                                   : fit_normal_equations(P, Q, noise, rank_tolerance, fit.rank);
  fit.E = Q - P * fit.A.transpose();
  return fit;
}

PolarDecomposition polar_svd(const Eigen::MatrixXd& A, ReflectionPolicy reflections) {
  check_transform(A, "polar_svd");
  // Sizes known only at run time, storage on the stack (at most 3 by 3): the dynamic-size SVD's arithmetic, step for
  // step, without its allocations (the ARAP plan makes one per element; a fixed-size SVD rounds differently and
  // turned a square rotated by exactly 180 degrees to -180 in the affine method).
  using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3>;
  using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1>;
  const Eigen::JacobiSVD<Small> svd(Small(A), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Small U = svd.matrixU();
  const Small& V = svd.matrixV();
  SmallVector sigma = svd.singularValues();
  const Eigen::Index last = A.rows() - 1;
  PolarDecomposition polar;
  if (U.determinant() * V.determinant() < 0) {
    if (sigma(last) > kSingular * sigma(0)) {
      if (reflections == ReflectionPolicy::refuse) throw mirror_error(A);
      polar.flipped = true;
    }
    U.col(last) *= -1;
    sigma(last) *= -1;
  }
  polar.R = U * V.transpose();
  polar.S = symmetric_part(Eigen::MatrixXd(V * sigma.asDiagonal() * V.transpose()));
  return polar;
}

namespace {

// The polar factors of one matrix type: Eigen::MatrixXd for polar_higham, a fixed size for polar_higham_fixed.
template <class Mat>
struct Factors {
  Mat R, S;
  bool flipped = false;
};

// Higham's scaled Newton iteration (see polar_higham) in the matrix type of A, the same steps in every type.
// Nothing when A is too ill-conditioned for A^-1 or the iteration does not converge: polar_svd's case then.
template <class Mat>
std::optional<Factors<Mat>> newton_polar(const Mat& A, ReflectionPolicy reflections) {
  const Eigen::Index dim = A.rows();
  Mat X = A;
  Mat X_inv = X.inverse();
  // kappa_1 >= kappa_2 / dim, so this sends every matrix that polar_svd calls singular (and a few more) there.
  const double kappa = norm_1(X) * norm_1(X_inv);
  if (!(kappa < 1 / kSingular / static_cast<double>(dim))) return std::nullopt;

  bool scaled = true, last_step = false, converged = false;
  for (int step = 0; step < kMaxNewtonSteps && !converged; ++step) {
    if (step > 0) X_inv = X.inverse();
    const double zeta = scaled ? std::pow(norm_1(X_inv) * norm_inf(X_inv) / (norm_1(X) * norm_inf(X)), 0.25) : 1.0;
    const Mat next = 0.5 * (zeta * X + X_inv.transpose() / zeta);
    const double change = (next - X).norm() / next.norm();
    X = next;
    converged = last_step || change <= 4 * kEps;
    // Scaling speeds up the first steps; near the limit it would only disturb the quadratic convergence.
    if (change < 1e-2) scaled = false;
    if (change < 1e-8) last_step = true;
  }
  if (!converged) return std::nullopt;

  Factors<Mat> polar;
  polar.R = X;
  polar.S = symmetric_part(Mat(X.transpose() * A));
  if (polar.R.determinant() < 0) {
    if (reflections == ReflectionPolicy::refuse) throw mirror_error(A);
    // U V^T with u_min negated is U V^T (I - 2 v_min v_min^T), and then S becomes V diag(.., -s_min) V^T.
    const Eigen::SelfAdjointEigenSolver<Mat> eig(polar.S);
    const auto v = eig.eigenvectors().col(0).eval();
    const Mat H = Mat::Identity(dim, dim) - 2 * v * v.transpose();
    polar.R = Mat(polar.R * H);
    polar.S = symmetric_part(Mat(H * polar.S));
    polar.flipped = true;
  }
  return polar;
}

}  // namespace

PolarDecomposition polar_higham(const Eigen::MatrixXd& A, ReflectionPolicy reflections) {
  check_transform(A, "polar_higham");
  std::optional<Factors<Eigen::MatrixXd>> polar = newton_polar(A, reflections);
  if (!polar) return polar_svd(A, reflections);
  PolarDecomposition out;
  out.R = std::move(polar->R);
  out.S = std::move(polar->S);
  out.flipped = polar->flipped;
  return out;
}

template <int Dim>
FixedPolarDecomposition<Dim> polar_higham_fixed(const Eigen::Matrix<double, Dim, Dim>& A,
                                                ReflectionPolicy reflections) {
  static_assert(Dim == 2 || Dim == 3, "polar_higham_fixed: 2 by 2 or 3 by 3");
  using Mat = Eigen::Matrix<double, Dim, Dim>;
  if (!A.allFinite()) throw Error(Exit::data, "polar_higham: the matrix has NaN or infinite entries");
  FixedPolarDecomposition<Dim> out;
  if (const std::optional<Factors<Mat>> polar = newton_polar(A, reflections)) {
    out.R = polar->R;
    out.S = polar->S;
    out.flipped = polar->flipped;
    return out;
  }
  const PolarDecomposition polar = polar_svd(Eigen::MatrixXd(A), reflections);
  out.R = polar.R;
  out.S = polar.S;
  out.flipped = polar.flipped;
  return out;
}

template FixedPolarDecomposition<2> polar_higham_fixed<2>(const Eigen::Matrix2d&, ReflectionPolicy);
template FixedPolarDecomposition<3> polar_higham_fixed<3>(const Eigen::Matrix3d&, ReflectionPolicy);

SvdRotations svd_rotations(const Eigen::MatrixXd& A, ReflectionPolicy reflections) {
  check_transform(A, "svd_rotations");
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::MatrixXd U = svd.matrixU(), V = svd.matrixV();
  Eigen::VectorXd sigma = svd.singularValues();
  const Eigen::Index last = A.rows() - 1;
  const bool u_reflects = U.determinant() < 0, v_reflects = V.determinant() < 0;
  SvdRotations out;
  if (u_reflects && v_reflects) {
    U.col(last) *= -1;
    V.col(last) *= -1;
  } else if (u_reflects || v_reflects) {
    if (sigma(last) > kSingular * sigma(0)) {
      if (reflections == ReflectionPolicy::refuse) throw mirror_error(A);
      out.flipped = true;
    }
    (u_reflects ? U : V).col(last) *= -1;
    sigma(last) *= -1;
  }
  out.Ra = U;
  out.d = sigma;
  out.Rb = V.transpose();
  return out;
}

double rotation_angle(const Eigen::MatrixXd& R, int turns) {
  check_transform(R, "rotation_angle");
  if (!(R.determinant() > 0))
    throw Error(Exit::software, "rotation_angle: the matrix is a reflection (det < 0), which has no rotation angle");
  const double extra = 2 * kPi * turns;
  if (R.rows() == 2) return std::atan2(R(1, 0), R(0, 0)) + extra;
  return axis_angle(R).angle() + extra;
}

Eigen::MatrixXd rotation_power(const Eigen::MatrixXd& R, double t, int turns) {
  const double angle = t * rotation_angle(R, turns);
  if (R.rows() == 2) return rotation_2d(angle);
  return Eigen::AngleAxisd(angle, axis_angle(R).axis()).toRotationMatrix();
}

AffinePlan make_affine_plan(const Eigen::MatrixXd& V0, const Eigen::MatrixXd& V1, const AffineOptions& options) {
  const AffineFit fit = fit_affine(V0, V1, options.fit, options.rank_tolerance);
  AffinePlan plan;
  plan.dim = static_cast<int>(V0.cols());
  plan.rank = fit.rank;
  plan.c0 = fit.c0;
  plan.c1 = fit.c1;
  plan.A = fit.A;
  plan.E = fit.E;
  const PolarDecomposition polar = polar_svd(fit.A, options.reflections);
  plan.R = polar.R;
  plan.S = polar.S;
  plan.flipped = polar.flipped;
  const SvdRotations rotations = svd_rotations(fit.A, options.reflections);
  plan.Ra = rotations.Ra;
  plan.d = rotations.d;
  plan.Rb = rotations.Rb;
  plan.decomposition = options.decomposition;
  plan.turns = options.turns;
  return plan;
}

Eigen::MatrixXd interpolated_affine(const AffinePlan& plan, double t) {
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(plan.dim, plan.dim);
  switch (plan.decomposition) {
    case Decomposition::linear:
      return (1 - t) * I + t * plan.A;
    case Decomposition::svd: {
      const Eigen::VectorXd scales = (1 - t) * Eigen::VectorXd::Ones(plan.dim) + t * plan.d;
      return rotation_power(plan.Ra, t, plan.turns) * scales.asDiagonal() * rotation_power(plan.Rb, t);
    }
    case Decomposition::polar:
      break;
  }
  return rotation_power(plan.R, t, plan.turns) * ((1 - t) * I + t * plan.S);
}

Eigen::MatrixXd affine_frame_matrix(const AffinePlan& plan, double t) {
  const Eigen::MatrixXd At = interpolated_affine(plan, t);
  const Eigen::VectorXd ct = ((1 - t) * plan.c0 + t * plan.c1).transpose();
  Eigen::MatrixXd M(plan.dim, plan.dim + 1);
  M.leftCols(plan.dim) = At;
  M.col(plan.dim) = ct - At * plan.c0.transpose();
  return M;
}

std::vector<double> affine_frames_reference(const AffinePlan& plan, const Eigen::MatrixXd& V0,
                                            const std::vector<double>& ts) {
  if (V0.rows() != plan.E.rows() || V0.cols() != plan.dim)
    throw Error(Exit::data, "the source is " + size_text(V0) + " but the plan was made for " +
                                std::to_string(plan.E.rows()) + " by " + std::to_string(plan.dim));
  const std::size_t values = static_cast<std::size_t>(V0.size());
  std::vector<double> frames(ts.size() * values);
  for (std::size_t f = 0; f < ts.size(); ++f) {
    const double t = ts[f];
    if (!std::isfinite(t)) throw Error(Exit::data, "frame " + std::to_string(f) + " has a non-finite t");
    const Eigen::MatrixXd M = affine_frame_matrix(plan, t);
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> frame =
        ((V0 * M.leftCols(plan.dim).transpose()).rowwise() + M.col(plan.dim).transpose()) + t * plan.E;
    std::copy(frame.data(), frame.data() + values, frames.begin() + static_cast<std::ptrdiff_t>(f * values));
  }
  return frames;
}

}  // namespace morphcl
