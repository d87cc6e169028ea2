// The differential-coordinate morph (section 4.3): Laplacian invariants, transition states, anchors, the reference
// against the linear blend and against the Laplacian recomputed from the frames, and the local morph of figure 4.5.
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/methods/arap.hpp"
#include "morphcl/methods/differential.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

// An n by n grid in the plane z = 0, every square split along the same diagonal.
Shape flat_grid(int n) {
  Shape s;
  s.V.resize(n * n, 3);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) s.V.row(y * n + x) << 0.1 * x, 0.1 * y, 0.0;
  s.F.resize(2 * (n - 1) * (n - 1), 3);
  int f = 0;
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      const int a = y * n + x, b = a + 1, c = a + n, d = c + 1;
      s.F.row(f++) << a, b, d;
      s.F.row(f++) << a, d, c;
    }
  s.source = "<grid>";
  return s;
}

// Two copies of `one` in one mesh, the second moved along x.
Shape two_copies(const Shape& one, double shift) {
  Shape s;
  const int n = one.n_vertices();
  s.V.resize(2 * n, 3);
  s.V.topRows(n) = one.V;
  s.V.bottomRows(n) = one.V;
  s.V.bottomRows(n).col(0).array() += shift;
  s.F.resize(2 * one.n_faces(), 3);
  s.F.topRows(one.n_faces()) = one.F;
  s.F.bottomRows(one.n_faces()) = one.F.array() + n;
  return s;
}

Eigen::MatrixXd frame_of(const std::vector<double>& frames, int f, int n, int dim) {
  Eigen::MatrixXd X(n, dim);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < dim; ++c) X(i, c) = frames[(static_cast<std::size_t>(f) * n + i) * dim + c];
  return X;
}

double max_abs(const std::vector<double>& a) {
  double m = 0;
  for (double v : a) m = std::max(m, std::abs(v));
  return m;
}

// The worst |a - b| relative to the largest |b|.
double relative_error(const std::vector<double>& a, const std::vector<double>& b) {
  REQUIRE(a.size() == b.size());
  double worst = 0;
  for (std::size_t j = 0; j < a.size(); ++j) worst = std::max(worst, std::abs(a[j] - b[j]));
  return worst / std::max(max_abs(b), 1e-300);
}

// The linear blend (blend.hpp) with per-vertex transition states: weights (1 - t_i(f), t_i(f)).
std::vector<double> linear_blend(const Shape& A, const Shape& B, const Eigen::MatrixXd& state) {
  BlendProblem p;
  p.shapes = {A.V, B.V};
  const Eigen::Index n = A.V.rows();
  p.vertex_weights.resize(state.rows() * n, 2);
  for (Eigen::Index f = 0; f < state.rows(); ++f)
    for (Eigen::Index i = 0; i < n; ++i) {
      p.vertex_weights(f * n + i, 0) = 1 - state(f, i);
      p.vertex_weights(f * n + i, 1) = state(f, i);
    }
  return blend_reference(p, 0, static_cast<int>(state.rows()));
}

std::vector<std::set<int>> neighbours(const Eigen::MatrixXi& F, int n) {
  std::vector<std::set<int>> nb(n);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      nb[F(f, c)].insert(F(f, (c + 1) % 3));
      nb[F(f, (c + 1) % 3)].insert(F(f, c));
    }
  return nb;
}

// The umbrella operator written out: X_i minus the mean of its neighbours.
Eigen::MatrixXd umbrella(const std::vector<std::set<int>>& nb, const Eigen::MatrixXd& X) {
  Eigen::MatrixXd d(X.rows(), X.cols());
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    Eigen::RowVectorXd mean = Eigen::RowVectorXd::Zero(X.cols());
    for (int j : nb[i]) mean += X.row(j);
    d.row(i) = X.row(i) - mean / static_cast<double>(nb[i].size());
  }
  return d;
}

Shape jittered_sphere(std::mt19937& rng, int subdivisions) {
  Shape s = icosphere(subdivisions);
  s.V += random_matrix(rng, s.V.rows(), 3, -0.02, 0.02);
  return s;
}

