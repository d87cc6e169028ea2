// The host mathematics of orientation-aware interpolation: fits, polar decompositions, A(t), the frame reference.
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <limits>

#include "morphcl/frames.hpp"
#include "morphcl/methods/affine_math.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

// Exact up to rounding: a few hundred ulps of the quantities involved.
constexpr double kExact = 1e-12;
// The normal equations square the condition number, so they agree with the SVD to fewer digits.
constexpr double kFitsAgree = 1e-10;
// The reversed plan refits the inverse map, whose rounding differs from the forward one's.
constexpr double kSymmetric = 1e-9;

double degrees(double d) { return d * kPi / 180; }

double max_abs(const Eigen::MatrixXd& M) { return M.size() ? M.cwiseAbs().maxCoeff() : 0.0; }

Eigen::MatrixXd random_rotation(std::mt19937& rng, int dim) {
  if (dim == 2) {
    const double a = std::uniform_real_distribution<double>(-kPi, kPi)(rng);
    Eigen::MatrixXd R(2, 2);
    R << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
    return R;
  }
  std::normal_distribution<double> n;
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

Eigen::Vector3d random_axis(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
}

// A rotation times an upper-triangular shear-and-scale with diagonal in [0.5, 2]: det > 0, condition <= ~16.
Eigen::MatrixXd random_affine(std::mt19937& rng, int dim) {
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(dim, dim);
  std::uniform_real_distribution<double> scale(0.5, 2), shear(-0.5, 0.5);
  for (int i = 0; i < dim; ++i) {
    K(i, i) = scale(rng);
    for (int j = i + 1; j < dim; ++j) K(i, j) = shear(rng);
  }
  return random_rotation(rng, dim) * K;
}

// Entries in [-1, 1], resampled until the condition number is at most 100.
Eigen::MatrixXd random_well_conditioned(std::mt19937& rng, int dim) {
  for (;;) {
    const Eigen::MatrixXd A = random_matrix(rng, dim, dim, -1, 1);
    const Eigen::VectorXd s = Eigen::JacobiSVD<Eigen::MatrixXd>(A).singularValues();
    if (s(dim - 1) * 100 >= s(0)) return A;
  }
}

Eigen::MatrixXd frame(const std::vector<double>& frames, int f, Eigen::Index n, Eigen::Index dim) {
  Eigen::MatrixXd V(n, dim);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index c = 0; c < dim; ++c) V(i, c) = frames[static_cast<std::size_t>((f * n + i) * dim + c)];
  return V;
}

double polygon_area(const Eigen::MatrixXd& V) {
  double twice = 0;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const Eigen::Index j = (i + 1) % V.rows();
    twice += V(i, 0) * V(j, 1) - V(j, 0) * V(i, 1);
  }
  return twice / 2;
}

Eigen::MatrixXd rotation_2d(double a) {
  Eigen::MatrixXd R(2, 2);
  R << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return R;
}

std::vector<double> samples(int n) {
  std::vector<double> ts(n);
  for (int k = 0; k < n; ++k) ts[k] = static_cast<double>(k) / (n - 1);
  return ts;
}

// #V by 3 vertices in the plane z = 0.
Eigen::MatrixXd planar_mesh(std::mt19937& rng, int n) {
  Eigen::MatrixXd V = random_matrix(rng, n, 3, -10, 10);
  V.col(2).setZero();
  return V;
}

}  // namespace

TEST_CASE("affine: normal equations and SVD fits agree on well-conditioned shapes", "[affine]") {
  const unsigned seed = test_seed(401);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int dim : {2, 3})
    for (int n : {7, 93, 1000}) {
      INFO("dim " << dim << ", #V " << n);
      const Eigen::MatrixXd V0 = random_matrix(rng, n, dim, -10, 10), V1 = random_matrix(rng, n, dim, -5, 15);
      const AffineFit a = fit_affine(V0, V1, FitMethod::normal_equations);
      const AffineFit b = fit_affine(V0, V1, FitMethod::svd);
      CHECK(a.rank == dim);
      CHECK(b.rank == dim);
      CHECK(max_abs(a.A - b.A) < kFitsAgree * max_abs(b.A));
      CHECK(max_abs(a.E - b.E) < kFitsAgree * max_abs(V1));
      CHECK(max_abs(a.c0 - V0.colwise().mean()) < kExact * max_abs(V0));
      // The residual of a least-squares fit is orthogonal to the centred source.
      const Eigen::MatrixXd P = V0.rowwise() - b.c0;
      CHECK(max_abs(P.transpose() * b.E) < kExact * n * max_abs(V0) * max_abs(V1));
    }
}

