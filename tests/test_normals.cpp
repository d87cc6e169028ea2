// Per-frame vertex normals: the device (kernels/normals.cl) against the Eigen reference on random meshes, and
// the reference's own invariants.
#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "morphcl/runtime/backend.hpp"
#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/methods/normals.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

/// Unit normals of well-shaped fans (no cancelling faces) keep float's 7 digits up to a few ulps of the summed
/// cross products and the normalisation: max |device - reference| over unit vectors.
constexpr double kFloatNormalTolerance = 1e-5;
constexpr double kDoubleNormalTolerance = 1e-12;

/// A random mesh of n_vertices: isolated vertices (normal 0), then a jittered grid of side floor(sqrt(n)) with random
/// heights (every face faces +z, so no vertex's faces cancel), faces in random order with random starting corners.
/// The grid comes last so that the last vertices, which end the kernels' partial vectors, have faces.
Shape random_grid(std::mt19937& rng, int n_vertices) {
  std::uniform_real_distribution<double> jitter(-0.3, 0.3), height(-0.4, 0.4), anywhere(-5.0, 5.0);
  const int side = static_cast<int>(std::sqrt(static_cast<double>(n_vertices)));
  const int isolated = n_vertices - side * side;
  Shape s;
  s.V.resize(n_vertices, 3);
  for (int i = 0; i < isolated; ++i) s.V.row(i) << anywhere(rng), anywhere(rng), anywhere(rng);
  for (int i = 0; i < side * side; ++i)
    s.V.row(isolated + i) << i % side + jitter(rng), i / side + jitter(rng), height(rng);
  std::vector<Eigen::Vector3i> faces;
  for (int r = 0; r + 1 < side; ++r)
    for (int c = 0; c + 1 < side; ++c) {
      const int a = isolated + r * side + c, b = a + 1, d = a + side, e = d + 1;
      faces.emplace_back(a, b, e);
      faces.emplace_back(a, e, d);
    }
  std::shuffle(faces.begin(), faces.end(), rng);
  s.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  std::uniform_int_distribution<int> rotate(0, 2);
  for (std::size_t t = 0; t < faces.size(); ++t) {
    const int k = rotate(rng);
    for (int c = 0; c < 3; ++c) s.F(static_cast<Eigen::Index>(t), c) = faces[t][(c + k) % 3];
  }
  return s;
}

/// n_frames frames: the mesh scaled, turned and moved a little further each frame.
template <typename T>
std::vector<T> moving_frames(const Shape& s, int n_frames) {
  std::vector<T> values;
  for (int f = 0; f < n_frames; ++f) {
    const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3 * f, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
    for (int i = 0; i < s.n_vertices(); ++i) {
      const Eigen::Vector3d p = (1.0 + 0.1 * f) * (R * s.V.row(i).transpose()) + Eigen::Vector3d(f, -f, 0.5 * f);
      for (int c = 0; c < 3; ++c) values.push_back(static_cast<T>(p(c)));
    }
  }
  return values;
}

/// A block of n_frames frames of n_vertices at `values`, the run's frames from first_frame on.
template <typename T>
FrameBlock block_at(const std::vector<T>& values, int n_frames, int n_vertices, int first_frame = 0) {
  FrameBlock block;
  block.n_frames = n_frames;
  block.n_vertices = n_vertices;
  block.first_frame = first_frame;
  const T* start = values.data() + static_cast<std::size_t>(first_frame) * n_vertices * 3;
  if constexpr (std::is_same_v<T, float>)
    block.f32 = start;
  else
    block.f64 = start;
  return block;
}

/// Max |device - reference| over a block's normals, with where it is, checked against the precision's tolerance.
void check_block(const FrameBlock& out, const std::vector<double>& reference, bool float_normals) {
  REQUIRE(out.has_normals());
  double worst = 0;
  std::size_t where = 0;
  for (std::size_t k = 0; k < reference.size(); ++k) {
    const double got = out.normal_at(static_cast<int>(k / 3 / out.n_vertices), static_cast<int>(k / 3 % out.n_vertices),
                                     static_cast<int>(k % 3));
    if (!(std::abs(got - reference[k]) <= worst)) {
      worst = std::abs(got - reference[k]);
      where = k;
    }
  }
  INFO("worst at frame " << where / 3 / out.n_vertices << ", vertex " << where / 3 % out.n_vertices
                         << ", coordinate " << where % 3 << ": " << worst);
  CHECK(worst <= (float_normals ? kFloatNormalTolerance : kDoubleNormalTolerance));
}