// Every frame has one t for all vertices, drawn at random in [0, 1] (frame 0: t = 0, the last: t = 1).
Eigen::MatrixXd random_uniform_state(std::mt19937& rng, int n_frames, int n_vertices) {
  std::uniform_real_distribution<double> u(0, 1);
  Eigen::MatrixXd state(n_frames, n_vertices);
  for (int f = 0; f < n_frames; ++f) state.row(f).setConstant(f == 0 ? 0.0 : f + 1 == n_frames ? 1.0 : u(rng));
  return state;
}

}  // namespace

TEST_CASE("differential: Laplacians annihilate constants, K is symmetric and SPD when anchored", "[differential]") {
  const unsigned seed = test_seed(301);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape A = jittered_sphere(rng, 2), B = bumpy_copy(A, 0.3);
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(A.n_vertices());
  CHECK((uniform_laplacian(A.F, A.n_vertices()) * ones).cwiseAbs().maxCoeff() < 1e-12);
  CHECK((cotangent_laplacian(A.V, A.F) * ones).cwiseAbs().maxCoeff() < 1e-12);
  const Eigen::MatrixXd state = random_matrix(rng, 4, A.n_vertices(), 0, 1);
  for (auto kind : {LaplacianKind::uniform, LaplacianKind::cotangent})
    for (auto solve : {Solve::dirichlet, Solve::least_squares}) {
      INFO("laplacian " << static_cast<int>(kind) << ", solve " << static_cast<int>(solve));
      DifferentialOptions options;
      options.laplacian = kind;
      options.solve = solve;
      options.anchors = {5, 17, 100};
      const DifferentialPlan plan = make_differential_plan(A, B, state, options);
      CHECK(plan.n_anchors() == 3);
      CHECK(plan.n_free() == (solve == Solve::dirichlet ? A.n_vertices() - 3 : A.n_vertices()));
      const Eigen::SparseMatrix<double> K = plan.K;
      const Eigen::SparseMatrix<double> Kt = K.transpose();
      CHECK((K - Kt).norm() <= 1e-12 * K.norm());
      Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(K);
      REQUIRE(ldlt.info() == Eigen::Success);
      CHECK(ldlt.vectorD().minCoeff() > 0);
    }
}

TEST_CASE("differential: the interior of a flat grid has zero differential coordinates", "[differential]") {
  const int n = 9;
  const Shape grid = flat_grid(n);
  for (auto L : {uniform_laplacian(grid.F, grid.n_vertices()), cotangent_laplacian(grid.V, grid.F)}) {
    const Eigen::MatrixXd delta = L * grid.V;
    double worst = 0;
    for (int y = 1; y + 1 < n; ++y)
      for (int x = 1; x + 1 < n; ++x) worst = std::max(worst, delta.row(y * n + x).norm());
    CHECK(worst < 1e-12);
    CHECK(delta.row(0).norm() > 1e-3);  // a corner is not at its neighbours' mean
  }
}

TEST_CASE("differential: cotangent weights survive degenerate triangles", "[differential]") {
  const int n = 6;
  const Shape grid = flat_grid(n);
  // Vertex (2, 1) onto the midpoint of (3, 1) and (3, 2): a zero-area triangle and folded neighbours; vertex
  // (1, 3) onto (1, 4): a zero-length edge.
  Shape A = grid;
  A.V.row(1 * n + 2) = 0.5 * (grid.V.row(1 * n + 3) + grid.V.row(2 * n + 3));
  A.V.row(3 * n + 1) = grid.V.row(4 * n + 1);
  const Eigen::SparseMatrix<double> L = cotangent_laplacian(A.V, A.F);
  bool finite = true;
  for (int k = 0; k < L.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(L, k); it; ++it) finite = finite && std::isfinite(it.value());
  CHECK(finite);
  CHECK(L.nonZeros() == uniform_laplacian(A.F, A.n_vertices()).nonZeros());
  CHECK((L * Eigen::VectorXd::Ones(A.n_vertices())).cwiseAbs().maxCoeff() < 1e-9);
  Shape B = grid;
  B.V.col(2) = (B.V.col(0).array() * 3).sin() * 0.1;
  DifferentialOptions options;
  options.laplacian = LaplacianKind::cotangent;
  options.anchors = {0, n - 1, n * n - 1};
  const Eigen::MatrixXd state = mask_state(Eigen::VectorXd::Ones(A.n_vertices()), 3);
  const DifferentialPlan plan = make_differential_plan(A, B, state, options);
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt{Eigen::SparseMatrix<double>(plan.K)};
  REQUIRE(ldlt.info() == Eigen::Success);
  CHECK(ldlt.vectorD().minCoeff() > 0);
  const std::vector<double> frames = differential_frames_reference(plan, state);
  CHECK(std::all_of(frames.begin(), frames.end(), [](double v) { return std::isfinite(v); }));
  CHECK(relative_error(frames, linear_blend(A, B, state)) < 1e-6);
}

