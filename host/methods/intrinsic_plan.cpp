// Intrinsic interpolation (chapter 4.2): the plan (edge lengths, unwrapped headings, closure weights, the checks
// that make them meaningful), the closing length changes of eq. 4.15 and the frame reference.
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <exception>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "morphcl/frames.hpp"
#include "morphcl/error.hpp"
#include "morphcl/methods/intrinsic.hpp"
#include "morphcl/parallel_rows.hpp"

namespace morphcl {
namespace {

constexpr double kTwoPi = 2 * kPi;
// 2 pi as a double and the rest: 2 pi - kTwoPi, so whole turns can be added without rounding 2 pi first.
constexpr double kTwoPiRest = 2.4492935982947064e-16;
// The floor of |LP_i - LQ_i| in the weights, relative to the largest difference and to the mean edge length.
constexpr double kWeightFloor = 1e-4;
// Below det <= kSingular * trace^2 the 2 by 2 closure system is singular: the headings are (nearly) parallel.
constexpr double kSingular = 1e-14;
// Shewchuk's bound on the rounding error of the two-product orientation determinant, in units of its terms.
constexpr double kOrientBound = (3.0 + 16.0 * 0x1p-53) * 0x1p-53;

struct Point {
  double x, y;
};

bool operator==(const Point& a, const Point& b) { return a.x == b.x && a.y == b.y; }

bool lex_less(const Point& a, const Point& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); }

// Neumaier's compensated sum: long sums of edge vectors would otherwise drift by n * eps.
class CompensatedSum {
 public:
  void add(double x) {
    const double t = sum_ + x;
    compensation_ += std::abs(sum_) >= std::abs(x) ? (sum_ - t) + x : (x - t) + sum_;
    sum_ = t;
  }
  double value() const { return sum_ + compensation_; }

 private:
  double sum_ = 0, compensation_ = 0;
};

// Knuth's two-sum and the fused two-product: s + e and p + e are exactly a + b and a * b.
void two_sum(double a, double b, double& s, double& e) {
  s = a + b;
  const double b_virtual = s - a;
  e = (a - (s - b_virtual)) + (b - b_virtual);
}

void two_product(double a, double b, double& p, double& e) {
  p = a * b;
  e = std::fma(a, b, -p);
}

// The exact sign of a sum of 16 doubles: Shewchuk's grow-expansion keeps the running sum as nonoverlapping parts
// of increasing magnitude, so the last nonzero part carries the sign.
int exact_sign(const double (&terms)[16]) {
  double parts[17];
  int n_parts = 0;
  for (double term : terms) {
    double q = term;
    int kept = 0;
    for (int j = 0; j < n_parts; ++j) {
      double s, e;
      two_sum(q, parts[j], s, e);
      if (e != 0) parts[kept++] = e;
      q = s;
    }
    if (q != 0) parts[kept++] = q;
    n_parts = kept;
  }
  return n_parts == 0 ? 0 : (parts[n_parts - 1] > 0 ? 1 : -1);
}

// The sign of (b - a) x (c - a), exact: > 0 when c lies left of the line from a to b. The double estimate decides
// unless it lies within its rounding bound, where the determinant is expanded without rounding.
int orient(const Point& a, const Point& b, const Point& c) {
  const double left = (b.x - a.x) * (c.y - a.y), right = (b.y - a.y) * (c.x - a.x);
  const double det = left - right;
  const double bound = kOrientBound * (std::abs(left) + std::abs(right));
  if (det > bound) return 1;
  if (-det > bound) return -1;
  double bx, bx_e, by, by_e, cx, cx_e, cy, cy_e;
  two_sum(b.x, -a.x, bx, bx_e);
  two_sum(b.y, -a.y, by, by_e);
  two_sum(c.x, -a.x, cx, cx_e);
  two_sum(c.y, -a.y, cy, cy_e);
  double terms[16];
  const double lhs[4][2] = {{bx, cy}, {bx, cy_e}, {bx_e, cy}, {bx_e, cy_e}};
  const double rhs[4][2] = {{-by, cx}, {-by, cx_e}, {-by_e, cx}, {-by_e, cx_e}};
  for (int k = 0; k < 4; ++k) {
    two_product(lhs[k][0], lhs[k][1], terms[4 * k], terms[4 * k + 1]);
    two_product(rhs[k][0], rhs[k][1], terms[4 * k + 2], terms[4 * k + 3]);
  }
  return exact_sign(terms);
}

// For c on the line through a and b: whether it lies on the closed segment (exact, coordinates only).
bool in_box(const Point& a, const Point& b, const Point& c) {
  return std::min(a.x, b.x) <= c.x && c.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= c.y &&
         c.y <= std::max(a.y, b.y);
}

// Whether the closed segments p1 p2 and q1 q2 share a point: a proper crossing, or an end on the other segment.
bool segments_meet(const Point& p1, const Point& p2, const Point& q1, const Point& q2) {
  const int o1 = orient(p1, p2, q1), o2 = orient(p1, p2, q2), o3 = orient(q1, q2, p1), o4 = orient(q1, q2, p2);
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;
  return (o1 == 0 && in_box(p1, p2, q1)) || (o2 == 0 && in_box(p1, p2, q2)) || (o3 == 0 && in_box(q1, q2, p1)) ||
         (o4 == 0 && in_box(q1, q2, p2));
}

std::string edge_text(int edge, int n) {
  return "edge " + std::to_string(edge) + " (vertices " + std::to_string(edge) + " to " +
         std::to_string((edge + 1) % n) + ")";
}

// Shamos and Hoey's sweep: edges enter a balanced tree ordered bottom to top at the sweep position, and only
// neighbours in that order are tested. The leftmost meeting of two non-adjacent edges makes them neighbours before
// the sweep passes it, so the sweep finds a meeting whenever one exists, in O(n log n) whatever the shape.
class CrossingSweep {
 public:
  explicit CrossingSweep(const std::vector<Point>& v) : v_(v), n_(static_cast<int>(v.size())), left_(n_), right_(n_) {
    for (int e = 0; e < n_; ++e) {
      const int a = e, b = (e + 1) % n_;
      const bool a_first = lex_less(v_[a], v_[b]);
      left_[e] = a_first ? a : b;
      right_[e] = a_first ? b : a;
    }
  }