TEST_CASE("affine: the fit recovers a known affine map with zero residual", "[affine]") {
  const unsigned seed = test_seed(402);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int dim : {2, 3})
    for (int n : {7, 93, 1000})
      for (FitMethod method : {FitMethod::svd, FitMethod::normal_equations}) {
        INFO("dim " << dim << ", #V " << n << ", normal equations " << (method == FitMethod::normal_equations));
        const Eigen::MatrixXd B = random_affine(rng, dim);
        const Eigen::RowVectorXd shift = random_matrix(rng, 1, dim, -20, 20);
        const Eigen::MatrixXd V0 = random_matrix(rng, n, dim, -10, 10);
        const Eigen::MatrixXd V1 = (V0 * B.transpose()).rowwise() + shift;
        const AffineFit fit = fit_affine(V0, V1, method);
        CHECK(max_abs(fit.A - B) < kExact * max_abs(B));
        CHECK(max_abs(fit.E) < kExact * max_abs(V1));
        CHECK(max_abs(fit.c1 - fit.c0 * B.transpose() - shift) < kExact * max_abs(V1));
      }
}

TEST_CASE("affine: a planar 3-D mesh fits its rotated, scaled copy", "[affine]") {
  const unsigned seed = test_seed(403);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Eigen::Vector3d normal(0, 0, 1);
  for (int n : {3, 7, 93, 1000}) {
    INFO("#V " << n);
    const Eigen::MatrixXd V0 = planar_mesh(rng, n);
    const Eigen::MatrixXd R = random_rotation(rng, 3);
    const double s = 1.7;
    const Eigen::MatrixXd V1 = (V0 * (s * R).transpose()).rowwise() + Eigen::RowVector3d(4, -1, 9);
    const AffinePlan plan = make_affine_plan(V0, V1);
    CHECK(plan.rank == 2);
    REQUIRE(plan.A.allFinite());
    // The completion sends the normal to the target's normal with the in-plane scale: the whole similarity.
    CHECK(max_abs(plan.A - s * R) < kExact * s);
    const Eigen::Vector3d target_normal = R * normal;
    CHECK((plan.A * normal).normalized().dot(target_normal) > 1 - kExact);
    CHECK(plan.A.determinant() > 0);
    const auto frames = affine_frames_reference(plan, V0, {0.0, 0.5, 1.0});
    CHECK(max_abs(frame(frames, 0, n, 3) - V0) < kExact * max_abs(V0));
    CHECK(max_abs(frame(frames, 2, n, 3) - V1) < kExact * max_abs(V1));
    CHECK(frame(frames, 1, n, 3).allFinite());
  }
}

TEST_CASE("affine: a planar mesh and a sheared or mirrored planar target map normal to normal", "[affine]") {
  const unsigned seed = test_seed(404);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const int n = 93;
  const Eigen::MatrixXd V0 = (planar_mesh(rng, n).rowwise() + Eigen::RowVector3d(0, 0, 7.3));
  for (bool mirrored : {false, true}) {
    INFO("mirrored in the plane " << mirrored);
    Eigen::MatrixXd B = random_affine(rng, 3);
    if (mirrored) B.col(0) *= -1;
    const Eigen::MatrixXd V1 = V0 * B.transpose();
    const AffinePlan plan = make_affine_plan(V0, V1);
    CHECK(plan.rank == 2);
    CHECK_FALSE(plan.flipped);
    const Eigen::Vector3d target_normal = Eigen::Vector3d(B.col(0)).cross(Eigen::Vector3d(B.col(1))).normalized();
    const double alignment = (plan.A * Eigen::Vector3d(0, 0, 1)).normalized().dot(target_normal);
    CHECK(std::abs(alignment) > 1 - kExact);
    CHECK(plan.A.determinant() > 0);
    // In the plane, A is B: the fitted part is exact.
    CHECK(max_abs((plan.A - B).leftCols(2)) < kExact * max_abs(B));
    const auto frames = affine_frames_reference(plan, V0, samples(5));
    CHECK(max_abs(frame(frames, 4, n, 3) - V1) < kExact * max_abs(V1));
  }
}

