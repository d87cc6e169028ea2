// As-rigid-as-possible interpolation, the Eigen reference: endpoints, rigid motions, the bending strip, angle
// propagation past 2 pi, 3-D surfaces, placement, the plan's K and rotations, and the inputs it refuses.
#include <Eigen/Geometry>
#include <Eigen/SparseCore>
#include <cmath>

#include "arap_test_shapes.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/methods/affine_math.hpp"
#include "morphcl/methods/arap.hpp"
#include "morphcl/io/builtin_shapes.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

TEST_CASE("arap: the endpoints reproduce the source and the target", "[arap]") {
  const unsigned seed = test_seed(101);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  std::vector<std::pair<Shape, Shape>> cases;
  for (int n : {1, 2, 7}) {
    const Shape a = jittered_grid(rng, n, n + 2);
    cases.push_back({a, smoothly_deformed(rng, a)});
  }
  const Shape sphere = icosphere(2);
  cases.push_back({sphere, bumpy_copy(sphere, 2.5)});
  cases.push_back({arap_fan(), smoothly_deformed(rng, arap_fan())});
  for (const auto& [a, b] : cases) {
    const ArapPlan plan = make_arap_plan(a, b);
    const auto frames = arap_frames_reference(plan, {0.0, 1.0});
    double worst = 0, scale = 0;
    for (int i = 0; i < a.n_vertices(); ++i)
      for (int c = 0; c < a.dim(); ++c) {
        const std::size_t k = static_cast<std::size_t>(i) * a.dim() + c, per = a.V.size();
        worst = std::max({worst, std::abs(frames[k] - a.V(i, c)), std::abs(frames[per + k] - b.V(i, c))});
        scale = std::max({scale, std::abs(a.V(i, c)), std::abs(b.V(i, c))});
      }
    INFO(a.source << ", " << a.n_vertices() << " vertices, dim " << plan.dim << ", worst " << worst / scale);
    CHECK(worst <= 1e-9 * scale);
    // A_T(0) = I and A_T(1) = A_T, triangle by triangle.
    double map_error = 0;
    for (int f = 0; f < plan.n_faces(); ++f) {
      const Eigen::MatrixXd m0 = arap_element_map(plan, f, 0.0), m1 = arap_element_map(plan, f, 1.0);
      map_error = std::max(map_error, (m0 - Eigen::MatrixXd::Identity(plan.dim, plan.dim)).cwiseAbs().maxCoeff());
      for (int i = 0; i < plan.dim; ++i)
        for (int j = 0; j < plan.dim; ++j)
          map_error = std::max(map_error, std::abs(m1(i, j) - plan.A(f, i * plan.dim + j)));
    }
    CHECK(map_error <= 1e-10);
  }
}

TEST_CASE("arap: a rigidly rotated shape turns rigidly, the short way or with extra turns", "[arap]") {
  const unsigned seed = test_seed(102);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape a = jittered_grid(rng, 6, 9);
  const auto ts = frame_times(9);
  for (double degrees : {30.0, -120.0, 179.0, -179.0, 270.0}) {
    const double theta = degrees * kPi / 180;
    const Shape b = rotated_about_z(a, theta, Eigen::Vector3d(0.3, -2, 0));
    ArapOptions options;
    options.turns = degrees > 180 ? 1 : 0;  // 270 degrees is -90 the short way; one turn makes it +270
    const ArapPlan plan = make_arap_plan(a, b, options);
    REQUIRE(plan.dim == 2);
    const auto frames = arap_frames_reference(plan, ts);
    INFO("rotation " << degrees << " degrees");
    CHECK(worst_edge_change(a, frames) <= 1e-5);
    // Frame f is turned by t_f theta: edge 0 -> 1 of the grid has heading atan2 + t theta.
    for (std::size_t f = 0; f < ts.size(); ++f) {
      const double* v = frames.data() + f * a.V.size();
      const int i = a.F(0, 0), j = a.F(0, 1);
      const double h0 = std::atan2(a.V(j, 1) - a.V(i, 1), a.V(j, 0) - a.V(i, 0));
      const double h = std::atan2(v[3 * j + 1] - v[3 * i + 1], v[3 * j] - v[3 * i]);
      const double expected = h0 + ts[f] * theta;
      CHECK(std::abs(std::remainder(h - expected, 2 * kPi)) <= 1e-6);
    }
  }
  // A 3-D surface turned rigidly by 170 degrees about a tilted axis.
  const Shape sphere = icosphere(2);
  Shape turned = sphere;
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(170 * kPi / 180, Eigen::Vector3d(1, 2, -0.5).normalized()).toRotationMatrix();
  turned.V = (sphere.V * R.transpose()).rowwise() + Eigen::RowVector3d(1, 0, 2);
  const ArapPlan plan = make_arap_plan(sphere, turned);
  REQUIRE(plan.dim == 3);
  CHECK(worst_edge_change(sphere, arap_frames_reference(plan, ts)) <= 1e-5);
}