  /// A pair of non-adjacent edges that cross or touch, or (-1, -1).
  std::pair<int, int> find() const {
    struct Event {
      double x, y;
      int edge;
      bool insert;
    };
    std::vector<Event> events;
    events.reserve(2 * static_cast<std::size_t>(n_));
    for (int e = 0; e < n_; ++e) {
      events.push_back({v_[left_[e]].x, v_[left_[e]].y, e, true});
      events.push_back({v_[right_[e]].x, v_[right_[e]].y, e, false});
    }
    // At one point, insertions come first: an edge that ends where another begins is still there to be met.
    std::sort(events.begin(), events.end(), [](const Event& a, const Event& b) {
      if (a.x != b.x) return a.x < b.x;
      if (a.y != b.y) return a.y < b.y;
      if (a.insert != b.insert) return a.insert;
      return a.edge < b.edge;
    });
    const Order order{this};
    std::set<int, Order> status(order);
    std::vector<std::set<int, Order>::iterator> where(static_cast<std::size_t>(n_), status.end());
    for (const Event& event : events) {
      if (event.insert) {
        const auto it = status.insert(event.edge).first;
        where[event.edge] = it;
        if (it != status.begin() && meet(*std::prev(it), *it)) return {*std::prev(it), *it};
        if (std::next(it) != status.end() && meet(*it, *std::next(it))) return {*it, *std::next(it)};
      } else {
        const auto it = where[event.edge];
        if (it != status.begin() && std::next(it) != status.end() && meet(*std::prev(it), *std::next(it)))
          return {*std::prev(it), *std::next(it)};
        status.erase(it);
      }
    }
    return {-1, -1};
  }

 private:
  // Bottom to top at the sweep position, by orientation tests only: the later-starting edge's left end (then its
  // right end) against the other edge's line. Only a new edge is ever compared, so this is consistent until the
  // first meeting, which the sweep reports before passing it.
  struct Order {
    const CrossingSweep* sweep;
    bool operator()(int a, int b) const {
      if (a == b) return false;
      const int side = sweep->side(a, b);
      return side != 0 ? side < 0 : a < b;
    }
  };

