// The blend kernel against the Eigen reference, and the invariants of eq. 4.1 on the device.
#include "morphcl/methods/blend.hpp"

#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

// Runs the whole problem on the device and compares every block with the reference.
Discrepancy device_vs_reference(const BlendProblem& problem, Precision precision, int max_block_frames = 0) {
  DeviceBlend device_blend(test_device(), precision, problem, max_block_frames);
  Discrepancy d;
  for (int first = 0; first < problem.n_frames(); first += device_blend.block_frames()) {
    const int count = std::min(device_blend.block_frames(), problem.n_frames() - first);
    device_blend.compute(first, count);
    device_blend.deliver([&](const FrameBlock& block) {
      d.merge(compare(block, blend_reference(problem, block.first_frame, block.n_frames).data()));
    });
  }
  return d;
}

// All frames of the device's float output, #frames by #V * dim.
std::vector<float> device_frames(const BlendProblem& problem) {
  std::vector<float> frames;
  blend(Backend{test_device(), Precision::f32}, problem, [&](const FrameBlock& block) {
    frames.insert(frames.end(), block.f32, block.f32 + block.values_per_frame() * block.n_frames);
  });
  return frames;
}

std::vector<float> as_float_rows(const Eigen::MatrixXd& shape) {
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows = shape;
  std::vector<float> out(static_cast<std::size_t>(rows.size()));
  for (Eigen::Index j = 0; j < rows.size(); ++j) out[j] = static_cast<float>(rows.data()[j]);
  return out;
}

}  // namespace

TEST_CASE("blend: matches reference for odd vertex, frame and shape counts", "[kernel]") {
  const unsigned seed = test_seed(1);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int n_vertices : {1, 7, 93, 100003})
    for (int n_frames : {1, 3, 17})
      for (int n_shapes : {2, 3, 5})
        for (bool masked : {false, true}) {
          const int dim = (n_vertices + n_frames) % 2 ? 3 : 2;
          BlendProblem p = random_problem(rng, n_vertices, n_frames, n_shapes, dim);
          if (masked) p.mask = (random_matrix(rng, n_vertices, 1, 0, 1)).col(0);
          const Discrepancy d = device_vs_reference(p, Precision::f32);
          INFO("V " << n_vertices << ", F " << n_frames << ", n " << n_shapes << ", dim " << dim << ", mask " << masked
                    << ": " << d.describe());
          CHECK(d.compared == static_cast<long long>(n_vertices) * n_frames * dim);
          CHECK(d.within(kFloatTolerance));
        }
}

TEST_CASE("blend: blocks of frames give the same frames as one launch", "[kernel]") {
  const unsigned seed = test_seed(2);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const BlendProblem p = random_problem(rng, 1000, 17, 3, 3);
  for (int block : {1, 4, 16, 17}) {
    const Discrepancy d = device_vs_reference(p, Precision::f32, block);
    INFO("block " << block << ": " << d.describe());
    CHECK(d.compared == 1000LL * 17 * 3);
    CHECK(d.within(kFloatTolerance));
  }
}

TEST_CASE("blend: a frame larger than a block's 16 MiB is a block of its own", "[kernel]") {
  const unsigned seed = test_seed(9);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  // 1 400 001 vertices of float are 16.8 MB a frame, past kMaxBlockBytes (16 MiB): one frame a block, three blocks.
  const BlendProblem p = random_problem(rng, 1400001, 3, 2, 3);
  DeviceBlend device_blend(test_device(), Precision::f32, p);
  CHECK(device_blend.block_frames() == 1);
  const Discrepancy d = device_vs_reference(p, Precision::f32);
  INFO(d.describe());
  CHECK(d.compared == 1400001LL * 3 * 3);
  CHECK(d.within(kFloatTolerance));
}

TEST_CASE("blend: a sink's exception reaches the caller, and the same blend computes and delivers after it",
          "[kernel]") {
  const unsigned seed = test_seed(10);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const BlendProblem p = random_problem(rng, 93, 17, 2, 3);
  DeviceBlend device_blend(test_device(), Precision::f32, p, 4);
  device_blend.compute(0, 4);
  struct DiskFull {};
  CHECK_THROWS_AS(device_blend.deliver([](const FrameBlock&) { throw DiskFull{}; }), DiskFull);
  // The block was unmapped on the way out: the next block is computed into it and read back as usual.
  device_blend.compute(4, 4);
  Discrepancy d;
  int delivered = 0;
  device_blend.deliver([&](const FrameBlock& block) {
    delivered = block.n_frames;
    CHECK(block.first_frame == 4);
    d.merge(compare(block, blend_reference(p, block.first_frame, block.n_frames).data()));
  });
  CHECK(delivered == 4);
  INFO(d.describe());
  CHECK(d.within(kFloatTolerance));
}

