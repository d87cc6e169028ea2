// The intrinsic polygon kernel against its Eigen reference, and its frames' closure in float.
#include "morphcl/frames.hpp"
#include "morphcl/methods/affine_frames.hpp"
#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/methods/intrinsic.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

// A random star-shaped (so simple) counter-clockwise polygon of n vertices around `centre`.
Eigen::MatrixXd star_polygon(std::mt19937& rng, int n, Eigen::RowVector2d centre) {
  std::uniform_real_distribution<double> radius(0.6, 1.4), jitter(-0.3, 0.3);
  Eigen::MatrixXd P(n, 2);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * (i + jitter(rng)) / n;
    const double r = radius(rng);
    P.row(i) = centre + r * Eigen::RowVector2d(std::cos(a), std::sin(a));
  }
  return P;
}

// An ellipse (semi-axes 1 and 0.6) whose radius ripples by 10% in 7 lobes of random phase, sampled at n
// increasing parameters jittered by up to a quarter step: a smooth curve, star-shaped about the origin, so simple.
Eigen::MatrixXd ripple_ellipse(std::mt19937& rng, int n) {
  constexpr double kTwoPi = 2 * kPi;
  std::uniform_real_distribution<double> jitter(-0.25, 0.25), phase(0, kTwoPi);
  const double lobes_at = phase(rng);
  Eigen::MatrixXd V(n, 2);
  for (int i = 0; i < n; ++i) {
    const double u = kTwoPi * (i + jitter(rng)) / n, r = 1 + 0.1 * std::cos(7 * u + lobes_at);
    V.row(i) << r * std::cos(u), 0.6 * r * std::sin(u);
  }
  return V;
}

// Every frame the device computes, as doubles: ts.size() by n by 2, row-major.
std::vector<double> device_frames(const IntrinsicPlan& plan, const std::vector<double>& ts, Precision precision,
                                  int work_group) {
  std::vector<double> frames(ts.size() * 2 * static_cast<std::size_t>(plan.n));
  intrinsic(
      Backend{test_device(), precision}, plan, ts,
      [&](const FrameBlock& block) {
        for (int f = 0; f < block.n_frames; ++f)
          for (int i = 0; i < block.n_vertices; ++i)
            for (int c = 0; c < 2; ++c)
              frames[(static_cast<std::size_t>(block.first_frame + f) * plan.n + i) * 2 + c] = block.at(f, i, c);
      },
      work_group);
  return frames;
}

Eigen::MatrixXd frame_of(const std::vector<double>& frames, int f, int n) {
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>>(
      frames.data() + static_cast<std::size_t>(f) * n * 2, n, 2);
}

// The size of a frame: the largest distance of a vertex from the vertex centroid.
double extent(const Eigen::MatrixXd& V) {
  const Eigen::RowVector2d centroid = V.colwise().mean();
  return (V.rowwise() - centroid).rowwise().norm().maxCoeff();
}

// How far (relative) the bent arm's length may move from its ends' (both 1) over the frames. The closing changes
// move the sides' total by less than float rounding (measured 5e-7 on PoCL in float); linear blending, by 0.33.
constexpr double kArmLengthChange = 1e-5;

struct DeviceRun {
  Discrepancy d;
  double worst_gap = 0;  // largest closing gap over the frames, relative to the frame's perimeter
  double walk = 0;       // largest sqrt(sum_i L_i^2) of the reference's frames: what walk_tolerance scales with
};

