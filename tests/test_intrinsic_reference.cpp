// The intrinsic plan and its Eigen reference: closure, the ends, minimality, rigid turns, lengths kept where the
// linear blend shortens them, headings across the branch cut, the singular system, the simplicity sweep, errors.
#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <regex>
#include <string>
#include <vector>

#include "morphcl/frames.hpp"
#include "morphcl/methods/intrinsic.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {

// Exact up to rounding: the walk along n edges and the unwrapped headings stay within a few hundred ulps.
constexpr double kExact = 1e-12;
// The reference's own rounding, against the same frames in long double: a few dozen ulps of the frame's size.
constexpr double kDoubleRounding = 1e-14;
// How far (relative) a frame's edge may leave the range of its ends' lengths. Edges whose ends agree weigh L_tol^2,
// about 1e-6 of a changing edge's weight, so the closing change S falls on the changing edges almost entirely.
constexpr double kLengthSlack = 1e-6;
// The closing change is a correction: small beside the edges it corrects.
constexpr double kSmallChange = 0.01;

double degrees(double d) { return d * kPi / 180; }

Eigen::Matrix2d rotation(double a) {
  Eigen::Matrix2d R;
  R << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return R;
}

// A star-shaped polygon around the origin: vertex i at angle 2 pi i / n (jittered by under a fifth of a step) and
// radius in [0.5, 1.5]; simple and counter-clockwise because the angles increase by less than pi.
Eigen::MatrixXd star_polygon(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> jitter(-0.2, 0.2), radius(0.5, 1.5);
  Eigen::MatrixXd V(n, 2);
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * (i + jitter(rng)) / n, r = radius(rng);
    V.row(i) << r * std::cos(a), r * std::sin(a);
  }
  return V;
}

Eigen::MatrixXd reversed(const Eigen::MatrixXd& V) { return V.colwise().reverse(); }

Eigen::MatrixXd rigidly_moved(const Eigen::MatrixXd& V, double angle, const Eigen::RowVector2d& shift) {
  return (V * rotation(angle).transpose()).rowwise() + shift;
}

Eigen::MatrixXd frame(const std::vector<double>& frames, int f, int n) {
  Eigen::MatrixXd V(n, 2);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 2; ++c) V(i, c) = frames[static_cast<std::size_t>((f * n + i) * 2 + c)];
  return V;
}

Eigen::VectorXd edge_lengths(const Eigen::MatrixXd& V) {
  const Eigen::Index n = V.rows();
  Eigen::VectorXd L(n);
  for (Eigen::Index i = 0; i < n; ++i) L(i) = (V.row((i + 1) % n) - V.row(i)).norm();
  return L;
}

double signed_area(const Eigen::MatrixXd& V) {
  double twice = 0;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const Eigen::Index j = (i + 1) % V.rows();
    twice += (V(i, 0) - V(0, 0)) * (V(j, 1) - V(0, 1)) - (V(j, 0) - V(0, 0)) * (V(i, 1) - V(0, 1));
  }
  return twice / 2;
}

double size_of(const Eigen::MatrixXd& V) { return V.cwiseAbs().maxCoeff(); }

// The largest distance from the centroid: the size that rounding along the walk scales with.
double extent(const Eigen::MatrixXd& V) {
  const Eigen::RowVector2d c = V.colwise().mean();
  return (V.rowwise() - c).rowwise().norm().maxCoeff();
}

double max_abs(const Eigen::MatrixXd& M) { return M.cwiseAbs().maxCoeff(); }

std::vector<double> random_ts(std::mt19937& rng, int n_frames) {
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> ts(static_cast<std::size_t>(n_frames));
  for (double& t : ts) t = u(rng);
  return ts;
}

std::vector<double> samples(int n) {
  std::vector<double> ts(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) ts[static_cast<std::size_t>(k)] = static_cast<double>(k) / (n - 1);
  return ts;
}

struct FrameEdges {
  Eigen::VectorXd length, alpha;
};

FrameEdges interpolated(const IntrinsicPlan& plan, double t) {
  return {(1 - t) * plan.LP + t * plan.LQ, (1 - t) * plan.alphaP + t * plan.alphaQ};
}

// |v_{n-1} + (L_{n-1} + S_{n-1}) (cos, sin) - v_0| over the perimeter, and the largest gap between the frame's
// edges and (L_i + S_i)(cos alpha_i, sin alpha_i) over the size: the frame is the closed walk the plan describes.
void check_frame_is_closed_walk(const IntrinsicPlan& plan, double t, const Eigen::MatrixXd& V) {
  const int n = plan.n;
  const FrameEdges e = interpolated(plan, t);
  const Eigen::VectorXd S = closing_length_changes(plan, t);
  const Eigen::VectorXd length = e.length + S;
  double worst_edge = 0;
  for (int i = 0; i + 1 < n; ++i) {
    const Eigen::RowVector2d want = length(i) * Eigen::RowVector2d(std::cos(e.alpha(i)), std::sin(e.alpha(i)));
    worst_edge = std::max(worst_edge, (V.row(i + 1) - V.row(i) - want).cwiseAbs().maxCoeff());
  }
  const Eigen::RowVector2d last =
      length(n - 1) * Eigen::RowVector2d(std::cos(e.alpha(n - 1)), std::sin(e.alpha(n - 1)));
  const double gap = (V.row(n - 1) + last - V.row(0)).norm();
  INFO("t " << t << ", closing gap " << gap << ", perimeter " << length.sum() << ", worst edge " << worst_edge);
  CHECK(gap <= kExact * length.sum());
  CHECK(worst_edge <= kExact * size_of(V));
}

// The reference point of a frame: its vertex centroid, or vertex K.
Eigen::RowVector2d anchor_of(const IntrinsicPlan& plan, const Eigen::MatrixXd& V) {
  return plan.anchor == Anchor::vertex ? Eigen::RowVector2d(V.row(plan.anchor_vertex))
                                       : Eigen::RowVector2d(V.colwise().mean());
}

double g(const Eigen::VectorXd& S, const Eigen::VectorXd& w) { return (S.array().square() / w.array()).sum(); }