TEST_CASE("differential: a uniform transition state reproduces the linear blend", "[differential]") {
  const unsigned seed = test_seed(302);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape A = jittered_sphere(rng, 3), B = bumpy_copy(A, 0.7);
  const Eigen::MatrixXd state = random_uniform_state(rng, 9, A.n_vertices());
  const std::vector<double> want = linear_blend(A, B, state);
  for (auto kind : {LaplacianKind::uniform, LaplacianKind::cotangent})
    for (bool explicit_anchors : {false, true}) {
      INFO("laplacian " << static_cast<int>(kind) << ", explicit anchors " << explicit_anchors);
      DifferentialOptions options;
      options.laplacian = kind;
      if (explicit_anchors) options.anchors = {3, 300, 641};
      const DifferentialPlan plan = make_differential_plan(A, B, state, options);
      CHECK(plan.n_anchors() == (explicit_anchors ? 3 : 1));
      CHECK(relative_error(differential_frames_reference(plan, state), want) < 1e-9);
      // The linear blend solves the system exactly, so the warm start has no residual.
      for (int f : {1, 5}) {
        const Eigen::MatrixXd residual = plan.K * linear_warm_start(plan, state, f) - differential_rhs(plan, state, f);
        CHECK(residual.cwiseAbs().maxCoeff() < 1e-12);
      }
    }
}

TEST_CASE("differential: t = 0 gives the source, t = 1 everywhere the target", "[differential]") {
  const unsigned seed = test_seed(303);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape A = jittered_sphere(rng, 2), B = bumpy_copy(A, 1.1);
  const int n = A.n_vertices();
  std::vector<double> a(A.V.size()), b(B.V.size());
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) a[i * 3 + c] = A.V(i, c), b[i * 3 + c] = B.V(i, c);
  for (bool explicit_anchors : {false, true}) {
    INFO("explicit anchors " << explicit_anchors);
    DifferentialOptions options;
    if (explicit_anchors) options.anchors = {0, 7, 99};
    const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(1, n), one = Eigen::MatrixXd::Ones(1, n);
    CHECK(relative_error(differential_frames_reference(make_differential_plan(A, B, zero, options), zero), a) < 1e-12);
    CHECK(relative_error(differential_frames_reference(make_differential_plan(A, B, one, options), one), b) < 1e-9);
  }
}

TEST_CASE("differential: the frames' Laplacian at free vertices is the interpolated one", "[differential]") {
  const unsigned seed = test_seed(304);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape A = jittered_sphere(rng, 3), B = bumpy_copy(A, 0.4);
  const int n = A.n_vertices(), n_frames = 5;
  const Eigen::MatrixXd state = random_matrix(rng, n_frames, n, 0, 1);
  DifferentialOptions options;
  options.anchors = {1, 50, 400};
  const DifferentialPlan plan = make_differential_plan(A, B, state, options);
  const std::vector<double> frames = differential_frames_reference(plan, state);
  const auto nb = neighbours(A.F, n);
  const Eigen::MatrixXd d0 = umbrella(nb, A.V), d1 = umbrella(nb, B.V);
  double worst = 0, anchor_worst = 0;
  for (int f = 0; f < n_frames; ++f) {
    const Eigen::MatrixXd X = frame_of(frames, f, n, 3), got = umbrella(nb, X);
    for (int i = 0; i < n; ++i) {
      const double t = state(f, i);
      if (plan.slot(i) >= 0)
        worst = std::max(worst, (got.row(i) - ((1 - t) * d0.row(i) + t * d1.row(i))).cwiseAbs().maxCoeff());
      else
        anchor_worst =
            std::max(anchor_worst, (X.row(i) - ((1 - t) * A.V.row(i) + t * B.V.row(i))).cwiseAbs().maxCoeff());
    }
  }
  CHECK(worst < 1e-9);
  CHECK(anchor_worst == 0);
}