TEST_CASE("affine: collinear points fit their rotated, scaled copy", "[affine]") {
  const unsigned seed = test_seed(405);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int dim : {2, 3})
    for (int n : {2, 7, 93}) {
      INFO("dim " << dim << ", #V " << n);
      const Eigen::VectorXd direction = random_matrix(rng, dim, 1, -1, 1).col(0).normalized();
      // Spread along the line: two random points close together would make a short, ill-conditioned segment.
      const Eigen::VectorXd along =
          Eigen::VectorXd::LinSpaced(n, -10, 10) + random_matrix(rng, n, 1, -1, 1).col(0) * (5.0 / n);
      const Eigen::MatrixXd V0 = (along * direction.transpose()).rowwise() + random_matrix(rng, 1, dim, -5, 5).row(0);
      const Eigen::MatrixXd R = random_rotation(rng, dim);
      const double s = 0.6;
      const Eigen::MatrixXd V1 = V0 * (s * R).transpose();
      const AffinePlan plan = make_affine_plan(V0, V1);
      CHECK(plan.rank == 1);
      REQUIRE(plan.A.allFinite());
      CHECK(max_abs(plan.A * direction - s * R * direction) < kExact);
      // A similarity: A^T A = s^2 I, det A > 0 (in 2-D the whole s R).
      CHECK(max_abs(plan.A.transpose() * plan.A - s * s * Eigen::MatrixXd::Identity(dim, dim)) < kExact);
      CHECK(plan.A.determinant() > 0);
      if (dim == 2) CHECK(max_abs(plan.A - s * R) < kExact);
      const auto frames = affine_frames_reference(plan, V0, {0.0, 0.5, 1.0});
      CHECK(max_abs(frame(frames, 2, n, dim) - V1) < kExact * max_abs(V1));
      CHECK(frame(frames, 1, n, dim).allFinite());
    }
}

TEST_CASE("affine: the normal equations refuse flat sources instead of returning garbage", "[affine]") {
  const unsigned seed = test_seed(406);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Eigen::MatrixXd plane = planar_mesh(rng, 93);
  require_error([&] { fit_affine(plane, plane * random_affine(rng, 3), FitMethod::normal_equations); }, Exit::data,
                {"normal equations", "2 of 3"});
  Eigen::MatrixXd line = random_matrix(rng, 7, 2, -10, 10);
  line.col(1) = 2 * line.col(0);
  require_error([&] { fit_affine(line, line, FitMethod::normal_equations); }, Exit::data,
                {"normal equations", "1 of 2"});
  // Nearly flat within sqrt(rank_tolerance): the SVD fits it, the normal equations say no.
  Eigen::MatrixXd thin = plane;
  thin.col(2) = random_matrix(rng, 93, 1, -1e-6, 1e-6);
  CHECK(fit_affine(thin, thin, FitMethod::svd).rank == 3);
  require_error([&] { fit_affine(thin, thin, FitMethod::normal_equations); }, Exit::data, {"normal equations"});
}

TEST_CASE("affine: a single vertex, or vertices at one point, is a pure translation", "[affine]") {
  for (FitMethod method : {FitMethod::svd, FitMethod::normal_equations}) {
    INFO("normal equations " << (method == FitMethod::normal_equations));
    const Eigen::MatrixXd V0 = Eigen::RowVector3d(1, 2, 3), V1 = Eigen::RowVector3d(-3, 0, 5);
    AffineOptions options;
    options.fit = method;
    const AffinePlan plan = make_affine_plan(V0, V1, options);
    CHECK(plan.rank == 0);
    CHECK(plan.A == Eigen::MatrixXd::Identity(3, 3));
    const auto frames = affine_frames_reference(plan, V0, {0.0, 0.25, 1.0});
    CHECK(max_abs(frame(frames, 1, 1, 3) - (0.75 * V0 + 0.25 * V1)) < kExact);
    CHECK(max_abs(frame(frames, 2, 1, 3) - V1) < kExact);
    const unsigned seed = test_seed(417);
    INFO("seed " << seed);
    std::mt19937 rng(seed);
    const Eigen::MatrixXd same = Eigen::MatrixXd::Constant(5, 2, 0.1);
    const AffineFit point = fit_affine(same, random_matrix(rng, 5, 2, 0, 1), method);
    CHECK(point.rank == 0);
    CHECK(point.A == Eigen::MatrixXd::Identity(2, 2));
  }
}