// Exact in double for small integer coordinates: the brute-force test of the sweep.
double cross(const Eigen::RowVector2d& a, const Eigen::RowVector2d& b, const Eigen::RowVector2d& c) {
  return (b(0) - a(0)) * (c(1) - a(1)) - (b(1) - a(1)) * (c(0) - a(0));
}

bool on_segment(const Eigen::RowVector2d& a, const Eigen::RowVector2d& b, const Eigen::RowVector2d& c) {
  return cross(a, b, c) == 0 && std::min(a(0), b(0)) <= c(0) && c(0) <= std::max(a(0), b(0)) &&
         std::min(a(1), b(1)) <= c(1) && c(1) <= std::max(a(1), b(1));
}

// Whether edges i and j (i != j) share a point other than the vertex that adjacent edges share.
bool edges_meet(const Eigen::MatrixXd& V, int i, int j) {
  const int n = static_cast<int>(V.rows());
  const Eigen::RowVector2d a = V.row(i), b = V.row((i + 1) % n), c = V.row(j), d = V.row((j + 1) % n);
  if ((i + 1) % n == j) return on_segment(a, b, d) || on_segment(c, d, a);
  if ((j + 1) % n == i) return on_segment(c, d, b) || on_segment(a, b, c);
  const double o1 = cross(a, b, c), o2 = cross(a, b, d), o3 = cross(c, d, a), o4 = cross(c, d, b);
  if (((o1 > 0 && o2 < 0) || (o1 < 0 && o2 > 0)) && ((o3 > 0 && o4 < 0) || (o3 < 0 && o4 > 0))) return true;
  return on_segment(a, b, c) || on_segment(a, b, d) || on_segment(c, d, a) || on_segment(c, d, b);
}

bool brute_force_simple(const Eigen::MatrixXd& V) {
  const int n = static_cast<int>(V.rows());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (edges_meet(V, i, j)) return false;
  return true;
}

// The two edge numbers an intersection error names ("edge 3 (...) and edge 7 (...)").
std::pair<int, int> named_edges(const std::string& message) {
  static const std::regex pattern("edge ([0-9]+) .* and edge ([0-9]+) ");
  std::smatch m;
  if (!std::regex_search(message, m, pattern)) return {-1, -1};
  return {std::stoi(m[1]), std::stoi(m[2])};
}

// The exterior angle at vertex i of V, in (-pi, pi].
double exterior_angle(const Eigen::MatrixXd& V, int i) {
  const int n = static_cast<int>(V.rows());
  const Eigen::RowVector2d a = V.row(i) - V.row((i + n - 1) % n), b = V.row((i + 1) % n) - V.row(i);
  return std::atan2(a(0) * b(1) - a(1) * b(0), a.dot(b));
}

// The outline of a strip of width 2 h around a centre line of unit segments with the given turns at its joints:
// the right side forward, the left side back, mitred so both sides stay at distance h. Counter-clockwise.
Eigen::MatrixXd strip_outline(const std::vector<double>& turns, double h) {
  const int m = static_cast<int>(turns.size()) + 1;
  std::vector<Eigen::RowVector2d> centre{Eigen::RowVector2d(0, 0)};
  std::vector<double> heading{0};
  for (int k = 0; k < m; ++k) {
    centre.push_back(centre.back() + Eigen::RowVector2d(std::cos(heading.back()), std::sin(heading.back())));
    if (k + 1 < m) heading.push_back(heading.back() + turns[static_cast<std::size_t>(k)]);
  }
  Eigen::MatrixXd V(2 * (m + 1), 2);
  for (int k = 0; k <= m; ++k) {
    const double before = heading[static_cast<std::size_t>(std::max(k - 1, 0))];
    const double after = heading[static_cast<std::size_t>(std::min(k, m - 1))];
    const double mid = (before + after) / 2, stretch = 1 / std::cos((after - before) / 2);
    const Eigen::RowVector2d miter = h * stretch * Eigen::RowVector2d(-std::sin(mid), std::cos(mid));
    V.row(k) = centre[static_cast<std::size_t>(k)] - miter;
    V.row(2 * m + 1 - k) = centre[static_cast<std::size_t>(k)] + miter;
  }
  return V;
}

// An ellipse (semi-axes 1 and 0.6) whose radius ripples by 10% in 7 lobes of random phase, sampled at n
// increasing parameters jittered by up to a quarter step: smooth, and star-shaped about the origin, so simple.
Eigen::MatrixXd ripple_ellipse(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> jitter(-0.25, 0.25), phase(0, 2 * kPi);
  const double lobes_at = phase(rng);
  Eigen::MatrixXd V(n, 2);
  for (int i = 0; i < n; ++i) {
    const double u = 2 * kPi * (i + jitter(rng)) / n, r = 1 + 0.1 * std::cos(7 * u + lobes_at);
    V.row(i) << r * std::cos(u), 0.6 * r * std::sin(u);
  }
  return V;
}

// Neumaier's compensated sum in long double.
struct LongSum {
  long double sum = 0, comp = 0;
  void add(long double x) {
    const long double t = sum + x;
    comp += std::abs(sum) >= std::abs(x) ? (sum - t) + x : (x - t) + sum;
    sum = t;
  }
  long double value() const { return sum + comp; }
};