const char* kernel_name(NormalsKernel kernel) {
  switch (kernel) {
    case NormalsKernel::automatic: return "automatic";
    case NormalsKernel::frame_per_item: return "a work-item per frame";
    case NormalsKernel::vector_of_frames: return "a vector of frames per work-item";
  }
  return "?";
}

constexpr NormalsKernel kEveryKernel[] = {NormalsKernel::automatic, NormalsKernel::frame_per_item,
                                          NormalsKernel::vector_of_frames};

template <typename T>
void check_device(const Device& device, Precision precision, NormalsKernel kernel, std::mt19937& rng, int n_vertices,
                  int n_frames) {
  INFO(kernel_name(kernel) << ", " << (precision == Precision::f32 ? "float" : "double") << ", " << n_vertices
                           << " vertices, " << n_frames << " frames");
  const Shape mesh = random_grid(rng, n_vertices);
  const std::vector<T> values = moving_frames<T>(mesh, n_frames);
  const FrameBlock block = block_at(values, n_frames, n_vertices);

  const std::vector<double> reference = vertex_normals_reference(block, mesh.F);
  FrameNormals normals(Backend{device, precision}, mesh.F, n_vertices, kernel);
  const FrameBlock out = normals.add_normals(block);
  REQUIRE((precision == Precision::f32 ? out.normals_f32 != nullptr : out.normals_f64 != nullptr));
  check_block(out, reference, precision == Precision::f32);
}

}  // namespace

TEST_CASE("normals: the device matches the reference for odd vertex and frame counts", "[kernel][normals]") {
  const unsigned seed = test_seed(201);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const NormalsKernel kernel : kEveryKernel)
    for (const int n_vertices : {1, 7, 93, 100003})
      for (const int n_frames : {1, 3, 17}) {
        check_device<float>(test_device(), Precision::f32, kernel, rng, n_vertices, n_frames);
        if (test_device().info().fp64)
          check_device<double>(test_device(), Precision::f64, kernel, rng, n_vertices, n_frames);
      }
}

TEST_CASE("normals: both kernels match the reference at every vector width", "[kernel][normals]") {
  const unsigned seed = test_seed(203);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  at_every_vector_width([&](const Device& device, Precision precision) {
    INFO(device.info().vector_bytes << "-byte vectors");
    for (const NormalsKernel kernel : kEveryKernel)
      for (const int n_vertices : {7, 93, 1000})
        for (const int n_frames : {1, 3, 17, 33}) {
          if (precision == Precision::f32)
            check_device<float>(device, precision, kernel, rng, n_vertices, n_frames);
          else
            check_device<double>(device, precision, kernel, rng, n_vertices, n_frames);
        }
  });
}

TEST_CASE("normals: one FrameNormals through blocks that grow and shrink", "[kernel][normals]") {
  const unsigned seed = test_seed(204);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape mesh = random_grid(rng, 500);
  const std::vector<float> values = moving_frames<float>(mesh, 40);
  for (const NormalsKernel kernel : kEveryKernel) {
    INFO(kernel_name(kernel));
    FrameNormals normals(Backend{test_device(), Precision::f32}, mesh.F, 500, kernel);
    // A block past a larger one reads the larger one's frames in its last vector's spare lanes; the normals of a
    // block stay valid until the next one.
    for (const int n_frames : {33, 5, 40, 1, 17, 16, 39}) {
      INFO(n_frames << " frames");
      const FrameBlock block = block_at(values, n_frames, 500, 40 - n_frames);
      const FrameBlock out = normals.add_normals(block);
      REQUIRE(out.normals_f32 != nullptr);
      check_block(out, vertex_normals_reference(block, mesh.F), true);
    }
  }
}