TEST_CASE("affine: polar and SVD decompositions agree to 1e-12", "[affine]") {
  const unsigned seed = test_seed(407);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int dim : {2, 3}) {
    INFO("dim " << dim);
    double agree = 0, orthogonal = 0, det_error = 0, symmetric = 0, product = 0;
    int positive_definite = 0, positive = 0, one_negative = 0, negative = 0;
    for (int k = 0; k < 200; ++k) {
      const Eigen::MatrixXd A = random_well_conditioned(rng, dim);
      const PolarDecomposition a = polar_svd(A, ReflectionPolicy::flip_smallest);
      const PolarDecomposition b = polar_higham(A, ReflectionPolicy::flip_smallest);
      CHECK(a.flipped == (A.determinant() < 0));
      CHECK(b.flipped == a.flipped);
      agree = std::max({agree, max_abs(a.R - b.R), max_abs(a.S - b.S) / max_abs(A)});
      for (const PolarDecomposition* p : {&a, &b}) {
        orthogonal = std::max(orthogonal, max_abs(p->R.transpose() * p->R - Eigen::MatrixXd::Identity(dim, dim)));
        det_error = std::max(det_error, std::abs(p->R.determinant() - 1));
        symmetric = std::max(symmetric, max_abs(p->S - p->S.transpose()));
        product = std::max(product, max_abs(p->R * p->S - A) / max_abs(A));
        const Eigen::VectorXd lambda = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(p->S).eigenvalues();
        if (A.determinant() > 0) {
          ++positive;
          positive_definite += lambda(0) > 0;
        } else {
          ++negative;
          one_negative += lambda(0) < 0 && lambda(1) > 0;
        }
      }
    }
    CHECK(agree < kExact);
    CHECK(orthogonal < kExact);
    CHECK(det_error < kExact);
    CHECK(symmetric == 0);
    CHECK(product < kExact);
    CHECK(positive_definite == positive);
    CHECK(one_negative == negative);
    CHECK(positive > 0);
    CHECK(negative > 0);
  }
}

TEST_CASE("affine: polar_higham hands singular matrices to polar_svd", "[affine]") {
  Eigen::MatrixXd A(3, 3);
  A << 1, 2, 3, 2, 4, 6, -1, 0, 1;  // rank 2, det 0
  const PolarDecomposition a = polar_svd(A), b = polar_higham(A);
  CHECK_FALSE(a.flipped);
  CHECK(max_abs(a.R - b.R) == 0);
  CHECK(std::abs(b.R.determinant() - 1) < kExact);
  CHECK(max_abs(b.R * b.S - A) < kExact * max_abs(A));
  CHECK(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(b.S).eigenvalues()(0) > -kExact);
}

// polar_higham_fixed<Dim> on A against polar_higham and polar_svd, with its own invariants; returns the worst
// disagreement (R entries, and S entries over max |A|).
template <int Dim>
double fixed_polar_disagreement(const Eigen::MatrixXd& A, ReflectionPolicy reflections) {
  const FixedPolarDecomposition<Dim> fixed = polar_higham_fixed<Dim>(Eigen::Matrix<double, Dim, Dim>(A), reflections);
  const PolarDecomposition dynamic = polar_higham(A, reflections), svd = polar_svd(A, reflections);
  CHECK(fixed.flipped == svd.flipped);
  const Eigen::MatrixXd R = fixed.R, S = fixed.S;
  CHECK(std::abs(R.determinant() - 1) < kExact);
  CHECK(max_abs(R.transpose() * R - Eigen::MatrixXd::Identity(Dim, Dim)) < kExact);
  CHECK(max_abs(S - S.transpose()) == 0);
  CHECK(max_abs(R * S - A) < kExact * max_abs(A));
  return std::max({max_abs(R - dynamic.R), max_abs(R - svd.R), max_abs(S - dynamic.S) / max_abs(A),
                   max_abs(S - svd.S) / max_abs(A)});
}