// Frame t of the plan computed again from its lengths and headings in long double (64-bit significands on x86,
// 11 bits more than double), every sum compensated: a yardstick for the reference's rounding. n by 2.
Eigen::MatrixXd long_double_frame(const IntrinsicPlan& plan, double t) {
  using real = long double;
  const int n = plan.n;
  std::vector<real> L(n), c(n), s(n);
  LongSum wcc, wsc, wss, lc, ls;
  for (int i = 0; i < n; ++i) {
    L[i] = (1 - real(t)) * plan.LP(i) + real(t) * plan.LQ(i);
    const real alpha = (1 - real(t)) * plan.alphaP(i) + real(t) * plan.alphaQ(i);
    c[i] = std::cos(alpha);
    s[i] = std::sin(alpha);
    const real w = plan.w(i);
    wcc.add(w * c[i] * c[i]);
    wsc.add(w * s[i] * c[i]);
    wss.add(w * s[i] * s[i]);
    lc.add(L[i] * c[i]);
    ls.add(L[i] * s[i]);
  }
  const real det = wcc.value() * wss.value() - wsc.value() * wsc.value();
  const real lambda1 = 2 * (wss.value() * lc.value() - wsc.value() * ls.value()) / det;
  const real lambda2 = 2 * (wcc.value() * ls.value() - wsc.value() * lc.value()) / det;
  std::vector<real> x(n), y(n);
  LongSum wx, wy, cx, cy;
  for (int i = 0; i < n; ++i) {
    x[i] = wx.value();
    y[i] = wy.value();
    cx.add(x[i]);
    cy.add(y[i]);
    const real length = L[i] - real(0.5) * plan.w(i) * (lambda1 * c[i] + lambda2 * s[i]);
    wx.add(length * c[i]);
    wy.add(length * s[i]);
  }
  const bool vertex = plan.anchor == Anchor::vertex;
  const real shift_x = (1 - real(t)) * plan.anchorP(0) + real(t) * plan.anchorQ(0) -
                       (vertex ? x[plan.anchor_vertex] : cx.value() / n);
  const real shift_y = (1 - real(t)) * plan.anchorP(1) + real(t) * plan.anchorQ(1) -
                       (vertex ? y[plan.anchor_vertex] : cy.value() / n);
  Eigen::MatrixXd V(n, 2);
  for (int i = 0; i < n; ++i) V.row(i) << static_cast<double>(x[i] + shift_x), static_cast<double>(y[i] + shift_y);
  return V;
}

}  // namespace

TEST_CASE("intrinsic: the plan holds the lengths, unwrapped headings and weights", "[intrinsic]") {
  const unsigned seed = test_seed(601);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int n : {3, 4, 7, 93, 1000})
    for (bool clockwise : {false, true}) {
      INFO("#V " << n << ", clockwise " << clockwise);
      Eigen::MatrixXd P = star_polygon(rng, n), Q = star_polygon(rng, n);
      if (clockwise) {
        P = reversed(P);
        Q = reversed(Q);
      }
      const IntrinsicPlan plan = make_intrinsic_plan(P, Q);
      REQUIRE(plan.n == n);
      CHECK(max_abs(plan.LP - edge_lengths(P)) <= kExact);
      CHECK(max_abs(plan.LQ - edge_lengths(Q)) <= kExact);
      for (int k = 0; k < 2; ++k) {
        const Eigen::MatrixXd& V = k == 0 ? P : Q;
        const Eigen::VectorXd& L = k == 0 ? plan.LP : plan.LQ;
        const Eigen::VectorXd& alpha = k == 0 ? plan.alphaP : plan.alphaQ;
        double worst_edge = 0, worst_turn = 0;
        for (int i = 0; i < n; ++i) {
          const Eigen::RowVector2d e = V.row((i + 1) % n) - V.row(i);
          worst_edge =
              std::max(worst_edge,
                       (L(i) * Eigen::RowVector2d(std::cos(alpha(i)), std::sin(alpha(i))) - e).cwiseAbs().maxCoeff());
          if (i > 0) worst_turn = std::max(worst_turn, std::abs(alpha(i) - alpha(i - 1) - exterior_angle(V, i)));
        }
        CHECK(worst_edge <= kExact);
        CHECK(worst_turn <= kExact);
        // Around the polygon once, the headings turn by 2 pi in the sense of the orientation.
        const double total = alpha(n - 1) + exterior_angle(V, 0) - alpha(0);
        CHECK(std::abs(total - (clockwise ? -2 : 2) * kPi) <= kExact);
      }
      CHECK(std::abs(plan.alphaQ(0) - plan.alphaP(0)) <= kPi);
      const double length_floor =
          std::max(1e-4 * max_abs(plan.LP - plan.LQ), 1e-4 * (plan.LP.sum() + plan.LQ.sum()) / (2 * n));
      const Eigen::VectorXd want_w = (plan.LP - plan.LQ).cwiseAbs().cwiseMax(length_floor).array().square().matrix();
      CHECK(max_abs(plan.w - want_w) == 0);
      CHECK(max_abs(plan.anchorP - P.colwise().mean()) <= kExact);
      CHECK(max_abs(plan.anchorQ - Q.colwise().mean()) <= kExact);
    }
}

TEST_CASE("intrinsic: every frame is closed", "[intrinsic]") {
  const unsigned seed = test_seed(602);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(-kPi, kPi), scale(0.5, 2);
  for (int n : {3, 4, 7, 93, 1000, 100003})
    for (int target = 0; target < 3; ++target) {
      const char* const names[] = {"random star", "similar copy", "random star, both clockwise"};
      const int n_frames = target == 0 ? 1 : target == 1 ? 3 : 17;
      INFO("#V " << n << ", target " << names[target] << ", frames " << n_frames);
      Eigen::MatrixXd P = star_polygon(rng, n), Q;
      if (target == 1) {
        Q = rigidly_moved(scale(rng) * P, angle(rng), Eigen::RowVector2d(3, -4));
      } else {
        Q = star_polygon(rng, n);
        if (target == 2) {
          P = reversed(P);
          Q = reversed(Q);
        }
      }
      IntrinsicOptions options;
      if (n_frames == 17) {
        options.anchor = Anchor::vertex;
        options.anchor_vertex = n / 2;
      }
      const IntrinsicPlan plan = make_intrinsic_plan(P, Q, options);
      const std::vector<double> ts = random_ts(rng, n_frames);
      const std::vector<double> frames = intrinsic_frames_reference(plan, ts);
      REQUIRE(frames.size() == ts.size() * 2 * static_cast<std::size_t>(n));
      for (int f = 0; f < n_frames; ++f) {
        const double t = ts[static_cast<std::size_t>(f)];
        const Eigen::MatrixXd V = frame(frames, f, n);
        check_frame_is_closed_walk(plan, t, V);
        const Eigen::RowVector2d want = (1 - t) * plan.anchorP + t * plan.anchorQ;
        CHECK(max_abs(anchor_of(plan, V) - want) <= kExact * size_of(V));
      }
    }
}

