// The Eigen reference of the blend, its invariants and its input checks; built-in shapes; the comparison.
#include <Eigen/Geometry>
#include <map>

#include "morphcl/io/builtin_shapes.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

TEST_CASE("reference: two-shape weights run from t = 0 to t = 1", "[reference]") {
  const Eigen::MatrixXd w = two_shape_weights(17);
  CHECK(w(0, 0) == 1.0);
  CHECK(w(0, 1) == 0.0);
  CHECK(w(16, 0) == 0.0);
  CHECK(w(16, 1) == 1.0);
  CHECK(w(8, 1) == 0.5);
  CHECK((w.rowwise().sum().array() == 1.0).all());
  const Eigen::MatrixXd one = two_shape_weights(1);
  CHECK(one.rows() == 1);
  CHECK(one(0, 1) == 0.0);
}

TEST_CASE("reference: weights that sum to 1 commute with translation", "[reference]") {
  const unsigned seed = test_seed(11);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  BlendProblem p = random_problem(rng, 93, 17, 5, 3);
  p.weights = p.weights.array().colwise() / p.weights.rowwise().sum().array();  // affine combinations
  BlendProblem moved = p;
  const Eigen::RowVector3d shift(3, -2, 7);
  for (auto& s : moved.shapes) s.rowwise() += shift;
  const auto a = blend_reference(p, 0, 17), b = blend_reference(moved, 0, 17);
  double worst = 0;
  for (std::size_t j = 0; j < a.size(); ++j) worst = std::max(worst, std::abs(b[j] - a[j] - shift(j % 3)));
  CHECK(worst < 1e-9);
}

TEST_CASE("reference: a mask blends each vertex between the source and the frame", "[reference]") {
  const unsigned seed = test_seed(12);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  BlendProblem p = random_problem(rng, 7, 3, 3, 2);
  p.mask = random_matrix(rng, 7, 1, 0, 1).col(0);
  const auto got = blend_reference(p, 0, 3);
  double worst = 0;
  for (int f = 0; f < 3; ++f)
    for (int i = 0; i < 7; ++i)
      for (int c = 0; c < 2; ++c) {
        // Vertex i's weights are m_i w_f + (1 - m_i) e_0.
        double want = 0;
        for (int k = 0; k < 3; ++k)
          want += (p.mask(i) * p.weights(f, k) + (k == 0 ? 1 - p.mask(i) : 0.0)) * p.shapes[k](i, c);
        worst = std::max(worst, std::abs(got[(f * 7 + i) * 2 + c] - want));
      }
  CHECK(worst < 1e-12);
}

TEST_CASE("reference: identical shapes blend to themselves", "[reference]") {
  const unsigned seed = test_seed(13);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  BlendProblem p = random_problem(rng, 1, 3, 2, 3);
  p.shapes[1] = p.shapes[0];
  p.weights = two_shape_weights(3);
  const auto got = blend_reference(p, 0, 3);
  for (int f = 0; f < 3; ++f)
    for (int c = 0; c < 3; ++c) CHECK(got[f * 3 + c] == Approx(p.shapes[0](0, c)).epsilon(1e-15));
}

TEST_CASE("reference: bad problems are refused with a reason", "[reference]") {
  const unsigned seed = test_seed(14);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const BlendProblem good = random_problem(rng, 7, 3, 2, 3);
  CHECK_NOTHROW(validate(good));
  {
    BlendProblem p = good;
    p.shapes.pop_back();
    require_error([&] { validate(p); }, Exit::usage, {"at least two shapes"});
  }
  {
    BlendProblem p = good;
    p.shapes[1] = random_matrix(rng, 8, 3, 0, 1);
    require_error([&] { validate(p); }, Exit::data, {"shape 1", "8 by 3"});
  }
  {
    BlendProblem p = good;
    p.shapes[1](3, 1) = std::numeric_limits<double>::quiet_NaN();
    require_error([&] { validate(p); }, Exit::data, {"NaN"});
  }
  {
    BlendProblem p = good;
    p.weights.resize(3, 3);
    p.weights.setOnes();
    require_error([&] { validate(p); }, Exit::data, {"columns"});
  }
  {
    BlendProblem p = good;
    p.mask = Eigen::VectorXd::Constant(7, 1.5);
    require_error([&] { validate(p); }, Exit::data, {"[0, 1]"});
  }
  {
    BlendProblem p = good;
    p.mask = Eigen::VectorXd::Constant(6, 0.5);
    require_error([&] { validate(p); }, Exit::data, {"6 values"});
  }
  {
    BlendProblem p = good;
    p.weights.resize(0, 2);
    require_error([&] { validate(p); }, Exit::usage, {"no frames"});
  }
}

TEST_CASE("compare: reports the worst place and NaN from the device", "[reference]") {
  const std::vector<double> reference = {1, 2, 3, 4, 5, 6};
  std::vector<float> device = {1, 2, 3, 4, 5.5f, 6};
  FrameBlock block;
  block.first_frame = 10;
  block.n_frames = 2;
  block.n_vertices = 1;
  block.f32 = device.data();
  Discrepancy d = compare(block, reference.data());
  CHECK(d.max_abs == Approx(0.5));
  CHECK(d.scale == 6);
  CHECK(d.frame == 11);
  CHECK(d.coord == 1);
  CHECK_FALSE(d.within(1e-3));
  device[0] = std::numeric_limits<float>::quiet_NaN();
  d = compare(block, reference.data());
  CHECK_FALSE(d.finite);
  CHECK_FALSE(d.within(1e30));
  CHECK(d.frame == 10);
}

TEST_CASE("builtin: the icosphere is a closed, outward-oriented triangle mesh", "[reference]") {
  for (int s : {0, 1, 3}) {
    const Shape sphere = icosphere(s);
    INFO("subdivisions " << s);
    const int n = 1 << (2 * s);
    CHECK(sphere.n_vertices() == 10 * n + 2);
    CHECK(sphere.n_faces() == 20 * n);
    CHECK((sphere.V.rowwise().norm().array() - 1.0).abs().maxCoeff() < 1e-12);
    // Closed and consistently oriented: every directed edge appears once, and its reverse once.
    std::map<std::pair<int, int>, int> directed;
    double volume = 0;
    for (int f = 0; f < sphere.n_faces(); ++f) {
      for (int c = 0; c < 3; ++c) ++directed[{sphere.F(f, c), sphere.F(f, (c + 1) % 3)}];
      const Eigen::Vector3d a = sphere.V.row(sphere.F(f, 0)).transpose(), b = sphere.V.row(sphere.F(f, 1)).transpose(),
                            c = sphere.V.row(sphere.F(f, 2)).transpose();
      volume += a.dot(b.cross(c)) / 6;
    }
    bool manifold = true;
    for (const auto& e : directed)
      manifold = manifold && e.second == 1 && directed.count({e.first.second, e.first.first}) == 1;
    CHECK(manifold);
    CHECK(volume > 0);
  }
  const Shape sphere = icosphere(2);
  CHECK(bumpy_copy(sphere, 0.5).F == sphere.F);
  CHECK(bumpy_copy(sphere, 0.5).V.allFinite());
}