TEST_CASE("affine: polar_higham_fixed agrees with polar_higham and polar_svd in 2-D and 3-D", "[affine]") {
  const unsigned seed = test_seed(418);
  INFO("seed " << seed << ", tolerance kExact = " << kExact);
  std::mt19937 rng(seed);
  double worst = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::MatrixXd A2 = random_well_conditioned(rng, 2), A3 = random_well_conditioned(rng, 3);
    const ReflectionPolicy policy = ReflectionPolicy::flip_smallest;
    worst = std::max({worst, fixed_polar_disagreement<2>(A2, policy), fixed_polar_disagreement<3>(A3, policy)});
    // A rotation times a stretch near the identity, as the ARAP plan's triangles are: refused policy, no flip.
    const Eigen::MatrixXd B3 = random_rotation(rng, 3) * (Eigen::MatrixXd::Identity(3, 3) +
                                                          0.1 * random_matrix(rng, 3, 3, -1, 1));
    worst = std::max(worst, fixed_polar_disagreement<3>(B3, ReflectionPolicy::refuse));
  }
  CHECK(worst < kExact);
  // A singular matrix goes to polar_svd, as polar_higham sends it.
  Eigen::Matrix3d singular;
  singular << 1, 2, 3, 2, 4, 6, -1, 0, 1;
  const FixedPolarDecomposition<3> handed = polar_higham_fixed<3>(singular);
  CHECK(max_abs(Eigen::MatrixXd(handed.R) - polar_svd(Eigen::MatrixXd(singular)).R) == 0);
  // A reflection is refused, a NaN named.
  Eigen::Matrix2d mirror;
  mirror << -1, 0.2, 0.1, 1.3;
  require_error([&] { polar_higham_fixed<2>(mirror); }, Exit::data, {"mirror", "reflection"});
  Eigen::Matrix3d nan = Eigen::Matrix3d::Identity();
  nan(1, 2) = std::numeric_limits<double>::quiet_NaN();
  require_error([&] { polar_higham_fixed<3>(nan); }, Exit::data, {"NaN"});
}

TEST_CASE("affine: mirror images are refused, or flipped on request", "[affine]") {
  const unsigned seed = test_seed(408);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int dim : {2, 3}) {
    INFO("dim " << dim);
    Eigen::MatrixXd A = random_affine(rng, dim);
    A.row(0) *= -1;
    require_error([&] { polar_svd(A); }, Exit::data, {"mirror", "reflection"});
    require_error([&] { polar_higham(A); }, Exit::data, {"mirror", "reflection"});
    require_error([&] { svd_rotations(A); }, Exit::data, {"mirror", "reflection"});
    const Eigen::MatrixXd V0 = random_matrix(rng, 93, dim, -10, 10), V1 = V0 * A.transpose();
    for (Decomposition d : {Decomposition::polar, Decomposition::svd, Decomposition::linear}) {
      AffineOptions options;
      options.decomposition = d;
      require_error([&] { make_affine_plan(V0, V1, options); }, Exit::data, {"mirror", "reflection"});
    }
    for (const PolarDecomposition& p : {polar_svd(A, ReflectionPolicy::flip_smallest),
                                        polar_higham(A, ReflectionPolicy::flip_smallest)}) {
      CHECK(p.flipped);
      CHECK(std::abs(p.R.determinant() - 1) < kExact);
      CHECK(max_abs(p.R * p.S - A) < kExact * max_abs(A));
    }
    const SvdRotations r = svd_rotations(A, ReflectionPolicy::flip_smallest);
    CHECK(r.flipped);
    CHECK(std::abs(r.Ra.determinant() - 1) < kExact);
    CHECK(std::abs(r.Rb.determinant() - 1) < kExact);
    CHECK(max_abs(r.Ra * r.d.asDiagonal() * r.Rb - A) < kExact * max_abs(A));
    AffineOptions options;
    options.reflections = ReflectionPolicy::flip_smallest;
    const AffinePlan plan = make_affine_plan(V0, V1, options);
    CHECK(plan.flipped);
    const auto frames = affine_frames_reference(plan, V0, {1.0});
    CHECK(max_abs(frame(frames, 0, 93, dim) - V1) < kExact * max_abs(V1));
    require_error([&] { rotation_angle(A); }, Exit::software, {"reflection"});
  }
}