TEST_CASE("intrinsic: t = 0 and t = 1 reproduce P and Q", "[intrinsic]") {
  const unsigned seed = test_seed(603);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int n : {3, 4, 7, 93, 1000, 100003})
    for (Anchor anchor : {Anchor::centroid, Anchor::vertex}) {
      INFO("#V " << n << ", vertex anchor " << (anchor == Anchor::vertex));
      const Eigen::MatrixXd P = star_polygon(rng, n);
      const Eigen::MatrixXd Q = (2.5 * star_polygon(rng, n)).rowwise() + Eigen::RowVector2d(7, 1);
      IntrinsicOptions options;
      options.anchor = anchor;
      options.anchor_vertex = std::uniform_int_distribution<int>(0, n - 1)(rng);
      const IntrinsicPlan plan = make_intrinsic_plan(P, Q, options);
      const std::vector<double> frames = intrinsic_frames_reference(plan, {0.0, 1.0});
      CHECK(max_abs(frame(frames, 0, n) - P) <= kExact * extent(P));
      CHECK(max_abs(frame(frames, 1, n) - Q) <= kExact * extent(Q));
      // P and Q are closed: their closing changes vanish.
      CHECK(max_abs(closing_length_changes(plan, 0)) <= kExact * plan.LP.maxCoeff());
      CHECK(max_abs(closing_length_changes(plan, 1)) <= kExact * plan.LQ.maxCoeff());
    }
}

TEST_CASE("intrinsic: the reference is exact to double rounding however many vertices", "[intrinsic]") {
  if (std::numeric_limits<long double>::digits <= std::numeric_limits<double>::digits) {
    skip("long double is no wider than double here: no yardstick for the reference");
    return;
  }
  const unsigned seed = test_seed(610);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int n : {10, 1000, 100000})
    for (Anchor anchor : {Anchor::centroid, Anchor::vertex}) {
      INFO("#V " << n << ", vertex anchor " << (anchor == Anchor::vertex));
      const Eigen::MatrixXd P = ripple_ellipse(rng, n);
      const Eigen::MatrixXd Q = P * Eigen::Vector2d(1.3, 0.8).asDiagonal() * rotation(2.5).transpose();
      IntrinsicOptions options;
      options.anchor = anchor;
      options.anchor_vertex = n / 3;
      const IntrinsicPlan plan = make_intrinsic_plan(P, Q, options);
      const std::vector<double> ts = samples(5);
      const std::vector<double> frames = intrinsic_frames_reference(plan, ts);
      for (int f = 0; f < 5; ++f) {
        const Eigen::MatrixXd want = long_double_frame(plan, ts[static_cast<std::size_t>(f)]);
        const double error = max_abs(frame(frames, f, n) - want) / extent(want);
        INFO("t " << ts[static_cast<std::size_t>(f)] << ", relative error " << error);
        CHECK(error <= kDoubleRounding);
      }
    }
}

TEST_CASE("intrinsic: the length changes are the smallest weighted changes that close the frame", "[intrinsic]") {
  const unsigned seed = test_seed(604);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  for (int n : {3, 4, 7, 93, 1000}) {
    INFO("#V " << n);
    const IntrinsicPlan plan = make_intrinsic_plan(star_polygon(rng, n), 2.0 * star_polygon(rng, n));
    for (double t : random_ts(rng, 3)) {
      INFO("t " << t);
      const FrameEdges e = interpolated(plan, t);
      const Eigen::VectorXd S = closing_length_changes(plan, t);
      Eigen::MatrixXd A(2, n);
      A.row(0) = e.alpha.array().cos().matrix().transpose();
      A.row(1) = e.alpha.array().sin().matrix().transpose();
      CHECK((A * (e.length + S)).norm() <= kExact * e.length.sum());
      const double best = g(S, plan.w);
      for (int trial = 0; trial < 20; ++trial) {
        Eigen::VectorXd d(n);
        for (int i = 0; i < n; ++i) d(i) = normal(rng) * std::sqrt(plan.w(i));
        // Onto the null space of the constraints, so S + d still closes the frame.
        d -= A.transpose() * (A * A.transpose()).ldlt().solve(A * d);
        if (d.norm() == 0) continue;  // a triangle's null space has one dimension, which may be rounding only
        d *= 1e-3 * std::sqrt(best + 1e-30) / std::sqrt(g(d, plan.w));
        CHECK(g(S + d, plan.w) >= best);
        // The first-order change vanishes at the minimum: sum S_i d_i / w_i = 0.
        const double first_order = (S.array() * d.array() / plan.w.array()).sum();
        CHECK(std::abs(first_order) <= 1e-9 * std::sqrt(best * g(d, plan.w)) + 1e-300);
      }
    }
  }
}

TEST_CASE("intrinsic: identical polygons give the polygon in every frame", "[intrinsic]") {
  const unsigned seed = test_seed(605);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int n : {3, 4, 7, 93, 1000}) {
    INFO("#V " << n);
    const Eigen::MatrixXd P = star_polygon(rng, n);
    const IntrinsicPlan plan = make_intrinsic_plan(P, P);
    CHECK(max_abs(plan.alphaQ - plan.alphaP) == 0);
    const std::vector<double> ts = random_ts(rng, 17);
    const std::vector<double> frames = intrinsic_frames_reference(plan, ts);
    double worst = 0;
    for (int f = 0; f < 17; ++f) worst = std::max(worst, max_abs(frame(frames, f, n) - P));
    CHECK(worst <= kExact * size_of(P));
  }
}

TEST_CASE("intrinsic: a rotated, moved copy turns rigidly the short way", "[intrinsic]") {
  const unsigned seed = test_seed(606);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int n : {3, 7, 93, 1000})
    for (double angle : {30.0, 170.0, -170.0, 179.0, -179.0}) {
      INFO("#V " << n << ", angle " << angle);
      const Eigen::MatrixXd P = star_polygon(rng, n).rowwise() + Eigen::RowVector2d(-2, 5);
      const Eigen::RowVector2d shift(4, 3);
      const Eigen::MatrixXd Q = rigidly_moved(P, degrees(angle), shift);
      const IntrinsicPlan plan = make_intrinsic_plan(P, Q);
      CHECK(std::abs(plan.alphaQ(0) - plan.alphaP(0) - degrees(angle)) <= kExact);
      const std::vector<double> ts = samples(17);
      const std::vector<double> frames = intrinsic_frames_reference(plan, ts);
      const Eigen::RowVector2d cP = P.colwise().mean(), cQ = Q.colwise().mean();
      double worst_length = 0, worst_vertex = 0;
      for (int f = 0; f < 17; ++f) {
        const double t = ts[static_cast<std::size_t>(f)];
        const Eigen::MatrixXd V = frame(frames, f, n);
        worst_length = std::max(worst_length, max_abs(edge_lengths(V) - plan.LP) / plan.LP.maxCoeff());
        // Turned by t times the angle about the moving centroid.
        const Eigen::MatrixXd want = rigidly_moved(P.rowwise() - cP, t * degrees(angle), (1 - t) * cP + t * cQ);
        worst_vertex = std::max(worst_vertex, max_abs(V - want));
      }
      CHECK(worst_length <= kExact);
      CHECK(worst_vertex <= kExact * size_of(Q));
    }
}