  // > 0 when edge a lies above edge b, < 0 below, 0 when they are collinear.
  int side(int a, int b) const {
    if (lex_less(v_[left_[a]], v_[left_[b]])) return -side(b, a);
    const Point &bl = v_[left_[b]], &br = v_[right_[b]];
    const int s = orient(bl, br, v_[left_[a]]);
    return s != 0 ? s : orient(bl, br, v_[right_[a]]);
  }

  bool adjacent(int a, int b) const { return (a + 1) % n_ == b || (b + 1) % n_ == a; }

  bool meet(int a, int b) const {
    return !adjacent(a, b) && segments_meet(v_[left_[a]], v_[right_[a]], v_[left_[b]], v_[right_[b]]);
  }

  const std::vector<Point>& v_;
  int n_;
  std::vector<int> left_, right_;
};

std::vector<Point> points_of(const Eigen::MatrixXd& V) {
  std::vector<Point> points(static_cast<std::size_t>(V.rows()));
  for (Eigen::Index i = 0; i < V.rows(); ++i) points[i] = {V(i, 0), V(i, 1)};
  return points;
}

// A repeated vertex, an edge folding back onto its neighbour, or two other edges that meet: each makes the
// headings meaningless or the polygon not simple.
void check_simple(const std::vector<Point>& v, const std::string& which) {
  const int n = static_cast<int>(v.size());
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    if (v[i] == v[j])
      throw Error(Exit::data, "the " + which + " polygon repeats a vertex: vertices " + std::to_string(i) + " and " +
                                  std::to_string(j) + " coincide (edge " + std::to_string(i) +
                                  " has zero length); remove one of them, and its counterpart in the other polygon");
  }
  for (int i = 0; i < n; ++i) {
    const Point &prev = v[(i + n - 1) % n], &at = v[i], &next = v[(i + 1) % n];
    if (orient(prev, at, next) == 0 && (in_box(at, prev, next) || in_box(at, next, prev)))
      throw Error(Exit::data, "the " + which + " polygon intersects itself: " + edge_text((i + n - 1) % n, n) +
                                  " and " + edge_text(i, n) + " overlap (the outline folds back at vertex " +
                                  std::to_string(i) + ")");
  }
  if (n < 4) return;
  const std::pair<int, int> pair = CrossingSweep(v).find();
  if (pair.first >= 0) {
    const int a = std::min(pair.first, pair.second), b = std::max(pair.first, pair.second);
    throw Error(Exit::data, "the " + which + " polygon intersects itself: " + edge_text(a, n) + " and " +
                                edge_text(b, n) + " cross or touch");
  }
}

// check_simple of the source and of the target, side by side on two threads for large polygons (the sweeps are
// most of the plan: 0.19 s of CPU at 100 000 vertices); the source's error first where both fail, as in turn.
constexpr int kThreadedCheck = 10000;
void check_both_simple(const std::vector<Point>& p, const std::vector<Point>& q) {
  if (static_cast<int>(p.size()) < kThreadedCheck || host_threads() < 2) {
    check_simple(p, "source");
    check_simple(q, "target");
    return;
  }
  std::exception_ptr target_failed;
  std::thread target([&] {
    try {
      check_simple(q, "target");
    } catch (...) {
      target_failed = std::current_exception();
    }
  });
  std::exception_ptr source_failed;
  try {
    check_simple(p, "source");
  } catch (...) {
    source_failed = std::current_exception();
  }
  target.join();
  if (source_failed) std::rethrow_exception(source_failed);
  if (target_failed) std::rethrow_exception(target_failed);
}

// +1 counter-clockwise, -1 clockwise: the turn at the leftmost (then lowest) vertex, a corner of the convex hull,
// which for a simple polygon has the sign of its area and is never straight.
int orientation_of(const std::vector<Point>& v) {
  const int n = static_cast<int>(v.size());
  int low = 0;
  for (int i = 1; i < n; ++i)
    if (lex_less(v[i], v[low])) low = i;
  return orient(v[(low + n - 1) % n], v[low], v[(low + 1) % n]);
}

std::string signed_area_text(const std::vector<Point>& v) {
  CompensatedSum twice;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Point &a = v[i], &b = v[(i + 1) % v.size()];
    twice.add((a.x - v[0].x) * (b.y - v[0].y) - (b.x - v[0].x) * (a.y - v[0].y));
  }
  std::ostringstream text;
  text << twice.value() / 2;
  return text.str();
}