TEST_CASE("differential: a mask of zeros keeps the source, and outside a cap nothing moves", "[differential]") {
  const Shape A = icosphere(3), B = bumpy_copy(A, 0.5);
  const int n = A.n_vertices(), n_frames = 7;
  {
    const Eigen::MatrixXd state = mask_state(Eigen::VectorXd::Zero(n), n_frames);
    const DifferentialPlan plan = make_differential_plan(A, B, state);
    CHECK(plan.n_free() == 0);
    const std::vector<double> frames = differential_frames_reference(plan, state);
    for (int f = 0; f < n_frames; ++f) CHECK(frame_of(frames, f, n, 3) == A.V);
  }
  Eigen::VectorXd mask(n);
  for (int i = 0; i < n; ++i) mask(i) = smoothstep(std::clamp((A.V(i, 2) - 0.5) / 0.4, 0.0, 1.0));
  const Eigen::MatrixXd state = mask_state(mask, n_frames);
  const DifferentialPlan plan = make_differential_plan(A, B, state);
  int outside = 0;
  for (int i = 0; i < n; ++i) outside += mask(i) == 0;
  CHECK(plan.n_anchors() == outside);
  CHECK(plan.n_free() == n - outside);
  const std::vector<double> frames = differential_frames_reference(plan, state);
  bool still = true, moved = false;
  for (int f = 0; f < n_frames; ++f) {
    const Eigen::MatrixXd X = frame_of(frames, f, n, 3);
    for (int i = 0; i < n; ++i) {
      if (mask(i) == 0) still = still && X.row(i) == A.V.row(i);
      if (f == n_frames - 1 && mask(i) == 1) moved = moved || (X.row(i) - A.V.row(i)).norm() > 1e-2;
    }
  }
  CHECK(still);
  CHECK(moved);
}

TEST_CASE("differential: onset schedules are smooth, bounded and monotone", "[differential]") {
  const unsigned seed = test_seed(305);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Eigen::VectorXd onset = random_matrix(rng, 50, 1, -0.2, 0.9).col(0);
  const Eigen::MatrixXd state = onset_state(onset, 0.3, 41);
  REQUIRE(state.rows() == 41);
  REQUIRE(state.cols() == 50);
  CHECK(state.minCoeff() >= 0);
  CHECK(state.maxCoeff() <= 1);
  for (int f = 1; f < 41; ++f) CHECK((state.row(f).array() >= state.row(f - 1).array()).all());
  // ts = 0, 1/4, 1/2, 3/4, 1 with onset 0 and duration 1: the smoothstep itself.
  const Eigen::MatrixXd known = onset_state(Eigen::VectorXd::Zero(1), 1.0, 5);
  CHECK(known(0, 0) == 0.0);
  CHECK(known(1, 0) == Approx(0.15625).epsilon(1e-15));
  CHECK(known(2, 0) == Approx(0.5).epsilon(1e-15));
  CHECK(known(3, 0) == Approx(0.84375).epsilon(1e-15));
  CHECK(known(4, 0) == 1.0);
  // Onset 0.5, duration 0.25: nothing before ts = 0.5, done at ts = 0.75.
  const Eigen::MatrixXd late = onset_state(Eigen::VectorXd::Constant(1, 0.5), 0.25, 9);
  CHECK(late(4, 0) == 0.0);
  CHECK(late(5, 0) == Approx(0.5).epsilon(1e-15));
  CHECK(late(6, 0) == 1.0);
  CHECK(late(8, 0) == 1.0);
  require_error([&] { onset_state(onset, 0.0, 5); }, Exit::usage, {"duration"});
  const Eigen::MatrixXd masked = mask_state(Eigen::Vector2d(0.5, 1.0), 3);
  CHECK(masked(1, 0) == 0.25);
  CHECK(masked(2, 1) == 1.0);
  require_error([&] { mask_state(Eigen::Vector2d(0.5, 1.5), 3); }, Exit::data, {"[0, 1]"});
}

