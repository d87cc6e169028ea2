// Skeletons (graphs of line segments): the differential method on the segment graph against an independent dense
// Dirichlet solve, what info reports, and the refusals of what needs faces.
#include <Eigen/Dense>
#include <algorithm>
#include <random>
#include <vector>

#include "morphcl/check.hpp"
#include "morphcl/io/io.hpp"
#include "morphcl/methods/arap.hpp"
#include "morphcl/methods/differential.hpp"
#include "morphcl/methods/info.hpp"
#include "test_skeleton_shapes.hpp"
#include "test_tempdir.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

TEST_CASE("skeleton: differential frames are the Dirichlet solutions of the segment graph's Laplacian",
          "[differential][skeleton]") {
  for (const int n : {2, 7, 93}) {
    for (const int n_frames : {1, 3, 17}) {
      const unsigned seed = test_seed(static_cast<unsigned>(31 * n + n_frames));
      INFO("seed " << seed << ", " << n << " vertices, " << n_frames << " frames");
      std::mt19937 rng(seed);
      const Shape A = random_tree(n, seed);
      const Shape B = bent_tree(A, 0.4, seed + 1);
      // Onsets in [0, 0.5] with duration 0.4: every vertex at 0 in the first frame and at 1 in the last.
      Eigen::VectorXd onset(n);
      for (int i = 0; i < n; ++i) onset(i) = 0.5 * static_cast<double>(rng() % 1001) / 1000.0;
      const Eigen::MatrixXd state = onset_state(onset, 0.4, n_frames);
      DifferentialOptions options;
      options.anchors = {0, n - 1};
      const DifferentialPlan plan = make_differential_plan(A, B, state, options);
      REQUIRE(plan.n_anchors() == 2);
      const std::vector<double> frames = differential_frames_reference(plan, state);

      // The Dirichlet problem, dense: (D - A) x = D delta on the free rows, anchors on their linear paths.
      const Eigen::MatrixXd L = dense_graph_laplacian(A.E, n);
      Eigen::VectorXd degree = Eigen::VectorXd::Zero(n);
      for (Eigen::Index e = 0; e < A.E.rows(); ++e) {
        degree(A.E(e, 0)) += 1;
        degree(A.E(e, 1)) += 1;
      }
      const Eigen::MatrixXd K = degree.asDiagonal() * L;  // D - A
      std::vector<int> free;
      for (int i = 1; i < n - 1; ++i) free.push_back(i);
      const auto m = static_cast<Eigen::Index>(free.size());
      Eigen::MatrixXd Kff(m, m);
      for (Eigen::Index r = 0; r < m; ++r)
        for (Eigen::Index c = 0; c < m; ++c) Kff(r, c) = K(free[static_cast<std::size_t>(r)], free[static_cast<std::size_t>(c)]);
      // Two direct solves in double agree to the rounding of the condition number: cond * 1e-16, with a margin.
      double condition = 1;
      if (m > 0) {
        const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Kff);
        condition = svd.singularValues()(0) / svd.singularValues()(m - 1);
      }
      const double tol = std::max(kDoubleTolerance, 100 * condition * 1e-16);
      INFO("condition number of K_ff " << condition << ", tolerance " << tol);
      const Eigen::MatrixXd delta0 = L * A.V, delta1 = L * B.V;
      const double size = (A.V.colwise().maxCoeff() - A.V.colwise().minCoeff()).maxCoeff();
      for (int f = 0; f < n_frames; ++f) {
        Eigen::MatrixXd x(n, 3);
        for (const int a : {0, n - 1}) x.row(a) = (1 - state(f, a)) * A.V.row(a) + state(f, a) * B.V.row(a);
        Eigen::MatrixXd rhs(m, 3);
        for (Eigen::Index r = 0; r < m; ++r) {
          const int i = free[static_cast<std::size_t>(r)];
          rhs.row(r) = degree(i) * ((1 - state(f, i)) * delta0.row(i) + state(f, i) * delta1.row(i));
          for (const int a : {0, n - 1}) rhs.row(r) -= K(i, a) * x.row(a);
        }
        if (m > 0) {
          const Eigen::MatrixXd solved = Kff.fullPivLu().solve(rhs);
          for (Eigen::Index r = 0; r < m; ++r) x.row(free[static_cast<std::size_t>(r)]) = solved.row(r);
        }
        double worst = 0;
        for (int i = 0; i < n; ++i)
          for (int c = 0; c < 3; ++c)
            worst = std::max(worst, std::abs(frames[(static_cast<std::size_t>(f) * n + i) * 3 + c] - x(i, c)));
        INFO("frame " << f << ": worst difference " << worst << " of a shape of size " << size);
        CHECK(worst <= tol * size);
      }
      // Endpoints: the first frame is the source, the last the target (every state 0, then 1).
      double first = 0, last = 0;
      for (int i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) {
          first = std::max(first, std::abs(frames[static_cast<std::size_t>(i) * 3 + c] - A.V(i, c)));
          if (n_frames > 1)
            last = std::max(last, std::abs(frames[(static_cast<std::size_t>(n_frames - 1) * n + i) * 3 + c] - B.V(i, c)));
        }
      CHECK(first <= tol * size);
      CHECK(last <= tol * size);
    }
  }
}