TEST_CASE("blend: double precision matches reference to 1e-12", "[kernel]") {
  if (!test_device().info().fp64) {
    skip("the device has no fp64: double precision is not checked");
    return;
  }
  const unsigned seed = test_seed(3);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int n_vertices : {1, 93, 100003}) {
    BlendProblem p = random_problem(rng, n_vertices, 17, 5, 3);
    p.mask = random_matrix(rng, n_vertices, 1, 0, 1).col(0);
    const Discrepancy d = device_vs_reference(p, Precision::f64);
    INFO("V " << n_vertices << ": " << d.describe());
    CHECK(d.within(kDoubleTolerance));
  }
}

TEST_CASE("blend: t = 0 and t = 1 reproduce the inputs exactly", "[kernel]") {
  const unsigned seed = test_seed(4);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int n_vertices : {1, 7, 100003}) {
    BlendProblem p = random_problem(rng, n_vertices, 3, 2, 3);
    p.weights = two_shape_weights(3);
    const auto frames = device_frames(p);
    const auto source = as_float_rows(p.shapes[0]), target = as_float_rows(p.shapes[1]);
    const std::size_t n = source.size();
    INFO("V " << n_vertices);
    // 1 * a + 0 * b and 0 * a + 1 * b are exact in float.
    CHECK(std::equal(source.begin(), source.end(), frames.begin()));
    CHECK(std::equal(target.begin(), target.end(), frames.begin() + static_cast<long>(2 * n)));
  }
}

TEST_CASE("blend: a mask of zeros leaves the source untouched in every frame", "[kernel]") {
  const unsigned seed = test_seed(5);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  BlendProblem p = random_problem(rng, 93, 17, 3, 3);
  p.mask = Eigen::VectorXd::Zero(93);
  const auto frames = device_frames(p);
  const auto source = as_float_rows(p.shapes[0]);
  for (int f = 0; f < 17; ++f) {
    INFO("frame " << f);
    CHECK(std::equal(source.begin(), source.end(), frames.begin() + static_cast<long>(f * source.size())));
  }
}

TEST_CASE("blend: a masked vertex follows t_i = m_i t", "[kernel]") {
  const unsigned seed = test_seed(6);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const int n_vertices = 7, n_frames = 17;
  BlendProblem p = random_problem(rng, n_vertices, n_frames, 2, 3);
  p.weights = two_shape_weights(n_frames);
  p.mask = random_matrix(rng, n_vertices, 1, 0, 1).col(0);
  const auto frames = device_frames(p);
  double worst = 0;
  for (int f = 0; f < n_frames; ++f)
    for (int i = 0; i < n_vertices; ++i) {
      const double t = p.mask(i) * f / (n_frames - 1);
      for (int c = 0; c < 3; ++c) {
        const double want = (1 - t) * p.shapes[0](i, c) + t * p.shapes[1](i, c);
        worst = std::max(worst, std::abs(frames[(static_cast<std::size_t>(f) * n_vertices + i) * 3 + c] - want));
      }
    }
  INFO("worst " << worst);
  CHECK(worst <= kFloatTolerance * 20);  // coordinates are at most 10 in magnitude
}

TEST_CASE("blend: the full per-vertex transition state matches reference", "[kernel]") {
  const unsigned seed = test_seed(7);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int n_vertices : {1, 93, 100003})
    for (int n_frames : {1, 3}) {
      BlendProblem p = random_problem(rng, n_vertices, n_frames, 3, 3);
      p.vertex_weights = random_matrix(rng, static_cast<Eigen::Index>(n_vertices) * n_frames, 3, 0, 1);
      const Discrepancy d = device_vs_reference(p, Precision::f32);
      INFO("V " << n_vertices << ", F " << n_frames << ": " << d.describe());
      CHECK(d.compared == static_cast<long long>(n_vertices) * n_frames * 3);
      CHECK(d.within(kFloatTolerance));
    }
}

TEST_CASE("blend: the check notices a wrong frame", "[kernel]") {
  // The comparison itself must be able to fail: perturb one device value and see it reported where it is.
  const unsigned seed = test_seed(8);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const BlendProblem p = random_problem(rng, 93, 3, 2, 3);
  auto frames = device_frames(p);
  frames[(2 * 93 + 40) * 3 + 1] += 0.01f;
  FrameBlock block;
  block.n_frames = 3;
  block.n_vertices = 93;
  block.f32 = frames.data();
  const Discrepancy d = compare(block, blend_reference(p, 0, 3).data());
  CHECK_FALSE(d.within(kFloatTolerance));
  CHECK(d.frame == 2);
  CHECK(d.vertex == 40);
  CHECK(d.coord == 1);
}