TEST_CASE("intrinsic: a rotation by exactly 180 degrees turns one way, rigidly", "[intrinsic]") {
  // Every heading of -P differs from P's by pi up to the rounding of atan2, so the short way is a tie: the plan
  // takes Q's first heading in (-pi, pi] of P's, which turns counter-clockwise unless rounding puts it just past
  // -pi. Either way all headings turn by the same amount and the frames are rigid.
  const unsigned seed = test_seed(607);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int n : {3, 4, 7, 93, 1000}) {
    INFO("#V " << n);
    const Eigen::MatrixXd P = star_polygon(rng, n);
    const Eigen::MatrixXd Q = -P;
    const IntrinsicPlan plan = make_intrinsic_plan(P, Q);
    const double turn = plan.alphaQ(0) - plan.alphaP(0);
    INFO("turn " << turn);
    CHECK(std::abs(std::abs(turn) - kPi) <= kExact);
    CHECK(max_abs(plan.alphaQ - plan.alphaP - Eigen::VectorXd::Constant(n, turn)) <= kExact);
    const std::vector<double> ts = samples(3);
    const std::vector<double> frames = intrinsic_frames_reference(plan, ts);
    const Eigen::RowVector2d c = P.colwise().mean();
    const Eigen::MatrixXd mid = frame(frames, 1, n);
    check_frame_is_closed_walk(plan, 0.5, mid);
    CHECK(max_abs(edge_lengths(mid) - plan.LP) <= kExact * plan.LP.maxCoeff());
    // A quarter turn one way or the other about the centroid's path (c to -c passes through 0).
    CHECK(max_abs(mid - rigidly_moved(P.rowwise() - c, turn / 2, Eigen::RowVector2d::Zero())) <= kExact);
  }
}

TEST_CASE("intrinsic: edge lengths stay between the ends' where the linear blend shortens them", "[intrinsic]") {
  const unsigned seed = test_seed(608);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  SECTION("a shape and its copy turned by 180 degrees") {
    for (int n : {7, 93, 1000}) {
      INFO("#V " << n);
      const Eigen::MatrixXd P = star_polygon(rng, n);
      const Eigen::RowVector2d c = P.colwise().mean();
      const Eigen::MatrixXd Q = rigidly_moved(P.rowwise() - c, kPi, c);
      const IntrinsicPlan plan = make_intrinsic_plan(P, Q);
      const std::vector<double> frames = intrinsic_frames_reference(plan, samples(17));
      double worst = 0;
      for (int f = 0; f < 17; ++f) worst = std::max(worst, max_abs(edge_lengths(frame(frames, f, n)) - plan.LP));
      CHECK(worst <= kExact * plan.LP.maxCoeff());
      // The linear blend of the two collapses onto the centroid half way.
      const Eigen::MatrixXd linear = 0.5 * (P + Q);
      CHECK(edge_lengths(linear).maxCoeff() <= kExact * plan.LP.maxCoeff());
    }
  }
  SECTION("a bent arm that straightens") {
    for (double bend : {90.0, 150.0}) {
      INFO("bend " << bend << " degrees over three joints");
      const std::vector<double> bent{0, 0, 0, degrees(bend / 3), degrees(bend / 3), degrees(bend / 3), 0, 0, 0};
      const Eigen::MatrixXd P = strip_outline(bent, 0.2);
      const Eigen::MatrixXd Q = strip_outline(std::vector<double>(bent.size(), 0.0), 0.2);
      const int n = static_cast<int>(P.rows());
      const IntrinsicPlan plan = make_intrinsic_plan(P, Q);
      const Eigen::VectorXd lo = plan.LP.cwiseMin(plan.LQ), hi = plan.LP.cwiseMax(plan.LQ);
      const std::vector<double> ts = samples(17);
      const std::vector<double> frames = intrinsic_frames_reference(plan, ts);
      double worst_out = 0, worst_linear = 0, worst_change = 0;
      for (int f = 0; f < 17; ++f) {
        const double t = ts[static_cast<std::size_t>(f)];
        check_frame_is_closed_walk(plan, t, frame(frames, f, n));
        const Eigen::ArrayXd L = edge_lengths(frame(frames, f, n)).array();
        worst_out = std::max(worst_out, ((lo.array() - L).max(L - hi.array()) / lo.array()).maxCoeff());
        worst_change = std::max(worst_change, (closing_length_changes(plan, t).array() / lo.array()).abs().maxCoeff());
        const Eigen::ArrayXd linear = edge_lengths((1 - t) * P + t * Q).array();
        worst_linear = std::max(worst_linear, ((lo.array() - linear) / lo.array()).maxCoeff());
      }
      INFO("worst relative excursion " << worst_out << ", linear shortening " << worst_linear << ", largest relative S "
                                       << worst_change);
      CHECK(worst_out <= kLengthSlack);
      CHECK(worst_change <= kSmallChange);
      // The test can fail: the linear blend shortens some edge by over a tenth of both ends' lengths.
      CHECK(worst_linear >= 0.1);
    }
  }
}