TEST_CASE("arap: the bending strip keeps its triangles' areas while linear interpolation shrinks the joint", "[arap]") {
  const Shape a = bending_strip(0, 40, 4), b = bending_strip(150 * kPi / 180, 40, 4);
  const ArapPlan plan = make_arap_plan(a, b);
  const auto ts = frame_times(11);
  const auto frames = arap_frames_reference(plan, ts);
  double arap_low = 1e300, arap_high = 0, linear_low = 1e300;
  for (std::size_t f = 0; f < ts.size(); ++f) {
    const double t = ts[f];
    const Eigen::MatrixXd V = frame_matrix(frames, f, a.n_vertices(), 3);
    const Eigen::MatrixXd L = (1 - t) * a.V + t * b.V;
    for (int k = 0; k < a.n_faces(); ++k) {
      const double a0 = signed_area(a.V, a.F, k), a1 = signed_area(b.V, a.F, k);
      const double lo = std::min(a0, a1), hi = std::max(a0, a1);
      arap_low = std::min(arap_low, signed_area(V, a.F, k) / lo);
      arap_high = std::max(arap_high, signed_area(V, a.F, k) / hi);
      linear_low = std::min(linear_low, signed_area(L, a.F, k) / lo);
    }
  }
  INFO("ARAP area / min end " << arap_low << ", / max end " << arap_high << "; linear area / min end " << linear_low);
  CHECK(arap_low >= 0.97);
  CHECK(arap_high <= 1.03);
  CHECK(linear_low <= 0.6);
}

TEST_CASE("arap: angles propagate past 2 pi on a spiral without flipping a triangle", "[arap]") {
  const Shape a = spiral_strip(0, 60, 3), b = spiral_strip(3 * kPi, 60, 3);
  ArapOptions from_root;
  from_root.seed_face = 0;  // the straight end, which does not turn
  const ArapPlan root = make_arap_plan(a, b, from_root);
  CHECK(root.angle.minCoeff() >= -0.01);
  CHECK(root.angle.maxCoeff() >= 2.9 * kPi);
  for (int seed_face : {-1, 0, a.n_faces() / 2, a.n_faces() - 1}) {
    ArapOptions options;
    options.seed_face = seed_face;
    const ArapPlan plan = make_arap_plan(a, b, options);
    INFO("seed face " << seed_face << " (" << plan.seeds[0] << ")");
    // Any seed gives the same angles up to whole turns: the choice fixes only the branch of the whole field.
    const Eigen::VectorXd offset = (plan.angle - root.angle) / (2 * kPi);
    CHECK(std::abs(offset(0) - std::round(offset(0))) <= 1e-9);
    CHECK((offset.array() - offset(0)).abs().maxCoeff() <= 1e-9);
    const auto ts = frame_times(17);
    const auto frames = arap_frames_reference(plan, ts);
    double lowest = 1e300;
    for (std::size_t f = 0; f < ts.size(); ++f) {
      const Eigen::MatrixXd V = frame_matrix(frames, f, a.n_vertices(), 3);
      for (int k = 0; k < a.n_faces(); ++k)
        lowest = std::min(lowest, signed_area(V, a.F, k) / signed_area(a.V, a.F, k));
    }
    INFO("smallest area ratio " << lowest);
    CHECK(lowest >= 0.5);
  }
  // Each triangle's own principal angle (no propagation) would turn the far end the wrong way round mid-way.
  CHECK(root.angle.maxCoeff() > kPi + 1);
}

