// The intrinsic polygon kernel against its Eigen reference, and its frames' closure in float.
#include "morphcl/affine_frames.hpp"
#include "morphcl/builtin_shapes.hpp"
#include "morphcl/intrinsic.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

// A random star-shaped (so simple) counter-clockwise polygon of n vertices around `centre`.
Eigen::MatrixXd star_polygon(std::mt19937& rng, int n, Eigen::RowVector2d centre) {
  std::uniform_real_distribution<double> radius(0.6, 1.4), jitter(-0.3, 0.3);
  Eigen::MatrixXd P(n, 2);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * 3.14159265358979323846 * (i + jitter(rng)) / n;
    const double r = radius(rng);
    P.row(i) = centre + r * Eigen::RowVector2d(std::cos(a), std::sin(a));
  }
  return P;
}

struct DeviceRun {
  Discrepancy d;
  double worst_gap = 0;  // largest closing gap over the frames, relative to the frame's perimeter
};

DeviceRun device_vs_reference(const IntrinsicPlan& plan, const std::vector<double>& ts, Precision precision,
                              int work_group = 0) {
  const auto reference = intrinsic_frames_reference(plan, ts);
  DeviceRun run;
  intrinsic(
      Backend{test_device(), precision}, plan, ts,
      [&](const FrameBlock& block) {
        run.d.merge(compare(block, reference.data() + block.values_per_frame() * block.first_frame));
        for (int f = 0; f < block.n_frames; ++f) {
          // The closing edge is the interpolated edge n - 1 with its length change; compare the polygon the device
          // wrote against that edge from the reference's last vertex.
          const double t = ts[block.first_frame + f];
          const Eigen::VectorXd S = closing_length_changes(plan, t);
          const int n = plan.n;
          const double L = (1 - t) * plan.LP(n - 1) + t * plan.LQ(n - 1) + S(n - 1);
          const double alpha = (1 - t) * plan.alphaP(n - 1) + t * plan.alphaQ(n - 1);
          double perimeter = 0;
          for (int i = 0; i < n; ++i) {
            const int k = (i + 1) % n;
            perimeter += std::hypot(block.at(f, k, 0) - block.at(f, i, 0), block.at(f, k, 1) - block.at(f, i, 1));
          }
          const double gx = block.at(f, n - 1, 0) + L * std::cos(alpha) - block.at(f, 0, 0);
          const double gy = block.at(f, n - 1, 1) + L * std::sin(alpha) - block.at(f, 0, 1);
          run.worst_gap = std::max(run.worst_gap, std::hypot(gx, gy) / perimeter);
        }
      },
      work_group);
  return run;
}

}  // namespace

TEST_CASE("intrinsic: device frames match reference for odd vertex and frame counts", "[kernel][intrinsic]") {
  const unsigned seed = test_seed(31);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int n : {3, 4, 7, 93, 1000, 100003})
    for (int n_frames : {1, 3, 17})
      for (Anchor anchor : {Anchor::centroid, Anchor::vertex}) {
        const Eigen::MatrixXd P = star_polygon(rng, n, Eigen::RowVector2d(0, 0));
        const Eigen::MatrixXd Q = star_polygon(rng, n, Eigen::RowVector2d(2, 1));
        IntrinsicOptions options;
        options.anchor = anchor;
        options.anchor_vertex = n / 2;
        const IntrinsicPlan plan = make_intrinsic_plan(P, Q, options);
        for (Precision precision : {Precision::f32, Precision::f64}) {
          if (precision == Precision::f64 && !test_device().info().fp64) continue;
          // The automatic group (1 work-item per frame on a CPU) and the reductions and scans of larger groups.
          for (int group : {0, 4, 64, 256}) {
            const DeviceRun run = device_vs_reference(plan, uniform_ts(n_frames), precision, group);
            INFO("group " << group << ", n " << n << ", F " << n_frames << ", anchor "
                          << (anchor == Anchor::centroid ? "centroid" : "vertex") << ", "
                          << (precision == Precision::f32 ? "float" : "double") << ": " << run.d.describe()
                          << ", worst closing gap " << run.worst_gap << " of the perimeter");
            CHECK(run.d.compared == static_cast<long long>(n) * n_frames * 2);
            // A prefix sum of n float edges drifts like sqrt(n) ulps of the polygon's size.
            const double tol = precision == Precision::f32 ? kFloatTolerance * std::max(1.0, std::sqrt(n / 1000.0))
                                                           : kDoubleTolerance * std::max(1.0, std::sqrt(n / 1000.0));
            CHECK(run.d.within(tol));
            CHECK(run.worst_gap <= (precision == Precision::f32 ? 1e-6 : 1e-12) * std::max(1.0, std::sqrt(n / 1000.0)));
          }
        }
      }
}

TEST_CASE("intrinsic: the arm straightens on the device keeping its length", "[kernel][intrinsic]") {
  const Shape bent = bent_arm(150.0 * 3.14159265358979323846 / 180.0, 40), straight = bent_arm(0.0, 40);
  const IntrinsicPlan plan = make_intrinsic_plan(bent.V, straight.V);
  const DeviceRun run = device_vs_reference(plan, uniform_ts(17), Precision::f32);
  INFO(run.d.describe());
  CHECK(run.d.within(kFloatTolerance));
  CHECK(run.worst_gap <= 1e-6);
}