TEST_CASE("affine: every decomposition runs from I at t = 0 to A at t = 1", "[affine]") {
  const unsigned seed = test_seed(409);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int dim : {2, 3})
    for (Decomposition d : {Decomposition::polar, Decomposition::svd, Decomposition::linear}) {
      INFO("dim " << dim << ", decomposition " << static_cast<int>(d));
      for (int k = 0; k < 20; ++k) {
        const Eigen::MatrixXd B = random_affine(rng, dim);
        const Eigen::MatrixXd V0 = random_matrix(rng, 7, dim, -10, 10), V1 = V0 * B.transpose();
        AffineOptions options;
        options.decomposition = d;
        const AffinePlan plan = make_affine_plan(V0, V1, options);
        CHECK(interpolated_affine(plan, 0) == Eigen::MatrixXd::Identity(dim, dim));
        CHECK(max_abs(interpolated_affine(plan, 1) - plan.A) < kExact * max_abs(plan.A));
        if (d == Decomposition::linear)
          for (double t : {0.25, 0.5, 0.9}) {
            const Eigen::MatrixXd want = (1 - t) * Eigen::MatrixXd::Identity(dim, dim) + t * plan.A;
            CHECK(max_abs(interpolated_affine(plan, t) - want) == 0);
          }
      }
    }
}

TEST_CASE("affine: frames reproduce both shapes at t = 0 and t = 1", "[affine]") {
  const unsigned seed = test_seed(410);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int dim : {2, 3})
    for (int n : {7, 93, 1000})
      for (Decomposition d : {Decomposition::polar, Decomposition::svd, Decomposition::linear}) {
        INFO("dim " << dim << ", #V " << n << ", decomposition " << static_cast<int>(d));
        const Eigen::MatrixXd V0 = random_matrix(rng, n, dim, -10, 10);
        // An affine image plus a non-affine part, far from the origin; the fit may come out a reflection.
        const Eigen::MatrixXd V1 = ((V0 * random_affine(rng, dim).transpose()).rowwise() +
                                    random_matrix(rng, 1, dim, 50, 60).row(0)) +
                                   random_matrix(rng, n, dim, -3, 3);
        AffineOptions options;
        options.decomposition = d;
        options.reflections = ReflectionPolicy::flip_smallest;
        const AffinePlan plan = make_affine_plan(V0, V1, options);
        CHECK(max_abs(plan.E) > 0.1);
        const auto frames = affine_frames_reference(plan, V0, {0.0, 0.3, 1.0});
        CHECK(max_abs(frame(frames, 0, n, dim) - V0) < kExact * max_abs(V0));
        CHECK(max_abs(frame(frames, 2, n, dim) - V1) < kExact * max_abs(V1));
        // The frame matrix is the documented v_f = A(t) (v0 - c0) + c(t) + t e.
        const double t = 0.3;
        const Eigen::MatrixXd want = (((V0.rowwise() - plan.c0) * interpolated_affine(plan, t).transpose()).rowwise() +
                                      ((1 - t) * plan.c0 + t * plan.c1)) +
                                     t * plan.E;
        CHECK(max_abs(frame(frames, 1, n, dim) - want) < kExact * max_abs(V1));
      }
}

TEST_CASE("affine: the plan B to A at 1 - t makes the frame of A to B at t", "[affine]") {
  const unsigned seed = test_seed(411);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int dim : {2, 3})
    for (Decomposition d : {Decomposition::polar, Decomposition::linear}) {
      INFO("dim " << dim << ", decomposition " << static_cast<int>(d));
      double worst = 0;
      for (int k = 0; k < 20; ++k) {
        const Eigen::MatrixXd V0 = random_matrix(rng, 93, dim, -10, 10);
        const Eigen::MatrixXd V1 = (V0 * random_affine(rng, dim).transpose()).rowwise() +
                                   random_matrix(rng, 1, dim, -20, 20).row(0);
        AffineOptions options;
        options.decomposition = d;
        const AffinePlan forward = make_affine_plan(V0, V1, options), backward = make_affine_plan(V1, V0, options);
        const std::vector<double> ts = samples(11);
        std::vector<double> reversed(ts.rbegin(), ts.rend());
        const auto a = affine_frames_reference(forward, V0, ts), b = affine_frames_reference(backward, V1, reversed);
        for (std::size_t j = 0; j < a.size(); ++j) worst = std::max(worst, std::abs(a[j] - b[j]));
      }
      CHECK(worst < kSymmetric);
    }
}