TEST_CASE("arap: a bent tube in 3-D turns its triangles without turning any over", "[arap]") {
  const Shape a = bent_tube(0, 24, 12), b = bent_tube(2.2, 24, 12);
  const ArapPlan plan = make_arap_plan(a, b);
  REQUIRE(plan.dim == 3);
  const auto ts = frame_times(9);
  const auto frames = arap_frames_reference(plan, ts);
  double lowest = 1e300, highest = 0, linear_lowest = 1e300, worst_turn = 1;
  for (std::size_t f = 0; f < ts.size(); ++f) {
    const double t = ts[f];
    const Eigen::MatrixXd V = frame_matrix(frames, f, a.n_vertices(), 3);
    const Eigen::MatrixXd L = (1 - t) * a.V + t * b.V;
    for (int k = 0; k < a.n_faces(); ++k) {
      const Eigen::Vector3d n0 = normal_of(a.V, a.F, k), n1 = normal_of(b.V, a.F, k), n = normal_of(V, a.F, k);
      const double lo = std::min(n0.norm(), n1.norm()), hi = std::max(n0.norm(), n1.norm());
      lowest = std::min(lowest, n.norm() / lo);
      highest = std::max(highest, n.norm() / hi);
      linear_lowest = std::min(linear_lowest, normal_of(L, a.F, k).norm() / lo);
      // Against the blend of the ends' unit normals: a triangle turned over would point the other way.
      worst_turn =
          std::min(worst_turn, n.normalized().dot(((1 - t) * n0.normalized() + t * n1.normalized()).normalized()));
    }
  }
  INFO("ARAP area / min end " << lowest << ", / max end " << highest << "; linear down to " << linear_lowest
                              << "; normals within cos " << worst_turn);
  CHECK(lowest >= 0.9);
  CHECK(highest <= 1.1);
  CHECK(worst_turn >= 0.9);
  CHECK(linear_lowest < 0.9 * lowest);
}

TEST_CASE("arap: the centroid or the anchor vertex follows its linear path, and parts are placed apart", "[arap]") {
  const unsigned seed = test_seed(103);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  // Two separate grids in one shape: each part's centroid moves linearly.
  int n1 = 0;
  const Shape a = two_grids(rng, &n1);
  const int n2 = a.n_vertices() - n1;
  const Shape b = smoothly_deformed(rng, a);
  const auto ts = frame_times(5);
  {
    const ArapPlan plan = make_arap_plan(a, b);
    CHECK(plan.n_components() == 2);
    const auto frames = arap_frames_reference(plan, ts);
    for (std::size_t f = 0; f < ts.size(); ++f) {
      const Eigen::MatrixXd V = frame_matrix(frames, f, a.n_vertices(), 3);
      const Eigen::RowVector3d m1 = V.topRows(n1).colwise().mean();
      const Eigen::RowVector3d e1 = (1 - ts[f]) * a.V.topRows(n1).colwise().mean() +
                                    ts[f] * b.V.topRows(n1).colwise().mean();
      const Eigen::RowVector3d m2 = V.bottomRows(n2).colwise().mean();
      const Eigen::RowVector3d e2 = (1 - ts[f]) * a.V.bottomRows(n2).colwise().mean() +
                                    ts[f] * b.V.bottomRows(n2).colwise().mean();
      CHECK((m1 - e1).norm() <= 1e-12 * (1 + e1.norm()));
      CHECK((m2 - e2).norm() <= 1e-12 * (1 + e2.norm()));
    }
  }
  {
    ArapOptions options;
    options.anchor = Anchor::vertex;
    options.anchor_vertex = 5;
    const ArapPlan plan = make_arap_plan(a, b, options);
    const auto frames = arap_frames_reference(plan, ts);
    for (std::size_t f = 0; f < ts.size(); ++f) {
      const Eigen::MatrixXd V = frame_matrix(frames, f, a.n_vertices(), 3);
      const Eigen::RowVector3d expected = (1 - ts[f]) * a.V.row(5) + ts[f] * b.V.row(5);
      CHECK((V.row(5) - expected).norm() <= 1e-12 * (1 + expected.norm()));
    }
  }
}

TEST_CASE("arap: one triangle, and a 2-D shape given with two columns", "[arap]") {
  Shape a, b;
  a.V.resize(3, 2);
  a.V << 0, 0, 1, 0, 0, 1;
  a.F.resize(1, 3);
  a.F << 0, 1, 2;
  b = a;
  b.V << 2, 2, 2, 4, 1, 2;  // turned by 90 degrees, scaled by 2, moved
  const ArapPlan plan = make_arap_plan(a, b);
  CHECK(plan.dim == 2);
  CHECK(plan.output_dim == 2);
  CHECK(plan.n_free() == 2);
  CHECK(std::abs(plan.angle(0) - kPi / 2) <= 1e-12);
  const auto frames = arap_frames_reference(plan, {0.5});
  // Half way: turned by 45 degrees and scaled by 1.5, so the first edge has length 1.5.
  const double dx = frames[2] - frames[0], dy = frames[3] - frames[1];
  CHECK(std::abs(std::hypot(dx, dy) - 1.5) <= 1e-12);
  CHECK(std::abs(std::atan2(dy, dx) - kPi / 4) <= 1e-12);
}

