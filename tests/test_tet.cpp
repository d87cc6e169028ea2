// Tetrahedral meshes, the Eigen reference: the built-in bar, volumes and the boundary surface, as-rigid-as-possible
// volumes under a 180 degree twist, rigid motions, the differential method on the edge graph, `info`, and the
// inputs the methods refuse.
#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <cmath>
#include <tuple>

#include "arap_test_shapes.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/methods/affine_math.hpp"
#include "morphcl/methods/arap.hpp"
#include "morphcl/methods/differential.hpp"
#include "morphcl/methods/info.hpp"
#include "morphcl/tet.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

// Every tetrahedron's volume in frame f over its volume in the source: the smallest and the largest.
std::pair<double, double> volume_ratios(const Shape& a, const std::vector<double>& frames, std::size_t f) {
  const Eigen::VectorXd v0 = tet_volumes(a.V, a.T);
  const Eigen::VectorXd v = tet_volumes(frame_matrix(frames, f, a.n_vertices(), 3), a.T);
  const Eigen::ArrayXd ratio = v.array() / v0.array();
  return {ratio.minCoeff(), ratio.maxCoeff()};
}

Eigen::MatrixXd random_rotation(std::mt19937& rng, double angle) {
  std::normal_distribution<double> n(0, 1);
  const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

}  // namespace

TEST_CASE("tet: the built-in bar is positively oriented, closed, and of volume 6 at every twist", "[tet]") {
  // (A single cube turned by 180 degrees turns its tetrahedra inside out: twisted bars here turn by at most
  // 26 degrees per cube.)
  for (const auto& [twist, nx, ny, nz] : std::vector<std::tuple<double, int, int, int>>{
           {0.0, 1, 1, 1}, {0.0, 7, 2, 3}, {3.0, 7, 2, 3}, {kPi, 12, 3, 3}, {0.0, 12, 3, 3}}) {
    {
      INFO("twist " << twist << ", " << nx << " by " << ny << " by " << nz);
      const Shape bar = twisting_bar(twist, nx, ny, nz);
      CHECK(bar.n_vertices() == (nx + 1) * (ny + 1) * (nz + 1));
      CHECK(bar.n_tets() == 6 * nx * ny * nz);
      CHECK(bar.is_tet_mesh());
      CHECK_FALSE(bar.is_polygon());
      const Eigen::VectorXd volume = tet_volumes(bar.V, bar.T);
      CHECK(volume.minCoeff() > 0);
      // A twist about the axis keeps every cross-section's area, so the volume is the untwisted bar's, up to the
      // chords that the straight edges cut across the twisted (ruled) faces: a relative loss of the order of the
      // square of the turn across one cube.
      const double per_cube = twist / nx;
      const double tolerance = twist == 0 ? 1e-12 : per_cube * per_cube;
      CHECK(volume.sum() <= 6.0 * (1 + 1e-12));
      CHECK(std::abs(volume.sum() - 6.0) <= tolerance * 6.0);
      // Outward boundary: the divergence theorem, V = (1/3) sum over the surface of x . n dA, in exact agreement
      // with the tetrahedra's volumes (the same flat triangles bound them).
      const Eigen::MatrixXi B = boundary_faces(bar.T);
      CHECK(B.rows() == 4 * (ny * nz + nx * nz + nx * ny));
      double flux = 0;
      for (Eigen::Index f = 0; f < B.rows(); ++f) {
        const Eigen::Vector3d p = bar.V.row(B(f, 0)), q = bar.V.row(B(f, 1)), r = bar.V.row(B(f, 2));
        flux += p.dot((q - p).cross(r - p)) / 6.0;
      }
      CHECK(std::abs(flux - volume.sum()) <= 1e-12 * volume.sum());
      const Eigen::MatrixXi E = tet_edges(bar.T);
      // Cube edges along the axes, one face diagonal per cube face, one body diagonal per cube.
      const int axis_edges = nx * (ny + 1) * (nz + 1) + (nx + 1) * ny * (nz + 1) + (nx + 1) * (ny + 1) * nz;
      const int face_diagonals = nx * ny * (nz + 1) + nx * (ny + 1) * nz + (nx + 1) * ny * nz;
      CHECK(E.rows() == axis_edges + face_diagonals + nx * ny * nz);
    }
  }
  require_error([] { twisting_bar(0, 0, 1, 1); }, Exit::usage, {"at least one cube"});
}