TEST_CASE("differential: every connected component needs an anchor", "[differential]") {
  const Shape one = icosphere(1);
  const Shape A = two_copies(one, 3.0), B = two_copies(bumpy_copy(one, 0.2), 3.5);
  const int n = A.n_vertices(), half = one.n_vertices();
  const Eigen::VectorXi component = connected_components(A.F, n);
  CHECK(component.maxCoeff() == 1);
  CHECK(component.head(half).maxCoeff() == 0);
  CHECK(component.tail(half).minCoeff() == 1);
  const Eigen::MatrixXd state = mask_state(Eigen::VectorXd::Ones(n), 5);
  const DifferentialPlan plan = make_differential_plan(A, B, state);
  CHECK(plan.anchors == std::vector<int>{0, half});
  CHECK(relative_error(differential_frames_reference(plan, state), linear_blend(A, B, state)) < 1e-9);
  DifferentialOptions options;
  options.anchors = {3, 5};
  require_error([&] { make_differential_plan(A, B, state, options); }, Exit::data,
                {"component 1", std::to_string(half) + " vertices", "lowest vertex " + std::to_string(half)});
  options.solve = Solve::least_squares;
  require_error([&] { make_differential_plan(A, B, state, options); }, Exit::data, {"component 1"});
  // A state that is 0 on part of the first sphere anchors it there; the second falls back to its lowest vertex.
  Eigen::VectorXd mask = Eigen::VectorXd::Ones(n);
  mask.head(10).setZero();
  const DifferentialPlan partial = make_differential_plan(A, B, mask_state(mask, 5));
  CHECK(partial.anchors == std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, half});
}

TEST_CASE("differential: connected_components numbers components by their least vertex, as a search does",
          "[differential]") {
  const unsigned seed = test_seed(319);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  // The reference: breadth-first from each vertex not yet reached, in vertex order, over every corner pair.
  const auto searched = [](const Eigen::MatrixXi& F, int n) {
    std::vector<std::vector<int>> next(static_cast<std::size_t>(n));
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (Eigen::Index c = 0; c < F.cols(); ++c)
        for (Eigen::Index d = 0; d < F.cols(); ++d) next[static_cast<std::size_t>(F(f, c))].push_back(F(f, d));
    Eigen::VectorXi id = Eigen::VectorXi::Constant(n, -1);
    int count = 0;
    for (int s = 0; s < n; ++s) {
      if (id(s) >= 0) continue;
      std::vector<int> queue{s};
      id(s) = count;
      for (std::size_t q = 0; q < queue.size(); ++q)
        for (int j : next[static_cast<std::size_t>(queue[q])])
          if (id(j) < 0) {
            id(j) = count;
            queue.push_back(j);
          }
      ++count;
    }
    return id;
  };
  int differ = 0, trials = 0;
  for (int n : {1, 7, 93, 1000})
    for (int corners : {3, 4})
      for (int k = 0; k < 25; ++k, ++trials) {
        // From no elements (every vertex alone) to enough to join nearly all.
        const int n_elements = static_cast<int>(rng() % static_cast<unsigned>(n / 2 + 2));
        Eigen::MatrixXi F(n_elements, corners);
        for (int f = 0; f < n_elements; ++f)
          for (int c = 0; c < corners; ++c) F(f, c) = static_cast<int>(rng() % static_cast<unsigned>(n));
        differ += connected_components(F, n) != searched(F, n);
      }
  CHECK(differ == 0);
  CHECK(trials == 200);
  const Shape sphere = icosphere(3);
  CHECK(connected_components(sphere.F, sphere.n_vertices()) == Eigen::VectorXi::Zero(sphere.n_vertices()));
  require_error([&] { connected_components(sphere.F, 5); }, Exit::data, {"outside [0, 5)"});
}