// raw + 2 pi k, rounded once. Adding k * kTwoPi would shift every heading with the same k by 2.4e-16 k, and a
// shift shared by many parallel edges (all the outward edges of a jagged outline, say) adds up along the walk.
double add_turns(double raw, double k) {
  double p, p_e, s, s_e;
  two_product(k, kTwoPi, p, p_e);
  two_sum(raw, p, s, s_e);
  return s + (s_e + (p_e + k * kTwoPiRest));
}

// `raw` plus the multiple of 2 pi that brings it within pi of `near`, in (-pi, pi] (a tie turns counter-clockwise).
double unwrap_near(double raw, double near) { return add_turns(raw, std::floor((near - raw) / kTwoPi + 0.5)); }

// Edge lengths and headings. Each heading is its edge's own atan2 plus the multiple of 2 pi that the accumulated
// exterior angles call for, so the headings are unwrapped without summing n rounding errors.
void lengths_and_headings(const std::vector<Point>& v, bool open, double heading0_near, Eigen::VectorXd& L,
                          Eigen::VectorXd& alpha) {
  const int n = static_cast<int>(v.size()) - (open ? 1 : 0);
  L.resize(n);
  alpha.resize(n);
  double px = 0, py = 0;
  for (int i = 0; i < n; ++i) {
    const std::size_t next = (static_cast<std::size_t>(i) + 1) % v.size();
    const double ex = v[next].x - v[i].x, ey = v[next].y - v[i].y;
    L(i) = std::hypot(ex, ey);
    const double raw = std::atan2(ey, ex);
    if (i == 0) {
      alpha(0) = unwrap_near(raw, heading0_near);
    } else {
      const double exterior = std::atan2(px * ey - py * ex, px * ex + py * ey);
      alpha(i) = unwrap_near(raw, alpha(i - 1) + exterior);
    }
    px = ex;
    py = ey;
  }
}

void check_input(const Eigen::MatrixXd& P, const Eigen::MatrixXd& Q, const IntrinsicOptions& options) {
  if (P.cols() != 2 || Q.cols() != 2)
    throw Error(Exit::data, "an intrinsic morph needs 2-D polygons (#V by 2), got the source " +
                                std::to_string(P.rows()) + " by " + std::to_string(P.cols()) + " and the target " +
                                std::to_string(Q.rows()) + " by " + std::to_string(Q.cols()));
  if (P.rows() != Q.rows())
    throw Error(Exit::data, "the polygons do not correspond: the source has " + std::to_string(P.rows()) +
                                " vertices, the target " + std::to_string(Q.rows()));
  if (options.open && P.rows() < 2)
    throw Error(Exit::data, "an open polyline needs at least 2 vertices, got " + std::to_string(P.rows()));
  if (!options.open && P.rows() < 3)
    throw Error(Exit::data, "a polygon needs at least 3 vertices, got " + std::to_string(P.rows()));
  for (int k = 0; k < 2; ++k) {
    const Eigen::MatrixXd& V = k == 0 ? P : Q;
    for (Eigen::Index i = 0; i < V.rows(); ++i)
      if (!V.row(i).allFinite())
        throw Error(Exit::data, std::string("the ") + (k == 0 ? "source" : "target") +
                                    " polygon has a NaN or infinite coordinate at vertex " + std::to_string(i));
  }
  if (options.anchor == Anchor::vertex && (options.anchor_vertex < 0 || options.anchor_vertex >= P.rows()))
    throw Error(Exit::usage, "the anchor vertex " + std::to_string(options.anchor_vertex) +
                                 " is out of range: the polygons have " + std::to_string(P.rows()) +
                                 " vertices (0 to " + std::to_string(P.rows() - 1) + ")");
}

void check_plan(const IntrinsicPlan& plan) {
  const Eigen::Index n = plan.n_edges();
  if (plan.n < (plan.open ? 2 : 3) || plan.LP.size() != n || plan.LQ.size() != n || plan.alphaP.size() != n ||
      plan.alphaQ.size() != n || plan.w.size() != n)
    throw Error(Exit::software, "intrinsic: the plan's arrays do not all hold one value per edge");
  if (plan.anchor == Anchor::vertex && (plan.anchor_vertex < 0 || plan.anchor_vertex >= plan.n))
    throw Error(Exit::software, "intrinsic: the plan's anchor vertex is out of range");
}