TEST_CASE("tet arap: a bar twisted by 180 degrees keeps every tetrahedron's volume, where linear collapses it",
          "[tet][arap]") {
  const Shape a = twisting_bar(0, 16, 3, 3), b = twisting_bar(kPi, 16, 3, 3);
  const ArapPlan plan = make_arap_plan(a, b);
  CHECK(plan.volume());
  CHECK(plan.corners() == 4);
  CHECK(plan.dim == 3);
  const auto ts = frame_times(9);
  const std::vector<double> frames = arap_frames_reference(plan, ts);
  double lowest = 1, highest = 1;
  for (std::size_t f = 0; f < ts.size(); ++f) {
    const auto [lo, hi] = volume_ratios(a, frames, f);
    INFO("t = " << ts[f] << ": volume ratios in [" << lo << ", " << hi << "]");
    CHECK(lo >= 0.88);
    CHECK(hi <= 1.05);
    lowest = std::min(lowest, lo);
    highest = std::max(highest, hi);
  }
  // Measured: [0.921, 1.015] on this bar (the ratio depends on the bar's slenderness, not on its resolution: a bar
  // of length 4 reaches 0.876 at 16 and at 48 cubes along, one of length 6 0.915-0.921).
  INFO("ARAP volume ratios over the 180 degree twist: [" << lowest << ", " << highest << "]");
  CHECK(lowest < 1);
  // The endpoints are the inputs.
  CHECK((frame_matrix(frames, 0, a.n_vertices(), 3) - a.V).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((frame_matrix(frames, ts.size() - 1, a.n_vertices(), 3) - b.V).cwiseAbs().maxCoeff() < 1e-9);
  // Linear interpolation sends the far end's cross-section through the axis at t = 1/2.
  std::vector<double> linear;
  for (int i = 0; i < a.n_vertices(); ++i)
    for (int c = 0; c < 3; ++c) linear.push_back(0.5 * a.V(i, c) + 0.5 * b.V(i, c));
  const Eigen::VectorXd v0 = tet_volumes(a.V, a.T);
  const Eigen::VectorXd v = tet_volumes(frame_matrix(linear, 0, a.n_vertices(), 3), a.T);
  CHECK((v.array() / v0.array()).minCoeff() < 0.05);
  // At 90 degrees the tetrahedra barely change.
  const ArapPlan quarter = make_arap_plan(a, twisting_bar(kPi / 2, 16, 3, 3));
  const std::vector<double> q = arap_frames_reference(quarter, ts);
  for (std::size_t f = 0; f < ts.size(); ++f) {
    const auto [lo, hi] = volume_ratios(a, q, f);
    INFO("90 degrees, t = " << ts[f] << ": [" << lo << ", " << hi << "]");
    CHECK(lo >= 0.97);
    CHECK(hi <= 1.01);
  }
}

TEST_CASE("tet arap and affine: a rigidly moved tetrahedral mesh stays rigid at every t", "[tet][arap]") {
  const unsigned seed = test_seed(401);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  Shape a = twisting_bar(0.7, 5, 2, 2);
  for (Eigen::Index k = 0; k < a.V.size(); ++k) a.V.data()[k] += u(rng);
  const Eigen::Matrix3d R = random_rotation(rng, 2.0);
  const Eigen::RowVector3d shift(1.5, -0.5, 2.0);
  Shape b = a;
  b.V = (a.V * R.transpose()).rowwise() + shift;
  const auto ts = frame_times(7);
  const ArapPlan plan = make_arap_plan(a, b);
  const std::vector<double> frames = arap_frames_reference(plan, ts);
  const AffinePlan affine = make_affine_plan(a.V, b.V);
  const std::vector<double> affine_frames = affine_frames_reference(affine, a.V, ts);
  const Eigen::MatrixXi E = tet_edges(a.T);
  for (const auto* run : {&frames, &affine_frames})
    for (std::size_t f = 0; f < ts.size(); ++f) {
      const Eigen::MatrixXd X = frame_matrix(*run, f, a.n_vertices(), 3);
      double worst = 0;
      for (Eigen::Index e = 0; e < E.rows(); ++e) {
        const double l0 = (a.V.row(E(e, 0)) - a.V.row(E(e, 1))).norm();
        const double l = (X.row(E(e, 0)) - X.row(E(e, 1))).norm();
        worst = std::max(worst, std::abs(l - l0) / l0);
      }
      INFO((run == &frames ? "arap" : "affine") << " frame " << f << ": worst relative edge change " << worst);
      CHECK(worst < 1e-9);
    }
}

TEST_CASE("tet arap: a mesh deformed smoothly and one tetrahedron alone land on the target", "[tet][arap]") {
  const unsigned seed = test_seed(402);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  Shape one;
  one.V.resize(4, 3);
  one.V << 0, 0, 0, 1, 0.1, 0, 0.2, 1, 0.1, 0.1, 0.2, 1;
  one.T.resize(1, 4);
  one.T << 0, 1, 2, 3;
  for (const Shape& a : {one, twisting_bar(0, 3, 1, 2)}) {
    const Shape b = smoothly_deformed(rng, a);
    const auto ts = frame_times(3);
    const ArapPlan plan = make_arap_plan(a, b);
    const std::vector<double> frames = arap_frames_reference(plan, ts);
    CHECK((frame_matrix(frames, 0, a.n_vertices(), 3) - a.V).cwiseAbs().maxCoeff() < 1e-9);
    CHECK((frame_matrix(frames, 2, a.n_vertices(), 3) - b.V).cwiseAbs().maxCoeff() < 1e-9);
    const auto [lo, hi] = volume_ratios(a, frames, 1);
    CHECK(lo > 0);
    CHECK(hi < 2);
  }
}

TEST_CASE("tet arap: refuses inverted, degenerate and mismatched tetrahedra", "[tet][arap]") {
  const Shape a = twisting_bar(0, 3, 2, 2);
  {
    Shape b = a;
    b.V.col(0) *= -1;  // a mirror image: every tetrahedron inside out
    require_error([&] { make_arap_plan(a, b); }, Exit::data, {"inverted", "tetrahedron 0, 1, 2, 3, 4 and"});
  }
  {
    Shape b = a;
    b.V.row(a.T(5, 3)) = b.V.row(a.T(5, 0));  // tetrahedron 5 collapses in the target
    require_error([&] { make_arap_plan(a, b); }, Exit::data, {"degenerate tetrahedra", "5"});
  }
  {
    Shape c = a;
    c.T(3, 2) = c.T(3, 1);
    require_error([&] { make_arap_plan(c, c); }, Exit::data, {"degenerate tetrahedra", "tetrahedron 3"});
  }
  {
    Shape b = a;
    std::swap(b.T(0, 2), b.T(0, 3));
    require_error([&] { make_arap_plan(a, b); }, Exit::data, {"different tetrahedra"});
  }
  {
    Shape b = a;
    b.T(2, 1) = 1000;
    require_error([&] { make_arap_plan(b, b); }, Exit::data, {"tetrahedron 2", "1000"});
  }
  ArapOptions options;
  options.seed_face = a.n_tets();
  require_error([&] { make_arap_plan(a, a, options); }, Exit::usage, {"seed tetrahedron"});
}

TEST_CASE("tet differential: the Dirichlet solution of the edge graph's Laplacian, uniform and cotangent",
          "[tet][differential]") {
  const Shape a = twisting_bar(0, 6, 2, 2), b = twisting_bar(2.0, 6, 2, 2);
  // Anchors at both ends; the interior follows the interpolated differential coordinates.
  std::vector<int> anchors;
  for (int i = 0; i < a.n_vertices(); ++i)
    if (a.V(i, 0) == 0 || a.V(i, 0) == 6) anchors.push_back(i);
  const int n_frames = 5;
  Eigen::MatrixXd state(n_frames, a.n_vertices());
  for (int f = 0; f < n_frames; ++f) state.row(f).setConstant(static_cast<double>(f) / (n_frames - 1));
  for (const LaplacianKind kind : {LaplacianKind::uniform, LaplacianKind::cotangent}) {
    INFO((kind == LaplacianKind::uniform ? "uniform" : "cotangent"));
    DifferentialOptions options;
    options.anchors = anchors;
    options.laplacian = kind;
    const DifferentialPlan plan = make_differential_plan(a, b, state, options);
    CHECK(plan.n_anchors() == static_cast<int>(anchors.size()));
    // The graph: the tetrahedra's distinct edges.
    CHECK(plan.L.nonZeros() == a.n_vertices() + 2 * tet_edges(a.T).rows());
    const std::vector<double> frames = differential_frames_reference(plan, state);
    // Manufactured check: every frame solves L X = delta(t) at the free vertices, with the anchors on their paths.
    for (int f = 0; f < n_frames; ++f) {
      const Eigen::MatrixXd X = frame_matrix(frames, static_cast<std::size_t>(f), a.n_vertices(), 3);
      const Eigen::MatrixXd residual = plan.L * X - interpolated_delta(plan, state, f);
      double worst = 0;
      for (const int i : plan.free) worst = std::max(worst, residual.row(i).cwiseAbs().maxCoeff());
      CHECK(worst < 1e-10);
      const Eigen::MatrixXd path = anchor_positions(plan, state, f);
      for (int k = 0; k < plan.n_anchors(); ++k)
        CHECK((X.row(plan.anchors[static_cast<std::size_t>(k)]) - path.row(k)).cwiseAbs().maxCoeff() < 1e-12);
    }
    // The endpoints reproduce the inputs.
    CHECK((frame_matrix(frames, 0, a.n_vertices(), 3) - a.V).cwiseAbs().maxCoeff() < 1e-9);
    CHECK((frame_matrix(frames, n_frames - 1, a.n_vertices(), 3) - b.V).cwiseAbs().maxCoeff() < 1e-9);
  }
  // The volumetric cotangent weights are the linear elements' stiffness, which ARAP's system matrix assembles
  // independently (sum_T g g^T / vol): on a jittered bar W_ij = -K_ij wherever that is positive (obtuse dihedral
  // angles make some negative, and those are floored to a tiny positive weight).
  const unsigned seed = test_seed(403);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.08, 0.08);
  Shape j = twisting_bar(0, 6, 3, 3);
  for (Eigen::Index k = 0; k < j.V.size(); ++k) j.V.data()[k] += u(rng);
  DifferentialOptions cot;
  cot.laplacian = LaplacianKind::cotangent;
  const DifferentialPlan dp =
      make_differential_plan(j, j, Eigen::MatrixXd::Constant(1, j.n_vertices(), 0.5), cot);
  const ArapPlan ap = make_arap_plan(j, j);
  const double scale = Eigen::MatrixXd(ap.K).cwiseAbs().maxCoeff();
  int compared = 0, floored = 0;
  for (int r = 0; r < ap.n_free(); ++r)
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(ap.K, r); it; ++it) {
      if (it.col() == r) continue;
      const int vi = ap.free[static_cast<std::size_t>(r)], vj = ap.free[static_cast<std::size_t>(it.col())];
      const double w = -dp.L.coeff(vi, vj) * dp.degree(vi);
      if (-it.value() > 1e-6 * scale) {
        CHECK(std::abs(w + it.value()) <= 1e-9 * scale);
        ++compared;
      } else {
        CHECK(w > 0);
        CHECK(w <= 1e-6 * scale);
        ++floored;
      }
    }
  CHECK(compared > 0);
  INFO(compared << " weights compared, " << floored << " floored");
  // On the unjittered bar, stretched along its axes (every tetrahedron stays an orthoscheme, no obtuse dihedral
  // angle), the weights reproduce linear functions at every interior vertex: L x = 0.
  Shape s = twisting_bar(0, 6, 3, 3);
  s.V.col(1) *= 2.5;
  s.V.col(2) *= 0.4;
  const Eigen::SparseMatrix<double> L = cotangent_laplacian(s.V, s.T);
  const Eigen::VectorXd linear = 0.3 * s.V.col(0) - 1.2 * s.V.col(1) + 0.7 * s.V.col(2);
  const Eigen::VectorXd Lx = L * linear;
  const Eigen::MatrixXi B = boundary_faces(s.T);
  std::vector<char> on_boundary(static_cast<std::size_t>(s.n_vertices()), 0);
  for (Eigen::Index k = 0; k < B.size(); ++k) on_boundary[static_cast<std::size_t>(B.data()[k])] = 1;
  double worst = 0;
  int interior = 0;
  for (int i = 0; i < s.n_vertices(); ++i)
    if (!on_boundary[static_cast<std::size_t>(i)]) {
      worst = std::max(worst, std::abs(Lx(i)));
      ++interior;
    }
  CHECK(interior == 5 * 2 * 2);
  CHECK(worst < 1e-5);
  // Refusals.
  Shape other = b;
  std::swap(other.T(0, 1), other.T(0, 2));
  require_error([&] { make_differential_plan(a, other, state); }, Exit::data, {"tetrahedra differ"});
}

