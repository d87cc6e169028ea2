// The per-frame affine kernel against its Eigen reference.
#include "morphcl/frames.hpp"
#include "morphcl/methods/affine_frames.hpp"

#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

Discrepancy device_vs_reference(const Eigen::MatrixXd& source, const Eigen::MatrixXd& residual,
                                const std::vector<Eigen::MatrixXd>& matrices, const std::vector<double>& ts,
                                Precision precision, int max_block_frames = 0) {
  const int n_frames = static_cast<int>(matrices.size());
  DeviceAffine device(test_device(), precision, source, residual, n_frames, max_block_frames);
  const auto reference = apply_affine_reference(source, residual, matrices, ts);
  const std::size_t per_frame = static_cast<std::size_t>(source.size());
  Discrepancy d;
  for (int first = 0; first < n_frames; first += device.block_frames()) {
    const int count = std::min(device.block_frames(), n_frames - first);
    device.compute(first, std::vector<Eigen::MatrixXd>(matrices.begin() + first, matrices.begin() + first + count),
                   std::vector<double>(ts.begin() + first, ts.begin() + first + count));
    device.deliver([&](const FrameBlock& block) { d.merge(compare(block, reference.data() + per_frame * first)); });
  }
  return d;
}

}  // namespace

TEST_CASE("affine frames: match reference for odd vertex and frame counts", "[kernel][affine]") {
  const unsigned seed = test_seed(21);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int dim : {2, 3})
    for (int n_vertices : {1, 7, 93, 100003})
      for (int n_frames : {1, 3, 17}) {
        const Eigen::MatrixXd source = random_matrix(rng, n_vertices, dim, -10, 10);
        const Eigen::MatrixXd residual = random_matrix(rng, n_vertices, dim, -1, 1);
        std::vector<Eigen::MatrixXd> matrices;
        std::vector<double> ts;
        for (int f = 0; f < n_frames; ++f) {
          matrices.push_back(random_matrix(rng, dim, dim + 1, -2, 2));
          ts.push_back(n_frames > 1 ? static_cast<double>(f) / (n_frames - 1) : 0.0);
        }
        for (Precision precision : {Precision::f32, Precision::f64}) {
          if (precision == Precision::f64 && !test_device().info().fp64) continue;
          const Discrepancy d = device_vs_reference(source, residual, matrices, ts, precision, n_frames == 17 ? 5 : 0);
          INFO("dim " << dim << ", V " << n_vertices << ", F " << n_frames << ", "
                      << (precision == Precision::f32 ? "float" : "double") << ": " << d.describe());
          CHECK(d.compared == static_cast<long long>(n_vertices) * n_frames * dim);
          // Each value sums dim + 2 products of magnitude up to 20: a few more ulps than a plain blend.
          CHECK(d.within(tolerance(precision) * 4));
        }
      }
}

TEST_CASE("affine frames: the identity at t = 0 reproduces the source exactly", "[kernel][affine]") {
  const unsigned seed = test_seed(22);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int dim : {2, 3}) {
    const Eigen::MatrixXd source = random_matrix(rng, 93, dim, -10, 10);
    const Eigen::MatrixXd residual = random_matrix(rng, 93, dim, -1, 1);
    Eigen::MatrixXd identity = Eigen::MatrixXd::Zero(dim, dim + 1);
    identity.leftCols(dim).setIdentity();
    DeviceAffine device(test_device(), Precision::f32, source, residual, 1);
    device.compute(0, {identity}, {0.0});
    device.deliver([&](const FrameBlock& block) {
      bool same = true;
      for (int i = 0; i < 93; ++i)
        for (int c = 0; c < dim; ++c) same = same && block.at(0, i, c) == static_cast<double>(static_cast<float>(source(i, c)));
      CHECK(same);
    });
  }
}

TEST_CASE("affine frames: the method on the device matches the plan's reference", "[kernel][affine]") {
  const unsigned seed = test_seed(23);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int dim : {2, 3})
    for (int n_vertices : {4, 93, 100003})
      for (int n_frames : {1, 3, 17}) {
        const Eigen::MatrixXd V0 = random_matrix(rng, n_vertices, dim, -5, 5);
        // A turned, stretched and sheared copy with some non-affine noise.
        const Eigen::MatrixXd M = random_matrix(rng, dim, dim, -1, 1) + 2 * Eigen::MatrixXd::Identity(dim, dim);
        const Eigen::MatrixXd V1 = V0 * M.transpose() + random_matrix(rng, n_vertices, dim, -0.1, 0.1);
        AffineOptions options;
        options.reflections = ReflectionPolicy::flip_smallest;
        const AffinePlan plan = make_affine_plan(V0, V1, options);
        const auto ts = frame_times(n_frames);
        const auto reference = affine_frames_reference(plan, V0, ts);
        Discrepancy d;
        affine(Backend{test_device(), Precision::f32}, plan, V0, ts, [&](const FrameBlock& block) {
          d.merge(compare(block, reference.data() + block.values_per_frame() * block.first_frame));
        });
        INFO("dim " << dim << ", V " << n_vertices << ", F " << n_frames << ": " << d.describe());
        CHECK(d.compared == static_cast<long long>(n_vertices) * n_frames * dim);
        CHECK(d.within(kFloatTolerance * 4));
      }
}