TEST_CASE("affine: rotation angle and scales change monotonically and A(t) never reflects", "[affine]") {
  const unsigned seed = test_seed(412);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const std::vector<double> ts = samples(101);
  for (int dim : {2, 3}) {
    INFO("dim " << dim);
    double angle_error = 0, axis_error = 0, min_det = std::numeric_limits<double>::infinity();
    bool angle_monotone = true, scales_monotone = true;
    for (int k = 0; k < 50; ++k) {
      const Eigen::MatrixXd B = random_affine(rng, dim);
      const Eigen::MatrixXd V0 = random_matrix(rng, 7, dim, -10, 10), V1 = V0 * B.transpose();
      const AffinePlan plan = make_affine_plan(V0, V1);
      const double theta = rotation_angle(plan.R);
      const Eigen::VectorXd lambda = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(plan.S).eigenvalues();
      double previous_angle = 0;
      Eigen::VectorXd previous_scales = Eigen::VectorXd::Ones(dim);
      for (double t : ts) {
        const Eigen::MatrixXd Rt = rotation_power(plan.R, t);
        const double angle = rotation_angle(Rt);
        angle_error = std::max(angle_error, std::abs(angle - t * theta));
        if (dim == 3 && t > 0.1) {
          const Eigen::Vector3d axis = Eigen::AngleAxisd(Eigen::Matrix3d(Rt)).axis();
          axis_error = std::max(axis_error, (axis - Eigen::AngleAxisd(Eigen::Matrix3d(plan.R)).axis()).norm());
        }
        angle_monotone = angle_monotone && std::abs(angle) >= std::abs(previous_angle) - kExact;
        previous_angle = angle;
        const Eigen::MatrixXd stretch = (1 - t) * Eigen::MatrixXd::Identity(dim, dim) + t * plan.S;
        const Eigen::VectorXd scales = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(stretch).eigenvalues();
        for (int j = 0; j < dim; ++j)
          scales_monotone = scales_monotone && (scales(j) - previous_scales(j)) * (lambda(j) - 1) >= -kExact;
        previous_scales = scales;
        for (Decomposition d : {Decomposition::polar, Decomposition::svd}) {
          AffinePlan variant = plan;
          variant.decomposition = d;
          min_det = std::min(min_det, interpolated_affine(variant, t).determinant());
        }
      }
    }
    CHECK(angle_error < kExact);
    CHECK(axis_error < kExact);
    CHECK(angle_monotone);
    CHECK(scales_monotone);
    CHECK(min_det > 0);
  }
}

TEST_CASE("affine: squares rotated by 180 degrees keep their area with polar and collapse with linear", "[affine]") {
  Eigen::MatrixXd square(4, 2);
  square << 0, 0, 2, 0, 2, 2, 0, 2;
  const Eigen::MatrixXd turned = (-square).rowwise() + Eigen::RowVector2d(10, 3);
  const double area = polygon_area(square);
  REQUIRE(polygon_area(turned) == Approx(area));
  const std::vector<double> ts = samples(101);
  AffineOptions options;
  const AffinePlan polar = make_affine_plan(square, turned, options);
  CHECK(std::abs(std::abs(rotation_angle(polar.R)) - kPi) < kExact);
  const auto frames = affine_frames_reference(polar, square, ts);
  double worst = 0;
  for (int f = 0; f < 101; ++f) worst = std::max(worst, std::abs(polygon_area(frame(frames, f, 4, 2)) - area));
  CHECK(worst < kExact * area);
  options.decomposition = Decomposition::linear;
  const AffinePlan linear = make_affine_plan(square, turned, options);
  const auto middle = affine_frames_reference(linear, square, {0.5});
  CHECK(std::abs(polygon_area(frame(middle, 0, 4, 2))) < kExact * area);
  // Linear collapses to the midpoint of the centroids.
  CHECK(max_abs(frame(middle, 0, 4, 2).rowwise() - 0.5 * (polar.c0 + polar.c1)) < kExact);
}

TEST_CASE("affine: a 170 degree turn in 3-D passes 85 degrees about the same axis at t = 1/2", "[affine]") {
  const unsigned seed = test_seed(413);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Eigen::Vector3d axis = random_axis(rng);
  const Eigen::MatrixXd R = Eigen::AngleAxisd(degrees(170), axis).toRotationMatrix();
  const Eigen::MatrixXd V0 = random_matrix(rng, 93, 3, -10, 10), V1 = V0 * R.transpose();
  const AffinePlan plan = make_affine_plan(V0, V1);
  CHECK(std::abs(rotation_angle(plan.R) - degrees(170)) < kExact);
  const Eigen::MatrixXd half = Eigen::AngleAxisd(degrees(85), axis).toRotationMatrix();
  CHECK(max_abs(interpolated_affine(plan, 0.5) - half) < kExact);
}