TEST_CASE("tet info: volume, boundary, edges, inverted, degenerate and duplicate tetrahedra", "[tet][info]") {
  Shape bar = twisting_bar(0, 4, 2, 1);
  ShapeInfo info = analyze_shape(bar);
  CHECK(info.tet_mesh);
  CHECK(info.n_tets == 48);
  CHECK(info.n_boundary_faces == 4 * (2 * 1 + 4 * 1 + 4 * 2));
  CHECK(std::abs(info.volume - 6.0) < 1e-12);
  CHECK(info.components == 1);
  CHECK(info.isolated_vertices == 0);
  CHECK(info.inverted_tets.empty());
  CHECK(info.degenerate_tets.empty());
  CHECK(info.duplicate_tets.empty());
  CHECK(info.n_edges == tet_edges(bar.T).rows());
  std::swap(bar.T(3, 0), bar.T(3, 1));  // inside out
  bar.T(7, 2) = bar.T(7, 1);             // a repeated vertex
  bar.T.conservativeResize(bar.T.rows() + 1, 4);
  bar.T.row(bar.T.rows() - 1) = bar.T.row(10).reverse();  // tetrahedron 10 again, the other way round
  bar.V.conservativeResize(bar.V.rows() + 1, 3);
  bar.V.row(bar.V.rows() - 1) << 9, 9, 9;  // an isolated vertex
  info = analyze_shape(bar);
  CHECK(info.inverted_tets == std::vector<int>{3});
  CHECK(info.degenerate_tets == std::vector<int>{7});
  CHECK(info.duplicate_tets == std::vector<std::pair<int, int>>{{10, 48}});
  CHECK(info.isolated_vertices == 1);
  CHECK(info.components == 2);
  Shape other = twisting_bar(1.0, 4, 2, 1);
  other.source = "other";
  bar = twisting_bar(0, 4, 2, 1);
  std::swap(other.T(5, 0), other.T(5, 3));
  const auto differences = correspondence_differences({bar, other});
  REQUIRE(differences.size() == 1);
  CHECK_THAT(differences[0], Catch::Matchers::Contains("tetrahedron 5"));
}