// (lambda1, lambda2) from M lambda = rhs. A singular M (all headings parallel) takes the pseudo-inverse: only the
// directions with eigenvalues above kSingular * trace are solved, which closes the polygon in least squares.
Eigen::Vector2d solve_closure(const Eigen::Matrix2d& M, const Eigen::Vector2d& rhs) {
  const double trace = M.trace(), det = M.determinant();
  if (det > kSingular * trace * trace)
    return Eigen::Vector2d(M(1, 1) * rhs(0) - M(0, 1) * rhs(1), M(0, 0) * rhs(1) - M(1, 0) * rhs(0)) / det;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(M);
  Eigen::Vector2d lambda = Eigen::Vector2d::Zero();
  for (int k = 0; k < 2; ++k) {
    const double mu = eigen.eigenvalues()(k);
    if (mu > kSingular * trace) lambda += eigen.eigenvectors().col(k) * (eigen.eigenvectors().col(k).dot(rhs) / mu);
  }
  return lambda;
}

/// One frame's edges: interpolated lengths L(t), cos and sin of the headings alpha(t), and the changes S.
struct FrameEdges {
  Eigen::VectorXd length, cos, sin, change;
};

FrameEdges frame_edges(const IntrinsicPlan& plan, double t) {
  const int n = plan.n_edges();
  FrameEdges f;
  f.length.resize(n);
  f.cos.resize(n);
  f.sin.resize(n);
  f.change.resize(n);
  CompensatedSum wcc, wsc, wss, lc, ls;
  for (int i = 0; i < n; ++i) {
    const double L = (1 - t) * plan.LP(i) + t * plan.LQ(i);
    const double alpha = (1 - t) * plan.alphaP(i) + t * plan.alphaQ(i);
    const double c = std::cos(alpha), s = std::sin(alpha), w = plan.w(i);
    f.length(i) = L;
    f.cos(i) = c;
    f.sin(i) = s;
    wcc.add(w * c * c);
    wsc.add(w * s * c);
    wss.add(w * s * s);
    lc.add(L * c);
    ls.add(L * s);
  }
  Eigen::Matrix2d M;
  M << wcc.value(), wsc.value(), wsc.value(), wss.value();
  const Eigen::Vector2d lambda = solve_closure(M, Eigen::Vector2d(2 * lc.value(), 2 * ls.value()));
  for (int i = 0; i < n; ++i) f.change(i) = -0.5 * plan.w(i) * (lambda(0) * f.cos(i) + lambda(1) * f.sin(i));
  if (plan.open) f.change.setZero();
  return f;
}

void set_anchor(IntrinsicPlan& plan, const Eigen::MatrixXd& P, const Eigen::MatrixXd& Q, const IntrinsicOptions& options) {
  plan.anchor = options.anchor;
  plan.anchor_vertex = options.anchor_vertex;
  if (options.anchor == Anchor::vertex) {
    plan.anchorP = P.row(options.anchor_vertex);
    plan.anchorQ = Q.row(options.anchor_vertex);
  } else {
    plan.anchorP = P.colwise().mean();
    plan.anchorQ = Q.colwise().mean();
  }
}

// An open polyline: its edges' lengths and headings, no closure weights. Crossings are allowed (the headings stay
// defined); a zero-length edge is not (it has no heading).
IntrinsicPlan make_open_plan(const std::vector<Point>& p, const std::vector<Point>& q, const Eigen::MatrixXd& P,
                             const Eigen::MatrixXd& Q, const IntrinsicOptions& options) {
  for (int k = 0; k < 2; ++k) {
    const std::vector<Point>& v = k == 0 ? p : q;
    for (std::size_t i = 0; i + 1 < v.size(); ++i)
      if (v[i] == v[i + 1])
        throw Error(Exit::data, std::string("the ") + (k == 0 ? "source" : "target") +
                                    " polyline repeats a vertex: vertices " + std::to_string(i) + " and " +
                                    std::to_string(i + 1) + " coincide (edge " + std::to_string(i) +
                                    " has zero length and no heading); remove one of them, and its counterpart in the "
                                    "other polyline");
  }
  IntrinsicPlan plan;
  plan.n = static_cast<int>(P.rows());
  plan.open = true;
  const double heading0 = std::atan2(p[1].y - p[0].y, p[1].x - p[0].x);
  lengths_and_headings(p, true, heading0, plan.LP, plan.alphaP);
  lengths_and_headings(q, true, plan.alphaP(0), plan.LQ, plan.alphaQ);
  plan.w = Eigen::VectorXd::Zero(plan.n_edges());
  set_anchor(plan, P, Q, options);
  return plan;
}

}  // namespace