DeviceRun device_vs_reference(const IntrinsicPlan& plan, const std::vector<double>& ts, Precision precision,
                              int work_group = 0) {
  const auto reference = intrinsic_frames_reference(plan, ts);
  DeviceRun run;
  intrinsic(
      Backend{test_device(), precision}, plan, ts,
      [&](const FrameBlock& block) {
        const double* block_reference = reference.data() + block.values_per_frame() * block.first_frame;
        run.d.merge(compare(block, block_reference));
        for (int f = 0; f < block.n_frames; ++f) {
          const double* R = block_reference + block.values_per_frame() * f;
          double squares = 0;
          for (int i = 0; i < plan.n; ++i) {
            const int k = (i + 1) % plan.n;
            squares += std::pow(R[2 * k] - R[2 * i], 2) + std::pow(R[2 * k + 1] - R[2 * i + 1], 2);
          }
          run.walk = std::max(run.walk, std::sqrt(squares));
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
          // The automatic choice (on a CPU: a vector of frames per work-item for 17 frames, a work-item per frame
          // for 1 and 3, where a vector would be mostly empty), a work-item per frame, and the reductions and
          // scans of larger groups.
          for (int group : {0, 1, 4, 64, 256}) {
            const DeviceRun run = device_vs_reference(plan, frame_times(n_frames), precision, group);
            INFO("group " << group << ", n " << n << ", F " << n_frames << ", anchor "
                          << (anchor == Anchor::centroid ? "centroid" : "vertex") << ", "
                          << (precision == Precision::f32 ? "float" : "double") << ": " << run.d.describe()
                          << ", worst closing gap " << run.worst_gap << " of the perimeter");
            CHECK(run.d.compared == static_cast<long long>(n) * n_frames * 2);
            // Every sum along the polygon is compensated; only each edge's own rounding adds up, like a random
            // walk: on these jagged stars (edges about a quarter of the size) it grows like sqrt(n).
            INFO("walk tolerance " << walk_tolerance(precision, run.walk, run.d.scale));
            CHECK(run.d.within(walk_tolerance(precision, run.walk, run.d.scale)));
            CHECK(run.worst_gap <= (precision == Precision::f32 ? 1e-6 : 1e-12));
          }
        }
      }
}

TEST_CASE("intrinsic: the arm straightens on the device keeping its length", "[kernel][intrinsic]") {
  constexpr int kSegments = 40;
  const Shape bent = bent_arm(150.0 * kPi / 180.0, kSegments), straight = bent_arm(0.0, kSegments);
  const IntrinsicPlan plan = make_intrinsic_plan(bent.V, straight.V);
  const std::vector<double> ts = frame_times(17);
  const DeviceRun run = device_vs_reference(plan, ts, Precision::f32);
  INFO(run.d.describe());
  CHECK(run.d.within(kFloatTolerance));
  CHECK(run.worst_gap <= 1e-6);

  // The arm's length: the mean length of its two sides (vertices 0 to kSegments, and kSegments + 1 to the last),
  // the length of its centreline, 1 when bent and when straight. Each frame keeps it, to the closing changes.
  const auto arm_length = [](const Eigen::MatrixXd& V) {
    double sides = 0;
    for (int k = 0; k < kSegments; ++k)
      sides += (V.row(k + 1) - V.row(k)).norm() + (V.row(kSegments + 2 + k) - V.row(kSegments + 1 + k)).norm();
    return sides / 2;
  };
  const double length_bent = arm_length(bent.V), length_straight = arm_length(straight.V);
  const auto worst_change = [&](const std::vector<double>& frames) {
    double worst = 0;
    for (int f = 0; f < static_cast<int>(ts.size()); ++f) {
      const double t = ts[static_cast<std::size_t>(f)];
      const double want = (1 - t) * length_bent + t * length_straight;
      worst = std::max(worst, std::abs(arm_length(frame_of(frames, f, plan.n)) - want) / want);
    }
    return worst;
  };
  std::vector<double> linear;
  for (double t : ts) {
    const Eigen::MatrixXd V = (1 - t) * bent.V + t * straight.V;
    for (int i = 0; i < plan.n; ++i) linear.insert(linear.end(), {V(i, 0), V(i, 1)});
  }
  const double intrinsic_change = worst_change(device_frames(plan, ts, Precision::f32, 0));
  const double linear_change = worst_change(linear);
  INFO("arm length bent " << length_bent << ", straight " << length_straight << "; largest relative change over the "
                          << "frames: intrinsic " << intrinsic_change << ", linear " << linear_change);
  CHECK(intrinsic_change <= kArmLengthChange);
  // The check can fail: the linear blend of the same ends shortens the arm by far more.
  CHECK(linear_change >= 10 * kArmLengthChange);
}

TEST_CASE("intrinsic: a smooth curve of 10^5 vertices is as accurate on the device as a small polygon, at every t",
          "[kernel][intrinsic]") {
  // The vertices are a sum along the polygon: summed plainly, their error would grow with the vertex count.
  const unsigned seed = test_seed(33);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  constexpr int n = 100'000;
  const Eigen::MatrixXd P = ripple_ellipse(rng, n);
  Eigen::Matrix2d turn;
  turn << std::cos(2.5), -std::sin(2.5), std::sin(2.5), std::cos(2.5);
  const Eigen::MatrixXd Q = P * Eigen::Vector2d(1.3, 0.8).asDiagonal() * turn.transpose();
  const std::vector<double> ts = frame_times(9);
  for (Anchor anchor : {Anchor::centroid, Anchor::vertex}) {
    IntrinsicOptions options;
    options.anchor = anchor;
    options.anchor_vertex = n / 3;
    const IntrinsicPlan plan = make_intrinsic_plan(P, Q, options);
    const std::vector<double> reference = intrinsic_frames_reference(plan, ts);
    for (Precision precision : {Precision::f32, Precision::f64}) {
      if (precision == Precision::f64 && !test_device().info().fp64) continue;
      for (int group : {0, 256}) {
        INFO("anchor " << (anchor == Anchor::centroid ? "centroid" : "vertex") << ", "
                       << (precision == Precision::f32 ? "float" : "double") << ", group " << group);
        const std::vector<double> frames = device_frames(plan, ts, precision, group);
        // Each frame's largest error relative to its size (the largest distance from its centroid).
        double worst = 0;
        int worst_frame = -1;
        for (int f = 0; f < static_cast<int>(ts.size()); ++f) {
          const Eigen::MatrixXd R = frame_of(reference, f, n);
          const double error = (frame_of(frames, f, n) - R).cwiseAbs().maxCoeff() / extent(R);
          if (error > worst) {
            worst = error;
            worst_frame = f;
          }
        }
        // t = 0 and t = 1 are P and Q, up to the closure of the ends' rounding to the device's precision.
        const double to_P = (frame_of(frames, 0, n) - P).cwiseAbs().maxCoeff() / extent(P);
        const double to_Q = (frame_of(frames, static_cast<int>(ts.size()) - 1, n) - Q).cwiseAbs().maxCoeff() / extent(Q);
        INFO("worst relative error " << worst << " at frame " << worst_frame << "; t = 0 from P " << to_P
                                     << ", t = 1 from Q " << to_Q);
        CHECK(worst <= tolerance(precision));
        CHECK(to_P <= tolerance(precision));
        CHECK(to_Q <= tolerance(precision));
      }
    }
  }
}

TEST_CASE("intrinsic open: device frames of open polylines match the reference for odd vertex and frame counts",
          "[kernel][intrinsic]") {
  const unsigned seed = test_seed(32);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> turn(-1.0, 1.0), step(0.5, 1.5);
  for (int n : {2, 7, 93, 1000, 100003})
    for (int n_frames : {1, 3, 17})
      for (Anchor anchor : {Anchor::centroid, Anchor::vertex}) {
        // Two random walks of n vertices (headings wandering by up to a radian a step; they may cross themselves).
        Eigen::MatrixXd P(n, 2), Q(n, 2);
        for (Eigen::MatrixXd* V : {&P, &Q}) {
          double heading = turn(rng);
          V->row(0) << turn(rng), turn(rng);
          for (int i = 1; i < n; ++i) {
            V->row(i) = V->row(i - 1) + step(rng) * Eigen::RowVector2d(std::cos(heading), std::sin(heading)) / std::sqrt(n);
            heading += turn(rng);
          }
        }
        IntrinsicOptions options;
        options.open = true;
        options.anchor = anchor;
        options.anchor_vertex = n / 2;
        const IntrinsicPlan plan = make_intrinsic_plan(P, Q, options);
        const auto ts = frame_times(n_frames);
        const auto reference = intrinsic_frames_reference(plan, ts);
        for (Precision precision : {Precision::f32, Precision::f64}) {
          if (precision == Precision::f64 && !test_device().info().fp64) continue;
          // As for closed polygons: the automatic choice, a work-item per frame and larger groups.
          for (int group : {0, 1, 4, 64, 256}) {
            Discrepancy d;
            double walk = 0;
            intrinsic(
                Backend{test_device(), precision}, plan, ts,
                [&](const FrameBlock& block) {
                  const double* R = reference.data() + block.values_per_frame() * block.first_frame;
                  d.merge(compare(block, R));
                  for (int f = 0; f < block.n_frames; ++f) {
                    double squares = 0;
                    const double* frame = R + block.values_per_frame() * f;
                    for (int i = 0; i + 1 < n; ++i)
                      squares += std::pow(frame[2 * i + 2] - frame[2 * i], 2) + std::pow(frame[2 * i + 3] - frame[2 * i + 1], 2);
                    walk = std::max(walk, std::sqrt(squares));
                  }
                },
                group);
            INFO("group " << group << ", n " << n << ", F " << n_frames << ", anchor "
                          << (anchor == Anchor::centroid ? "centroid" : "vertex") << ", "
                          << (precision == Precision::f32 ? "float" : "double") << ": " << d.describe()
                          << ", walk tolerance " << walk_tolerance(precision, walk, d.scale));
            CHECK(d.compared == static_cast<long long>(n) * n_frames * 2);
            CHECK(d.within(walk_tolerance(precision, walk, d.scale)));
          }
        }
      }
}

TEST_CASE("intrinsic: a vector of frames per work-item gives the reference's frames at every vector width",
          "[kernel][intrinsic]") {
  // On a CPU device the automatic choice walks a vector of frames per work-item (4 to 16 floats, 2 to 8 doubles)
  // wherever the block has frames enough (6 or more here), its last vector partly used: 6, 17 and 33 frames end it
  // at every lane count, closed and open, both anchors.
  const unsigned seed = test_seed(33);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  std::vector<IntrinsicPlan> plans;
  for (const int n : {7, 1000})
    for (const bool open : {false, true})
      for (const Anchor anchor : {Anchor::centroid, Anchor::vertex}) {
        IntrinsicOptions options;
        options.open = open;
        options.anchor = anchor;
        options.anchor_vertex = n / 3;
        plans.push_back(make_intrinsic_plan(star_polygon(rng, n, Eigen::RowVector2d(0, 0)),
                                            star_polygon(rng, n, Eigen::RowVector2d(1, -2)), options));
      }
  at_every_vector_width([&](const Device& device, Precision precision) {
    for (const IntrinsicPlan& plan : plans)
      for (const int n_frames : {6, 17, 33}) {
        const auto ts = frame_times(n_frames);
        const auto reference = intrinsic_frames_reference(plan, ts);
        Discrepancy d;
        double walk = 0;  // the largest sqrt(sum_i L_i^2) of the reference's frames: what walk_tolerance scales with
        intrinsic(Backend{device, precision}, plan, ts, [&](const FrameBlock& block) {
          const double* R = reference.data() + block.values_per_frame() * block.first_frame;
          d.merge(compare(block, R));
          for (int f = 0; f < block.n_frames; ++f) {
            const double* frame = R + block.values_per_frame() * f;
            double squares = 0;
            for (int i = 0; i < plan.n_edges(); ++i) {
              const int k = (i + 1) % plan.n;
              squares += std::pow(frame[2 * k] - frame[2 * i], 2) + std::pow(frame[2 * k + 1] - frame[2 * i + 1], 2);
            }
            walk = std::max(walk, std::sqrt(squares));
          }
        });
        INFO(device.info().vector_bytes << "-byte vectors, " << (precision == Precision::f32 ? "float" : "double")
                                        << ", n " << plan.n << (plan.open ? " open" : " closed") << ", anchor "
                                        << (plan.anchor == Anchor::centroid ? "centroid" : "vertex") << ", F "
                                        << n_frames << ": " << d.describe());
        CHECK(d.compared == static_cast<long long>(plan.n) * n_frames * 2);
        INFO("walk tolerance " << walk_tolerance(precision, walk, d.scale));
        CHECK(d.within(walk_tolerance(precision, walk, d.scale)));
      }
  });
}