TEST_CASE("intrinsic: headings cross the branch cut of atan2 continuously and a sharp spike does not flip",
          "[intrinsic]") {
  // A square with a spike pointing left, whose exterior angle at the tip is near +pi; in Q the spike tilts from
  // just below the -x axis to just above it, so the raw atan2 of its edges jumps by nearly 2 pi.
  for (double sharpness : {0.05, 0.001}) {
    INFO("spike half-width " << sharpness);
    const auto spiked = [sharpness](double tip_y) {
      Eigen::MatrixXd V(7, 2);
      V << 1, -1, 1, 1, -1, 1, -1, sharpness, -3, tip_y, -1, -sharpness, -1, -1;
      return V;
    };
    const Eigen::MatrixXd P = spiked(-0.02), Q = spiked(0.3);
    const int tip = 4;
    CHECK(exterior_angle(P, tip) > degrees(170));
    CHECK(exterior_angle(Q, tip) > degrees(160));
    const IntrinsicPlan plan = make_intrinsic_plan(P, Q);
    const Eigen::RowVector2d into_tip_p = P.row(tip) - P.row(tip - 1), into_tip_q = Q.row(tip) - Q.row(tip - 1);
    // Interpolating the raw atan2 headings would turn the edge into the tip by almost a full turn.
    CHECK(std::abs(std::atan2(into_tip_q(1), into_tip_q(0)) - std::atan2(into_tip_p(1), into_tip_p(0))) > kPi);
    CHECK(max_abs(plan.alphaQ - plan.alphaP) < degrees(20));
    const std::vector<double> ts = samples(17);
    const std::vector<double> frames = intrinsic_frames_reference(plan, ts);
    for (int f = 0; f < 17; ++f) {
      const double t = ts[static_cast<std::size_t>(f)];
      const Eigen::MatrixXd V = frame(frames, f, 7);
      INFO("t " << t);
      check_frame_is_closed_walk(plan, t, V);
      CHECK(signed_area(V) > 0);
      CHECK(exterior_angle(V, tip) > degrees(160));
    }
  }
}

TEST_CASE("intrinsic: a singular closure system (parallel headings) takes the least-squares solution", "[intrinsic]") {
  // No plan of two simple polygons has all headings parallel, so the plan is made by hand: a needle of four edges
  // along one line, whose closure needs only the lengths along it.
  for (double heading : {0.0, 0.7, kPi / 2}) {
    INFO("heading " << heading);
    IntrinsicPlan plan;
    plan.n = 4;
    plan.LP = Eigen::Vector4d(1, 2, 3, 1.5);
    plan.LQ = Eigen::Vector4d(1.5, 1, 2, 2);
    plan.alphaP = Eigen::Vector4d(heading, heading, heading + kPi, heading + kPi);
    plan.alphaQ = plan.alphaP;
    plan.w = Eigen::Vector4d(0.25, 1, 1, 0.25);
    plan.anchorP = plan.anchorQ = Eigen::RowVector2d(1, 2);
    for (double t : {0.0, 0.3, 1.0}) {
      INFO("t " << t);
      const Eigen::VectorXd S = closing_length_changes(plan, t);
      REQUIRE(S.allFinite());
      const FrameEdges e = interpolated(plan, t);
      // Along the line: forward minus backward lengths vanish; the weighted least change spreads the gap by w.
      const Eigen::Vector4d sign(1, 1, -1, -1);
      const double gap = sign.dot(e.length);
      CHECK(std::abs(sign.dot(e.length + S)) <= kExact * e.length.sum());
      const Eigen::Vector4d want = -gap / plan.w.sum() * plan.w.cwiseProduct(sign);
      CHECK(max_abs(S - want) <= kExact * e.length.sum());
      const std::vector<double> frames = intrinsic_frames_reference(plan, {t});
      check_frame_is_closed_walk(plan, t, frame(frames, 0, 4));
    }
  }
}

TEST_CASE("intrinsic: the self-intersection sweep agrees with a brute-force pair test", "[intrinsic]") {
  const unsigned seed = test_seed(609);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  // Small integer grids make the degenerate cases common: collinear edges, vertices on edges, repeated vertices.
  std::uniform_int_distribution<int> size(3, 10), coordinate(0, 4);
  int simple = 0, crossing = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const int n = size(rng);
    Eigen::MatrixXd V(n, 2);
    for (int i = 0; i < n; ++i) V.row(i) << coordinate(rng), coordinate(rng);
    bool repeated = false;
    for (int i = 0; i < n; ++i) repeated = repeated || V.row(i) == V.row((i + 1) % n);
    if (repeated) continue;
    const bool want_simple = brute_force_simple(V);
    INFO("trial " << trial << ", polygon\n" << V);
    try {
      make_intrinsic_plan(V, V);
      CHECK(want_simple);
      ++simple;
    } catch (const Error& e) {
      INFO("message: " << e.what());
      CHECK_FALSE(want_simple);
      CHECK(e.code() == Exit::data);
      const std::pair<int, int> named = named_edges(e.what());
      REQUIRE(named.first >= 0);
      CHECK(edges_meet(V, named.first, named.second));
      ++crossing;
    }
  }
  INFO("simple " << simple << ", self-intersecting " << crossing);
  CHECK(simple > 500);
  CHECK(crossing > 500);
  // A large star with vertex k, far from vertex 0, moved out beyond the opposite side: edges k - 1 and k cross it.
  for (int n : {1000, 100003}) {
    INFO("#V " << n);
    Eigen::MatrixXd V = star_polygon(rng, n);
    const int k = 2 * n / 3;
    V.row(k) = -1.6 * V.row(k).normalized();
    try {
      make_intrinsic_plan(V, V);
      FAIL("the crossing was not found");
    } catch (const Error& e) {
      const std::pair<int, int> named = named_edges(e.what());
      INFO("message: " << e.what());
      REQUIRE(named.first >= 0);
      CHECK((named.first == k - 1 || named.first == k || named.second == k - 1 || named.second == k));
      CHECK(edges_meet(V, named.first, named.second));
    }
  }
}