TEST_CASE("affine: extra turns take the long way round", "[affine]") {
  const unsigned seed = test_seed(414);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Eigen::MatrixXd V0 = random_matrix(rng, 7, 2, -10, 10), V1 = V0 * rotation_2d(degrees(90)).transpose();
  AffineOptions options;
  const AffinePlan short_way = make_affine_plan(V0, V1, options);
  CHECK(max_abs(interpolated_affine(short_way, 0.5) - rotation_2d(degrees(45))) < kExact);
  options.turns = 1;
  const AffinePlan long_way = make_affine_plan(V0, V1, options);
  CHECK(max_abs(interpolated_affine(long_way, 0.5) - rotation_2d(degrees(225))) < kExact);
  CHECK(max_abs(interpolated_affine(long_way, 1) - rotation_2d(degrees(90))) < kExact);
  options.turns = -1;
  const AffinePlan other_way = make_affine_plan(V0, V1, options);
  CHECK(max_abs(interpolated_affine(other_way, 0.5) - rotation_2d(degrees(-135))) < kExact);
  // In 3-D a turn adds 2 pi about the same axis.
  const Eigen::Vector3d axis = random_axis(rng);
  const Eigen::MatrixXd R = Eigen::AngleAxisd(degrees(60), axis).toRotationMatrix();
  CHECK(max_abs(rotation_power(R, 0.5, 1) - Eigen::AngleAxisd(degrees(210), axis).toRotationMatrix()) < kExact);
}

TEST_CASE("affine: the svd variant runs through rotations and positive scales", "[affine]") {
  const unsigned seed = test_seed(415);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int dim : {2, 3}) {
    INFO("dim " << dim);
    const Eigen::MatrixXd B = random_affine(rng, dim);
    const SvdRotations r = svd_rotations(B);
    CHECK_FALSE(r.flipped);
    CHECK(std::abs(r.Ra.determinant() - 1) < kExact);
    CHECK(std::abs(r.Rb.determinant() - 1) < kExact);
    CHECK((r.d.array() > 0).all());
    CHECK(max_abs(r.Ra * r.d.asDiagonal() * r.Rb - B) < kExact * max_abs(B));
  }
}

TEST_CASE("affine: bad inputs are refused with a reason", "[affine]") {
  const unsigned seed = test_seed(416);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Eigen::MatrixXd V0 = random_matrix(rng, 7, 3, -10, 10);
  require_error([&] { make_affine_plan(V0, random_matrix(rng, 8, 3, 0, 1)); }, Exit::data, {"7 by 3", "8 by 3"});
  require_error([&] { make_affine_plan(V0, random_matrix(rng, 7, 2, 0, 1)); }, Exit::data, {"7 by 2"});
  require_error([&] { make_affine_plan(random_matrix(rng, 7, 4, 0, 1), random_matrix(rng, 7, 4, 0, 1)); },
                Exit::data, {"dim 4"});
  require_error([&] { make_affine_plan(Eigen::MatrixXd(0, 3), Eigen::MatrixXd(0, 3)); }, Exit::data, {"no vertices"});
  Eigen::MatrixXd bad = V0;
  bad(3, 1) = std::numeric_limits<double>::quiet_NaN();
  require_error([&] { make_affine_plan(bad, V0); }, Exit::data, {"source", "NaN"});
  bad(3, 1) = std::numeric_limits<double>::infinity();
  require_error([&] { make_affine_plan(V0, bad); }, Exit::data, {"target", "infinite"});
  AffineOptions options;
  options.rank_tolerance = 0;
  require_error([&] { make_affine_plan(V0, V0, options); }, Exit::usage, {"rank tolerance"});
  const AffinePlan plan = make_affine_plan(V0, V0 * random_affine(rng, 3).transpose());
  require_error([&] { affine_frames_reference(plan, V0.topRows(6), {0.5}); }, Exit::data, {"6 by 3", "7 by 3"});
  require_error([&] { affine_frames_reference(plan, V0, {std::nan("")}); }, Exit::data, {"t"});
  require_error([&] { polar_svd(Eigen::MatrixXd::Identity(4, 4)); }, Exit::software, {"4 by 4"});
}