TEST_CASE("normals: double frames on a float device and the reference backend", "[kernel][normals]") {
  const unsigned seed = test_seed(202);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape mesh = random_grid(rng, 200);
  const std::vector<double> values = moving_frames<double>(mesh, 3);
  const FrameBlock block = block_at(values, 3, 200);
  const std::vector<double> reference = vertex_normals_reference(block, mesh.F);
  FrameNormals eigen(Backend{}, mesh.F, 200);
  const FrameBlock on_reference = eigen.add_normals(block);
  REQUIRE(on_reference.normals_f64 != nullptr);
  for (std::size_t k = 0; k < reference.size(); ++k) REQUIRE(on_reference.normals_f64[k] == reference[k]);
  for (const NormalsKernel kernel : kEveryKernel) {
    INFO(kernel_name(kernel));
    FrameNormals device(Backend{test_device(), Precision::f32}, mesh.F, 200, kernel);
    const FrameBlock on_device = device.add_normals(block);
    REQUIRE(on_device.normals_f64 != nullptr);
    for (std::size_t k = 0; k < reference.size(); ++k)
      REQUIRE(std::abs(on_device.normals_f64[k] - reference[k]) <= kFloatNormalTolerance);
  }
}

TEST_CASE("normals: the reference is unit, outward on a sphere, turns with the mesh, zero when isolated", "[normals]") {
  const Shape sphere = icosphere(3);
  const Eigen::MatrixXd N = vertex_normals_reference(sphere.V, sphere.F);
  for (int i = 0; i < sphere.n_vertices(); ++i) {
    INFO("vertex " << i);
    REQUIRE(std::abs(N.row(i).norm() - 1.0) < 1e-12);
    REQUIRE(N.row(i).dot(sphere.V.row(i).normalized()) > 0.999);
  }
  const Eigen::Matrix3d R = Eigen::AngleAxisd(1.1, Eigen::Vector3d(-2, 1, 0.5).normalized()).toRotationMatrix();
  const Eigen::MatrixXd turned = vertex_normals_reference(sphere.V * R.transpose() * 3.0, sphere.F);
  CHECK((turned - N * R.transpose()).cwiseAbs().maxCoeff() < 1e-12);
  // Reversed faces flip every normal.
  Eigen::MatrixXi reversed = sphere.F;
  reversed.col(1).swap(reversed.col(2));
  CHECK((vertex_normals_reference(sphere.V, reversed) + N).cwiseAbs().maxCoeff() < 1e-12);
  // A flat square of two triangles of different areas, and an isolated vertex.
  Eigen::MatrixXd V(5, 3);
  V << 0, 0, 0, 2, 0, 0, 2, 1, 0, 0, 1, 0, 7, 7, 7;
  Eigen::MatrixXi F(2, 3);
  F << 0, 1, 2, 0, 2, 3;
  const Eigen::MatrixXd flat = vertex_normals_reference(V, F);
  for (int i = 0; i < 4; ++i) CHECK((flat.row(i) - Eigen::RowVector3d(0, 0, 1)).norm() < 1e-15);
  CHECK(flat.row(4).norm() == 0.0);
  // Area weighting: a vertex between a large face in z = 0 and a small one tilted up leans to the large one.
  Eigen::MatrixXd W(4, 3);
  W << 0, 0, 0, 4, 0, 0, 0, 4, 0, 0, -0.1, 0.1;
  Eigen::MatrixXi G(2, 3);
  G << 0, 1, 2, 0, 3, 1;
  const Eigen::Vector3d big = Eigen::Vector3d(4, 0, 0).cross(Eigen::Vector3d(0, 4, 0));
  const Eigen::Vector3d small = Eigen::Vector3d(0, -0.1, 0.1).cross(Eigen::Vector3d(4, 0, 0));
  CHECK((vertex_normals_reference(W, G).row(0).transpose() - (big + small).normalized()).norm() < 1e-15);
  require_error([&] { vertex_normals_reference(V, Eigen::MatrixXi::Constant(1, 3, 5)); }, Exit::data, {"vertex 5"});
}