TEST_CASE("arap: refuses mirrored and degenerate triangles, polygons and mismatched shapes", "[arap]") {
  const unsigned seed = test_seed(104);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape a = jittered_grid(rng, 4, 4);
  {
    Shape b = a;
    b.V.col(0) *= -1;  // every triangle mirrored
    require_error([&] { make_arap_plan(a, b); }, Exit::data, {"mirrored", "face 0, 1, 2, 3, 4 and"});
  }
  {
    Shape b = a;
    b.V.row(a.F(7, 0)) = b.V.row(a.F(7, 1));  // face 7 collapses in the target
    require_error([&] { make_arap_plan(a, b); }, Exit::data, {"degenerate", "7"});
  }
  {
    Shape c = a;
    c.F(3, 2) = c.F(3, 1);  // a repeated corner in both
    require_error([&] { make_arap_plan(c, c); }, Exit::data, {"degenerate", "face 3"});
  }
  {
    Shape polygon = bent_arm(0.5, 10);
    require_error([&] { make_arap_plan(polygon, polygon); }, Exit::data, {"no triangles", "triangulation"});
  }
  {
    Shape b = a;
    b.F(0, 0) = a.F(1, 0) == a.F(0, 0) ? a.F(1, 1) : a.F(1, 0);
    require_error([&] { make_arap_plan(a, b); }, Exit::data, {"different faces"});
  }
  {
    Shape b = a;
    b.F(2, 1) = 1000;
    require_error([&] { make_arap_plan(b, b); }, Exit::data, {"face 2", "1000"});
  }
  {
    Shape b = a;
    b.V(3, 1) = std::nan("");
    require_error([&] { make_arap_plan(a, b); }, Exit::data, {"NaN"});
  }
  ArapOptions options;
  options.seed_face = a.n_faces();
  require_error([&] { make_arap_plan(a, a, options); }, Exit::usage, {"seed face"});
  options.seed_face = -1;
  options.anchor = Anchor::vertex;
  options.anchor_vertex = a.n_vertices();
  require_error([&] { make_arap_plan(a, a, options); }, Exit::usage, {"anchor vertex"});
  require_error([&] { arap_frames_reference(make_arap_plan(a, a), {std::nan("")}); }, Exit::data, {"not finite"});
}

TEST_CASE("arap: the reference backend hands out the reference's frames in order", "[arap]") {
  const Shape a = bending_strip(0, 12, 2), b = bending_strip(2.0, 12, 2);
  const ArapPlan plan = make_arap_plan(a, b);
  const auto ts = frame_times(17);
  const auto expected = arap_frames_reference(plan, ts);
  std::vector<double> got;
  int next = 0;
  arap(Backend{}, plan, ts, [&](const FrameBlock& block) {
    CHECK(block.first_frame == next);
    next += block.n_frames;
    CHECK(block.dim == 3);
    got.insert(got.end(), block.f64, block.f64 + block.values_per_frame() * block.n_frames);
  });
  CHECK(next == 17);
  CHECK(got == expected);
  require_error([&] { arap(Backend{}, plan, {}, [](const FrameBlock&) {}); }, Exit::usage, {"no frames"});
  require_error([&] { arap(Backend{}, plan, {std::nan("")}, [](const FrameBlock&) {}); }, Exit::data, {"not finite"});
}

TEST_CASE("arap: parts joined at a single vertex are one part, their angles propagated across the vertex", "[arap]") {
  // A bowtie: triangles 0 and 1 share vertex 0 only. Triangle 0 (the larger, so the seed) turns by 170 degrees,
  // triangle 1 by 190. Propagated across the shared vertex, triangle 1 keeps 190 (the branch nearest its
  // neighbour's); seeded on its own it would take -170 and turn the other way.
  const double deg = kPi / 180;
  Shape a;
  a.V.resize(5, 2);
  a.V << 0, 0, 2, 0, 0, 2, -1, 0, 0, -1;
  a.F.resize(2, 3);
  a.F << 0, 1, 2, 0, 3, 4;
  Shape b = a;
  const auto turn = [&](int vertex, double angle) {
    const Eigen::Vector2d p = a.V.row(vertex).transpose();
    b.V.row(vertex) = (Eigen::Rotation2Dd(angle) * p).transpose();
  };
  turn(1, 170 * deg);
  turn(2, 170 * deg);
  turn(3, 190 * deg);
  turn(4, 190 * deg);
  const ArapPlan plan = make_arap_plan(a, b);
  CHECK(plan.seeds == std::vector<int>{0});
  CHECK(std::abs(plan.angle(0) - 170 * deg) <= 1e-12);
  CHECK(std::abs(plan.angle(1) - 190 * deg) <= 1e-12);
  // Half way, the edge from vertex 0 to vertex 3 (pointing at 180 degrees) has turned by 95, to 275 = -85.
  const auto frames = arap_frames_reference(plan, {0.5});
  const double dx = frames[6] - frames[0], dy = frames[7] - frames[1];
  CHECK(std::abs(std::atan2(dy, dx) - (-85 * deg)) <= 1e-9);
  CHECK(std::abs(std::hypot(dx, dy) - 1) <= 1e-9);
}