TEST_CASE("intrinsic: invalid polygons are refused with the reason", "[intrinsic]") {
  Eigen::MatrixXd square(4, 2);
  square << 0, 0, 1, 0, 1, 1, 0, 1;
  SECTION("sizes differ") {
    Eigen::MatrixXd five(5, 2);
    five << 0, 0, 1, 0, 1, 1, 0.5, 1.5, 0, 1;
    require_error([&] { make_intrinsic_plan(square, five); }, Exit::data, {"4 vertices", "5"});
  }
  SECTION("not 2-D") {
    require_error([&] { make_intrinsic_plan(Eigen::MatrixXd::Zero(4, 3), Eigen::MatrixXd::Zero(4, 3)); }, Exit::data,
                  {"2-D"});
  }
  SECTION("fewer than 3 vertices") {
    Eigen::MatrixXd two(2, 2);
    two << 0, 0, 1, 0;
    require_error([&] { make_intrinsic_plan(two, two); }, Exit::data, {"at least 3 vertices", "got 2"});
  }
  SECTION("NaN and infinity") {
    Eigen::MatrixXd bad = square;
    bad(2, 1) = std::nan("");
    require_error([&] { make_intrinsic_plan(square, bad); }, Exit::data, {"target", "NaN", "vertex 2"});
    bad(2, 1) = 1;
    bad(3, 0) = -HUGE_VAL;
    require_error([&] { make_intrinsic_plan(bad, square); }, Exit::data, {"source", "infinite", "vertex 3"});
  }
  SECTION("a repeated vertex") {
    Eigen::MatrixXd five(5, 2);
    five << 0, 0, 1, 0, 1, 1, 1, 1, 0, 1;
    require_error([&] { make_intrinsic_plan(five, five); }, Exit::data, {"repeats a vertex", "vertices 2 and 3"});
    five << 0, 0, 1, 0, 1, 1, 0, 1, 0, 0;
    require_error([&] { make_intrinsic_plan(five, five); }, Exit::data, {"vertices 4 and 0", "edge 4"});
  }
  SECTION("a bow-tie") {
    Eigen::MatrixXd bow_tie(4, 2);
    bow_tie << 0, 0, 1, 1, 1, 0, 0, 1;
    require_error([&] { make_intrinsic_plan(square, bow_tie); }, Exit::data,
                  {"target polygon intersects itself", "edge 0 (vertices 0 to 1)", "edge 2 (vertices 2 to 3)"});
  }
  SECTION("a vertex touching another edge, and two vertices at one point") {
    Eigen::MatrixXd touching(5, 2);
    touching << 0, 0, 4, 0, 4, 4, 2, 0, 0, 4;
    require_error([&] { make_intrinsic_plan(touching, touching); }, Exit::data, {"intersects itself", "edge 0"});
    Eigen::MatrixXd pinched(6, 2);
    pinched << 0, 0, 2, 1, 4, 0, 4, 4, 2, 1, 0, 4;
    require_error([&] { make_intrinsic_plan(pinched, pinched); }, Exit::data, {"intersects itself", "touch"});
  }
  SECTION("an edge folding back onto its neighbour") {
    Eigen::MatrixXd folded(4, 2);
    folded << 0, 0, 4, 0, 4, 4, 4, 2;
    require_error([&] { make_intrinsic_plan(folded, folded); }, Exit::data,
                  {"intersects itself", "edge 1", "edge 2", "folds back at vertex 2"});
    Eigen::MatrixXd flat(3, 2);
    flat << 0, 0, 1, 0, 2, 0;
    require_error([&] { make_intrinsic_plan(flat, flat); }, Exit::data, {"overlap"});
  }
  SECTION("opposite orientations") {
    Eigen::MatrixXd mirrored = square;
    mirrored.col(0) *= -1;
    require_error([&] { make_intrinsic_plan(square, mirrored); }, Exit::data,
                  {"opposite orientations", "source is counter-clockwise (signed area 1)",
                   "target clockwise (signed area -1)", "reverse"});
  }
  SECTION("anchor vertex out of range") {
    for (int k : {-1, 4}) {
      IntrinsicOptions options;
      options.anchor = Anchor::vertex;
      options.anchor_vertex = k;
      require_error([&] { make_intrinsic_plan(square, square, options); }, Exit::usage,
                    {"anchor vertex " + std::to_string(k), "0 to 3"});
    }
    // With the centroid anchor the vertex is not used.
    IntrinsicOptions options;
    options.anchor_vertex = 9;
    CHECK(make_intrinsic_plan(square, square, options).n == 4);
  }
  SECTION("a non-finite t") {
    const IntrinsicPlan plan = make_intrinsic_plan(square, square);
    require_error([&] { intrinsic_frames_reference(plan, {0.0, std::nan("")}); }, Exit::data, {"frame 1", "t"});
    require_error([&] { closing_length_changes(plan, HUGE_VAL); }, Exit::data, {"t"});
  }
}

namespace {

// A random open polyline of n vertices: a walk of unit-ish steps whose heading wanders by up to 60 degrees a step,
// so it may cross itself.
Eigen::MatrixXd wandering_polyline(std::mt19937& rng, int n, Eigen::RowVector2d start) {
  std::uniform_real_distribution<double> turn(-degrees(60), degrees(60)), step(0.5, 1.5);
  Eigen::MatrixXd V(n, 2);
  V.row(0) = start;
  double heading = turn(rng);
  for (int i = 1; i < n; ++i) {
    V.row(i) = V.row(i - 1) + step(rng) * Eigen::RowVector2d(std::cos(heading), std::sin(heading));
    heading += turn(rng);
  }
  return V;
}

}  // namespace