TEST_CASE("differential: the least-squares form reproduces the linear blend from exact data", "[differential]") {
  const unsigned seed = test_seed(306);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape A = jittered_sphere(rng, 3), B = bumpy_copy(A, 0.7);
  const Eigen::MatrixXd state = random_uniform_state(rng, 6, A.n_vertices());
  const std::vector<double> want = linear_blend(A, B, state);
  for (double w : {1.0, 0.1}) {
    INFO("anchor weight " << w);
    DifferentialOptions options;
    options.solve = Solve::least_squares;
    options.anchor_weight = w;
    options.anchors = {2, 200};
    const DifferentialPlan plan = make_differential_plan(A, B, state, options);
    // L^T L squares the condition number (which grows like #V^2): about 2e-12 is reached here, 1e-9 is the bound.
    CHECK(relative_error(differential_frames_reference(plan, state), want) < 1e-9);
  }
}

TEST_CASE("differential: a local morph keeps the border of a misplaced feature attached (figure 4.5)",
          "[differential]") {
  const Shape A = icosphere(3);
  const int n = A.n_vertices();
  // B: a bump on the cap z > 0.75 and the cap moved along x, the move fading out over the upper hemisphere.
  const double cap = 0.75;
  const Eigen::RowVector3d move(0.25, 0, 0);
  Shape B = A;
  Eigen::VectorXd mask(n);
  for (int i = 0; i < n; ++i) {
    const double z = A.V(i, 2);
    const double bump = 0.3 * smoothstep(std::clamp((z - cap) / (1 - cap), 0.0, 1.0));
    const double fade = smoothstep(std::clamp(z / cap, 0.0, 1.0));
    B.V.row(i) = A.V.row(i) * (1 + bump) + fade * move;
    mask(i) = z > cap ? 1.0 : 0.0;
  }
  const Eigen::MatrixXd state = mask_state(mask, 3);  // frame 1 is t = 1/2
  const Eigen::MatrixXd linear = frame_of(linear_blend(A, B, state), 1, n, 3);
  const DifferentialPlan plan = make_differential_plan(A, B, state);
  const Eigen::MatrixXd local = frame_of(differential_frames_reference(plan, state), 1, n, 3);
  // How far an edge's length at t = 1/2 falls outside [min, max] of its lengths in A and B, relative.
  auto outside = [&](const Eigen::MatrixXd& X, int i, int j) {
    const double la = (A.V.row(i) - A.V.row(j)).norm(), lb = (B.V.row(i) - B.V.row(j)).norm();
    const double l = (X.row(i) - X.row(j)).norm(), lo = std::min(la, lb), hi = std::max(la, lb);
    return l < lo ? (lo - l) / lo : l > hi ? (l - hi) / hi : 0.0;
  };
  double linear_worst = 0, local_worst = 0;
  int border = 0;
  for (int f = 0; f < A.n_faces(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int i = A.F(f, c), j = A.F(f, (c + 1) % 3);
      if (i > j || mask(i) == mask(j)) continue;
      ++border;
      linear_worst = std::max(linear_worst, outside(linear, i, j));
      local_worst = std::max(local_worst, outside(local, i, j));
    }
  INFO("border edges " << border << ", linear " << linear_worst << ", differential " << local_worst);
  CHECK(border > 10);
  CHECK(linear_worst > 0.3);
  CHECK(local_worst < 0.05);
}

TEST_CASE("differential: bad inputs are refused with a reason", "[differential]") {
  const Shape A = icosphere(1), B = bumpy_copy(A, 0.2);
  const int n = A.n_vertices();
  const Eigen::MatrixXd state = mask_state(Eigen::VectorXd::Ones(n), 3);
  CHECK_NOTHROW(make_differential_plan(A, B, state));
  require_error([&] { make_differential_plan(A, B, Eigen::MatrixXd::Ones(3, n - 1)); }, Exit::data, {"columns"});
  {
    Eigen::MatrixXd bad = state;
    bad(2, 7) = 1.5;
    require_error([&] { make_differential_plan(A, B, bad); }, Exit::data, {"vertex 7", "frame 2", "[0, 1]"});
  }
  require_error([&] { make_differential_plan(A, B, Eigen::MatrixXd(0, n)); }, Exit::usage, {"no frames"});
  {
    Shape C = B;
    C.F(0, 0) = C.F(0, 1);
    require_error([&] { make_differential_plan(A, C, state); }, Exit::data, {"faces differ"});
    C = B;
    C.V(4, 1) = std::numeric_limits<double>::quiet_NaN();
    require_error([&] { make_differential_plan(A, C, state); }, Exit::data, {"vertex 4", "NaN"});
  }
  DifferentialOptions options;
  options.anchors = {n};
  require_error([&] { make_differential_plan(A, B, state, options); }, Exit::data, {"anchor " + std::to_string(n)});
  const DifferentialPlan plan = make_differential_plan(A, B, state);
  require_error([&] { differential_rhs(plan, state, 3); }, Exit::usage, {"frame 3"});
  require_error([&] { assemble_frame(plan, Eigen::MatrixXd::Zero(2, 3), state, 0); }, Exit::data, {"2 by 3"});
  options.anchors.clear();
  options.solve = Solve::least_squares;
  options.anchor_weight = 0;
  require_error([&] { make_differential_plan(A, B, state, options); }, Exit::usage, {"anchor weight"});
}

TEST_CASE("differential: 2-D polygons use the cycle's Laplacian", "[differential]") {
  const Shape P = bent_arm(0.0, 16), Q = bent_arm(1.2, 16);
  const int n = P.n_vertices();
  const Eigen::MatrixXd state = mask_state(Eigen::VectorXd::Ones(n), 5);
  const DifferentialPlan plan = make_differential_plan(P, Q, state);
  CHECK(plan.dim == 2);
  CHECK(relative_error(differential_frames_reference(plan, state), linear_blend(P, Q, state)) < 1e-9);
  DifferentialOptions options;
  options.laplacian = LaplacianKind::cotangent;
  require_error([&] { make_differential_plan(P, Q, state, options); }, Exit::usage, {"polygon"});
}

TEST_CASE("differential: reference timing at icosphere(6), 64 frames", "[.][differential-timing]") {
  const Shape A = icosphere(6), B = bumpy_copy(A, 0.5);
  const int n = A.n_vertices(), n_frames = 64;
  Eigen::VectorXd cap(n);
  for (int i = 0; i < n; ++i) cap(i) = smoothstep(std::clamp((A.V(i, 2) + 0.2) / 0.6, 0.0, 1.0));
  struct Case {
    const char* name;
    Solve solve;
    Eigen::VectorXd mask;
  };
  const std::vector<Case> cases = {{"dirichlet, cap mask", Solve::dirichlet, cap},
                                   {"dirichlet, uniform state", Solve::dirichlet, Eigen::VectorXd::Ones(n)},
                                   {"least squares, uniform state", Solve::least_squares, Eigen::VectorXd::Ones(n)}};
  for (const Case& c : cases) {
    DifferentialOptions options;
    options.solve = c.solve;
    const Eigen::MatrixXd state = mask_state(c.mask, n_frames);
    using Clock = std::chrono::steady_clock;
    const auto t0 = Clock::now();
    const DifferentialPlan plan = make_differential_plan(A, B, state, options);
    const auto t1 = Clock::now();
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(Eigen::SparseMatrix<double>(plan.K));
    REQUIRE(ldlt.info() == Eigen::Success);
    const auto t2 = Clock::now();
    Eigen::MatrixXd x;
    for (int f = 0; f < n_frames; ++f) x = ldlt.solve(differential_rhs(plan, state, f));
    const auto t3 = Clock::now();
    const std::vector<double> frames = differential_frames_reference(plan, state);
    const auto t4 = Clock::now();
    auto ms = [](auto d) { return std::chrono::duration<double, std::milli>(d).count(); };
    const double error = relative_error(frames, linear_blend(A, B, state));
    WARN(c.name << ": " << n << " vertices, " << plan.n_free() << " free, plan " << ms(t1 - t0) << " ms, factor "
                << ms(t2 - t1) << " ms, per frame (rhs + solve) " << ms(t3 - t2) / n_frames
                << " ms, whole reference " << ms(t4 - t3) << " ms, relative difference from the linear blend "
                << error);
    CHECK(frames.size() == static_cast<std::size_t>(n_frames) * n * 3);
  }
}

TEST_CASE("differential: separable states are found, and K solves then a blend equal the per-frame solve",
          "[differential][separable]") {
  const unsigned seed = test_seed(51);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape a = icosphere(2), b = bumpy_copy(a, 0.6);
  const int n = a.n_vertices();
  std::uniform_real_distribution<double> unit(0, 1);
  Eigen::VectorXd mask(n), onset(n);
  for (int i = 0; i < n; ++i) {
    mask(i) = a.V(i, 2) > 0.3 ? unit(rng) : 0.0;
    onset(i) = 0.6 * unit(rng);
  }
  // The rank-one test: a mask's state is found (with its curve), a wave's is not.
  for (int n_frames : {1, 3, 17}) {
    const Eigen::MatrixXd state = mask_state(mask, n_frames);
    const auto separable = separable_form(state);
    REQUIRE(separable);
    CHECK((separable->expand() - state).cwiseAbs().maxCoeff() <= 1e-15);
    CHECK(separable->masks.maxCoeff() <= 1.0);
    // One frame is always rank one; more frames of a wave are not.
    CHECK(separable_form(onset_state(onset, 0.3, n_frames)).has_value() == (n_frames == 1));
  }
  // K = 1 (a mask) and K = 2 (two regions, each on its own random curve, the sum within [0, 1]).
  const int n_frames = 17;
  SeparableState two;
  two.masks = Eigen::MatrixXd::Zero(n, 2);
  for (int i = 0; i < n; ++i) (a.V(i, 0) > 0 ? two.masks(i, 0) : two.masks(i, 1)) = a.V(i, 2) > 0.3 ? unit(rng) : 0.0;
  two.curves = 0.5 * random_matrix(rng, n_frames, 2, 0, 1);
  for (const SeparableState& separable : {*separable_form(mask_state(mask, n_frames)), two}) {
    const Eigen::MatrixXd state = separable.expand();
    const DifferentialPlan plan = make_differential_plan(a, b, state);
    const auto basis = separable_basis(Backend{}, plan, separable, 0);
    const BlendProblem problem = separable_blend_problem(plan, separable, basis);
    const auto per_frame = differential_frames_reference(plan, state);
    const auto blended = blend_reference(problem, 0, n_frames);
    double worst = 0;
    for (std::size_t k = 0; k < per_frame.size(); ++k) worst = std::max(worst, std::abs(per_frame[k] - blended[k]));
    INFO("K " << separable.n_terms() << ", worst difference " << worst);
    // Both sides are one LDLT factorisation away from exact; the blend adds a few roundings.
    CHECK(worst <= 1e-12);
  }
}

TEST_CASE("differential: warm starts and preconditioners by the names the command line and Python use", "[differential]") {
  CHECK(warm_start_named("zero") == WarmStart::zero);
  CHECK(warm_start_named("linear") == WarmStart::linear);
  CHECK(warm_start_named("neighbours") == WarmStart::neighbours);
  CHECK(warm_start_named("bisection") == WarmStart::bisection);
  CHECK(warm_start_named("projection") == WarmStart::projection);
  CHECK(arap_warm_start_named("projection") == ArapWarmStart::projection);
  CHECK(arap_warm_start_named("neighbours") == ArapWarmStart::neighbours);
  CHECK(arap_warm_start_named("linear") == ArapWarmStart::linear);
  CHECK(preconditioner_named("amg") == Preconditioner::amg);
  CHECK(preconditioner_named("jacobi") == Preconditioner::jacobi);
  // A name of another method's warm start, a misspelling or another case is refused with the names there are.
  require_error([] { warm_start_named("neighbors"); }, Exit::usage, {"'neighbors'", "zero, linear, neighbours"});
  require_error([] { arap_warm_start_named("bisection"); }, Exit::usage, {"'bisection'", "projection, neighbours"});
  require_error([] { preconditioner_named("AMG"); }, Exit::usage, {"'AMG'", "amg or jacobi"});
  require_error([] { preconditioner_named(""); }, Exit::usage, {"''"});
}