TEST_CASE("skeleton: the default anchors fix one vertex per component of the segment graph", "[differential][skeleton]") {
  // Two trees side by side and an isolated vertex: three components, each anchored at its lowest vertex.
  const Shape left = random_tree(7, test_seed(41)), right = random_tree(5, test_seed(42));
  Shape forest;
  forest.V.resize(13, 3);
  forest.V << left.V, right.V.rowwise() + Eigen::RowVector3d(10, 0, 0), Eigen::RowVector3d(0, 10, 0);
  forest.E.resize(10, 2);
  forest.E << left.E, right.E.array() + 7;
  forest.source = "<forest>";
  const Shape bent = bent_tree(forest, 0.3, test_seed(43));
  const Eigen::MatrixXd state = mask_state(Eigen::VectorXd::Ones(13), 3);
  const DifferentialPlan plan = make_differential_plan(forest, bent, state);
  CHECK(plan.anchors == std::vector<int>{0, 7, 12});
  CHECK(plan.component.maxCoeff() == 2);
  // With every vertex fully moving, each frame is the linear blend (L is linear): exact up to the solve.
  const std::vector<double> frames = differential_frames_reference(plan, state);
  for (int f = 0; f < 3; ++f) {
    const double t = f / 2.0;
    for (int i = 0; i < 13; ++i)
      for (int c = 0; c < 3; ++c)
        CHECK(std::abs(frames[(static_cast<std::size_t>(f) * 13 + i) * 3 + c] -
                       ((1 - t) * forest.V(i, c) + t * bent.V(i, c))) <= 1e-10);
  }
}

TEST_CASE("skeleton: info counts segments, ends, branches, components, and zero-length and repeated segments",
          "[info][skeleton]") {
  const Shape tree = random_tree(93, test_seed(51));
  INFO("seed " << test_seed(51));
  ShapeInfo info = analyze_shape(tree);
  CHECK(info.skeleton);
  CHECK(info.n_segments == 92);
  CHECK(info.n_edges == 92);
  CHECK(info.components == 1);
  CHECK(info.isolated_vertices == 0);
  std::vector<int> degree(93, 0);
  for (Eigen::Index e = 0; e < tree.E.rows(); ++e) {
    ++degree[static_cast<std::size_t>(tree.E(e, 0))];
    ++degree[static_cast<std::size_t>(tree.E(e, 1))];
  }
  CHECK(info.end_vertices == std::count(degree.begin(), degree.end(), 1));
  CHECK(info.branch_vertices == std::count_if(degree.begin(), degree.end(), [](int d) { return d >= 3; }));
  CHECK(info.degenerate_segments.empty());
  CHECK(info.duplicate_segments.empty());

  // A segment repeated the other way round, one between two vertices at one point, a vertex in no segment.
  Shape odd = tree;
  odd.V.conservativeResize(95, 3);
  odd.V.row(93) = odd.V.row(5);
  odd.V.row(94) << 50, 50, 50;
  odd.E.conservativeResize(94, 2);
  odd.E.row(92) << tree.E(10, 1), tree.E(10, 0);
  odd.E.row(93) << 5, 93;
  info = analyze_shape(odd);
  CHECK(info.n_segments == 94);
  CHECK(info.n_edges == 93);
  CHECK(info.duplicate_segments == std::vector<std::pair<int, int>>{{10, 92}});
  CHECK(info.degenerate_segments == std::vector<int>{93});
  CHECK(info.components == 2);
  CHECK(info.isolated_vertices == 1);

  // Shapes whose segments differ are listed as such.
  Shape other = tree;
  std::swap(other.E(4, 0), other.E(4, 1));
  const auto differences = correspondence_differences({tree, other});
  REQUIRE(differences.size() == 1);
  CHECK(differences[0].find("1 segment differs, the first is segment 4") != std::string::npos);
}

TEST_CASE("skeleton: what needs faces refuses a skeleton, saying so", "[skeleton]") {
  const Shape tree = random_tree(7, test_seed(61));
  const Shape bent = bent_tree(tree, 0.3, test_seed(62));
  require_error([&] { make_arap_plan(tree, bent); }, Exit::data, {"skeleton", "triangulation"});
  DifferentialOptions cotangent;
  cotangent.laplacian = LaplacianKind::cotangent;
  require_error([&] { make_differential_plan(tree, bent, mask_state(Eigen::VectorXd::Ones(7), 3), cotangent); },
                Exit::usage, {"cotangent", "skeleton"});
  TempDir dir;
  for (const char* format : {"ply", "off", "glb", "usda", "txt", "svg"}) {
    INFO(format);
    require_error([&] { make_output_spec(dir.file("out"), format, "s", tree, 3); }, Exit::usage,
                  {"skeleton", "use obj, npy, pc2 or mdd"});
  }
  OutputSpec spec = make_output_spec(dir.file("out"), "obj", "s", tree, 3);
  spec.normals = true;
  require_error([&] { FrameWriter writer(spec, tree, 3); }, Exit::usage, {"skeleton", "normals need faces"});
}