IntrinsicPlan make_intrinsic_plan(const Eigen::MatrixXd& P, const Eigen::MatrixXd& Q, const IntrinsicOptions& options) {
  check_input(P, Q, options);
  const std::vector<Point> p = points_of(P), q = points_of(Q);
  if (options.open) return make_open_plan(p, q, P, Q, options);
  check_both_simple(p, q);
  const int orientation_p = orientation_of(p), orientation_q = orientation_of(q);
  if (orientation_p != orientation_q) {
    const auto name = [](int o) { return o > 0 ? std::string("counter-clockwise") : std::string("clockwise"); };
    throw Error(Exit::data, "the polygons have opposite orientations: the source is " + name(orientation_p) +
                                " (signed area " + signed_area_text(p) + "), the target " + name(orientation_q) +
                                " (signed area " + signed_area_text(q) +
                                "); they are mirror images whose correspondence would turn the shape inside out: "
                                "reverse the vertex order of one of them, and its correspondence");
  }

  IntrinsicPlan plan;
  plan.n = static_cast<int>(P.rows());
  const double heading0 = std::atan2(p[1].y - p[0].y, p[1].x - p[0].x);
  lengths_and_headings(p, false, heading0, plan.LP, plan.alphaP);
  lengths_and_headings(q, false, plan.alphaP(0), plan.LQ, plan.alphaQ);

  const Eigen::ArrayXd difference = (plan.LP - plan.LQ).array().abs();
  const double mean_length = (plan.LP.sum() + plan.LQ.sum()) / (2.0 * plan.n);
  const double length_floor = std::max(kWeightFloor * difference.maxCoeff(), kWeightFloor * mean_length);
  plan.w = difference.max(length_floor).square().matrix();
  set_anchor(plan, P, Q, options);
  return plan;
}

Eigen::VectorXd closing_length_changes(const IntrinsicPlan& plan, double t) {
  check_plan(plan);
  if (!std::isfinite(t)) throw Error(Exit::data, "intrinsic: t is not finite");
  return frame_edges(plan, t).change;
}

std::vector<double> intrinsic_frames_reference(const IntrinsicPlan& plan, const std::vector<double>& ts) {
  check_plan(plan);
  const int n = plan.n, n_edges = plan.n_edges();
  const std::size_t values = 2 * static_cast<std::size_t>(n);
  std::vector<double> frames(ts.size() * values);
  for (std::size_t f = 0; f < ts.size(); ++f) {
    const double t = ts[f];
    if (!std::isfinite(t)) throw Error(Exit::data, "frame " + std::to_string(f) + " has a non-finite t");
    const FrameEdges edges = frame_edges(plan, t);
    double* frame = frames.data() + f * values;
    // Compensated prefix sums keep vertex n - 1 as close to the exact walk as vertex 1.
    CompensatedSum x, y, cx, cy;
    for (int i = 0; i < n; ++i) {
      frame[2 * i] = x.value();
      frame[2 * i + 1] = y.value();
      cx.add(frame[2 * i]);
      cy.add(frame[2 * i + 1]);
      if (i >= n_edges) break;
      const double length = edges.length(i) + edges.change(i);
      x.add(length * edges.cos(i));
      y.add(length * edges.sin(i));
    }
    const Eigen::RowVector2d target = (1 - t) * plan.anchorP + t * plan.anchorQ;
    const Eigen::RowVector2d at = plan.anchor == Anchor::vertex ? Eigen::RowVector2d(frame[2 * plan.anchor_vertex],
                                                                                     frame[2 * plan.anchor_vertex + 1])
                                                                : Eigen::RowVector2d(cx.value() / n, cy.value() / n);
    const Eigen::RowVector2d shift = target - at;
    for (int i = 0; i < n; ++i) {
      frame[2 * i] += shift(0);
      frame[2 * i + 1] += shift(1);
    }
  }
  return frames;
}

}  // namespace morphcl