TEST_CASE("arap: the plan's K sums its elements' terms in face order, each rotation its map's polar factor",
          "[arap]") {
  const unsigned seed = test_seed(119);
  // The rotations come from a fixed-size Newton iteration, the check's from the SVD: equal to rounding.
  constexpr double kPolarAgree = 1e-12;
  INFO("seed " << seed << ", tolerance " << kPolarAgree);
  std::mt19937 rng(seed);
  const Shape grid = jittered_grid(rng, 7, 9), sphere = icosphere(2);
  Shape bent_sphere = sphere;
  for (int i = 0; i < sphere.n_vertices(); ++i) {
    const double angle = 1.1 * sphere.V(i, 2);
    bent_sphere.V(i, 0) = std::cos(angle) * sphere.V(i, 0) - std::sin(angle) * sphere.V(i, 1);
    bent_sphere.V(i, 1) = std::sin(angle) * sphere.V(i, 0) + std::cos(angle) * sphere.V(i, 1);
    bent_sphere.V(i, 2) = 1.3 * sphere.V(i, 2);
  }
  const std::vector<std::pair<Shape, Shape>> cases = {
      {grid, smoothly_deformed(rng, grid)},
      {sphere, bent_sphere},
      {twisting_bar(0, 5, 3, 2), twisting_bar(2.0, 5, 3, 2)},
      {arap_fan(), smoothly_deformed(rng, arap_fan())}};
  for (const auto& [a, b] : cases) {
    const ArapPlan plan = make_arap_plan(a, b);
    const int dim = plan.dim, corners = plan.corners();
    INFO(plan.n_faces() << " elements, dim " << dim << ", corners " << corners);
    std::vector<Eigen::Triplet<double>> terms;
    for (int f = 0; f < plan.n_faces(); ++f)
      for (int j = 0; j < corners; ++j) {
        const int r = plan.slot(plan.F(f, j));
        if (r < 0) continue;
        for (int k = 0; k < corners; ++k) {
          const int c = plan.slot(plan.F(f, k));
          if (c < 0) continue;
          double w = 0;
          for (int d = 0; d < dim; ++d) w += plan.G(f, j * dim + d) * plan.G(f, k * dim + d);
          terms.emplace_back(r, c, w / plan.area(f));
        }
      }
    Eigen::SparseMatrix<double, Eigen::RowMajor> K(plan.n_free(), plan.n_free());
    K.setFromTriplets(terms.begin(), terms.end());
    K.makeCompressed();
    REQUIRE(plan.K.isCompressed());
    REQUIRE(plan.K.nonZeros() == K.nonZeros());
    int differ = 0;
    for (Eigen::Index r = 0; r <= K.rows(); ++r) differ += plan.K.outerIndexPtr()[r] != K.outerIndexPtr()[r];
    for (Eigen::Index e = 0; e < K.nonZeros(); ++e)
      differ += plan.K.innerIndexPtr()[e] != K.innerIndexPtr()[e] || plan.K.valuePtr()[e] != K.valuePtr()[e];
    CHECK(differ == 0);

    double worst_R = 0, worst_S = 0;
    for (int f = 0; f < plan.n_faces(); ++f) {
      Eigen::MatrixXd M(dim, dim), S(dim, dim);
      for (int i = 0; i < dim; ++i)
        for (int j = 0; j < dim; ++j) {
          M(i, j) = plan.A(f, i * dim + j);
          S(i, j) = plan.S(f, i * dim + j);
        }
      const PolarDecomposition polar = polar_svd(M);
      Eigen::MatrixXd R(dim, dim);
      if (dim == 2)
        R << std::cos(plan.angle(f)), -std::sin(plan.angle(f)), std::sin(plan.angle(f)), std::cos(plan.angle(f));
      else
        R = Eigen::AngleAxisd(plan.angle(f), Eigen::Vector3d(plan.axis.row(f).transpose())).toRotationMatrix();
      worst_R = std::max(worst_R, (R - polar.R).cwiseAbs().maxCoeff());
      worst_S = std::max(worst_S, (S - polar.S).cwiseAbs().maxCoeff() / M.cwiseAbs().maxCoeff());
    }
    CHECK(worst_R <= kPolarAgree);
    CHECK(worst_S <= kPolarAgree);
  }
}