TEST_CASE("intrinsic open: every edge keeps its interpolated length and heading, and the ends are P and Q",
          "[intrinsic]") {
  const unsigned seed = test_seed(611);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (int n : {2, 3, 7, 93, 1000})
    for (const Anchor anchor : {Anchor::centroid, Anchor::vertex}) {
      INFO("#V " << n << ", anchor " << (anchor == Anchor::vertex ? "vertex" : "centroid"));
      const Eigen::MatrixXd P = wandering_polyline(rng, n, Eigen::RowVector2d(1, 2));
      const Eigen::MatrixXd Q = wandering_polyline(rng, n, Eigen::RowVector2d(-3, 0));
      IntrinsicOptions options;
      options.open = true;
      options.anchor = anchor;
      options.anchor_vertex = n / 2;
      const IntrinsicPlan plan = make_intrinsic_plan(P, Q, options);
      REQUIRE(plan.open);
      REQUIRE(plan.n_edges() == n - 1);
      CHECK(closing_length_changes(plan, 0.4).cwiseAbs().maxCoeff() == 0);
      const std::vector<double> ts = samples(17);
      const std::vector<double> frames = intrinsic_frames_reference(plan, ts);
      double worst_edge = 0, worst_anchor = 0;
      for (int f = 0; f < 17; ++f) {
        const double t = ts[static_cast<std::size_t>(f)];
        const Eigen::MatrixXd V = frame(frames, f, n);
        for (int i = 0; i + 1 < n; ++i) {
          const double L = (1 - t) * plan.LP(i) + t * plan.LQ(i);
          const double alpha = (1 - t) * plan.alphaP(i) + t * plan.alphaQ(i);
          const Eigen::RowVector2d want = L * Eigen::RowVector2d(std::cos(alpha), std::sin(alpha));
          worst_edge = std::max(worst_edge, (V.row(i + 1) - V.row(i) - want).cwiseAbs().maxCoeff());
        }
        const Eigen::RowVector2d at = anchor == Anchor::vertex ? Eigen::RowVector2d(V.row(n / 2))
                                                               : Eigen::RowVector2d(V.colwise().mean());
        const Eigen::RowVector2d path = anchor == Anchor::vertex ? Eigen::RowVector2d((1 - t) * P.row(n / 2) + t * Q.row(n / 2))
                                                                 : Eigen::RowVector2d((1 - t) * P.colwise().mean() + t * Q.colwise().mean());
        worst_anchor = std::max(worst_anchor, (at - path).cwiseAbs().maxCoeff());
      }
      CHECK(worst_edge <= kExact * std::max(1.0, plan.LP.maxCoeff()));
      CHECK(worst_anchor <= kExact * std::max(size_of(P), size_of(Q)));
      CHECK(max_abs(frame(frames, 0, n) - P) <= kExact * size_of(P));
      CHECK(max_abs(frame(frames, 16, n) - Q) <= kExact * size_of(Q));
    }
}

TEST_CASE("intrinsic open: a straight line curls into a self-crossing spiral, rigidly where its ends are congruent",
          "[intrinsic]") {
  // A line of 61 vertices curls by 3 full turns in all: the target crosses itself, which an open polyline may.
  const int n = 61;
  Eigen::MatrixXd P(n, 2), Q(n, 2);
  double heading = 0;
  Q.row(0) << 0, 0;
  for (int i = 0; i < n; ++i) P.row(i) << 0.1 * i, 0;
  for (int i = 1; i < n; ++i) {
    Q.row(i) = Q.row(i - 1) + 0.1 * Eigen::RowVector2d(std::cos(heading), std::sin(heading));
    heading += 6 * kPi / (n - 2) * (1.0 + 0.5 * i / n);
  }
  IntrinsicOptions options;
  options.open = true;
  options.anchor = Anchor::vertex;
  const IntrinsicPlan plan = make_intrinsic_plan(P, Q, options);
  // Headings unwrap past 2 pi: the last edge has turned by more than 3 turns.
  CHECK(plan.alphaQ(n - 2) - plan.alphaP(n - 2) > 6 * kPi);
  const std::vector<double> frames = intrinsic_frames_reference(plan, samples(9));
  for (int f = 0; f < 9; ++f) {
    const Eigen::MatrixXd V = frame(frames, f, n);
    CHECK(max_abs(edge_lengths(V).head(n - 1) - plan.LP) <= kExact);  // every edge keeps its length 0.1
  }
  // A rigid motion of an open polyline turns it rigidly.
  const Eigen::MatrixXd moved = rigidly_moved(Q, degrees(120), Eigen::RowVector2d(2, -1));
  const IntrinsicPlan rigid = make_intrinsic_plan(Q, moved, options);
  const std::vector<double> turned = intrinsic_frames_reference(rigid, samples(5));
  for (int f = 0; f < 5; ++f) {
    const double t = samples(5)[static_cast<std::size_t>(f)];
    const Eigen::MatrixXd V = frame(turned, f, n);
    const Eigen::MatrixXd want =
        rigidly_moved(Q.rowwise() - Q.row(0), t * degrees(120), (1 - t) * Q.row(0) + t * moved.row(0));
    CHECK(max_abs(V - want) <= kExact * size_of(moved));
  }
}

TEST_CASE("intrinsic open: invalid polylines are refused with the reason", "[intrinsic]") {
  IntrinsicOptions options;
  options.open = true;
  Eigen::MatrixXd one(1, 2);
  one << 0, 0;
  require_error([&] { make_intrinsic_plan(one, one, options); }, Exit::data, {"at least 2 vertices"});
  Eigen::MatrixXd P(4, 2), Q(4, 2);
  P << 0, 0, 1, 0, 2, 0, 3, 0;
  Q << 0, 0, 1, 1, 1, 1, 2, 2;
  require_error([&] { make_intrinsic_plan(P, Q, options); }, Exit::data,
                {"target polyline repeats a vertex", "vertices 1 and 2", "edge 1"});
  // A closed polygon of two vertices stays refused; the same pair is a valid open polyline.
  Eigen::MatrixXd two(2, 2);
  two << 0, 0, 1, 0;
  require_error([&] { make_intrinsic_plan(two, two); }, Exit::data, {"at least 3 vertices"});
  CHECK(make_intrinsic_plan(two, two, options).n_edges() == 1);
}

TEST_CASE("intrinsic: a large pair names the polygon that intersects itself and the source first", "[intrinsic]") {
  // Past 10 000 vertices the source and the target are checked side by side on two threads: the error must still
  // name the polygon at fault, and the source where both are.
  const unsigned seed = test_seed(610);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const int n = 100003, k = 2 * n / 3;
  const Eigen::MatrixXd good = star_polygon(rng, n);
  Eigen::MatrixXd bad = star_polygon(rng, n);
  bad.row(k) = -1.6 * bad.row(k).normalized();
  for (const bool source_bad : {false, true})
    for (const bool target_bad : {false, true}) {
      INFO("source " << (source_bad ? "crosses" : "simple") << ", target " << (target_bad ? "crosses" : "simple"));
      if (!source_bad && !target_bad) {
        CHECK(make_intrinsic_plan(good, good).n == n);
        continue;
      }
      try {
        make_intrinsic_plan(source_bad ? bad : good, target_bad ? bad : good);
        FAIL("the crossing was not found");
      } catch (const Error& e) {
        INFO("message: " << e.what());
        CHECK(e.code() == Exit::data);
        const std::string expected =
            std::string("the ") + (source_bad ? "source" : "target") + " polygon intersects itself";
        CHECK(std::string(e.what()).find(expected) != std::string::npos);
      }
    }
}
