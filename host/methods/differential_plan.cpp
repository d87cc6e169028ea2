// Differential coordinates (chapter 4.3): Laplacians, connected components, transition states, the plan (anchors,
// the reduced system) and the Eigen reference of the frames.
#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "morphcl/frames.hpp"
#include "morphcl/methods/differential.hpp"
#include "morphcl/error.hpp"

namespace morphcl {
namespace {

using Sparse = Eigen::SparseMatrix<double>;
using Triplet = Eigen::Triplet<double>;

// A cotangent is formed with |u x v| at least this fraction of |u| |v|, and clamped to +-kCotMax.
constexpr double kSinFloor = 1e-12;
constexpr double kCotMax = 1e3;
// Edge weights are floored at this fraction of the mean |weight|, keeping every edge and D - W SPD when anchored.
constexpr double kWeightFloor = 1e-6;

// F: #F by 3 triangles or #T by 4 tetrahedra.
void check_faces(const Eigen::MatrixXi& F, int n_vertices) {
  if (F.size() > 0 && F.cols() != 3 && F.cols() != 4)
    throw Error(Exit::data, "faces must be #F by 3 triangles (or #T by 4 tetrahedra), not " +
                                std::to_string(F.rows()) + " by " + std::to_string(F.cols()));
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (Eigen::Index c = 0; c < F.cols(); ++c)
      if (F(f, c) < 0 || F(f, c) >= n_vertices)
        throw Error(Exit::data, "face " + std::to_string(f) + " names vertex " + std::to_string(F(f, c)) +
                                    ", outside [0, " + std::to_string(n_vertices) + ")");
}

// The 0/1 adjacency of the vertex pairs that `each_pair(add)` gives as add(i, j): each undirected pair once,
// however often and whichever way round it comes; self-loops (i == j) are left out.
template <class Pairs>
Sparse pair_adjacency(int n_vertices, std::size_t expected_pairs, Pairs&& each_pair) {
  std::vector<Triplet> triplets;
  triplets.reserve(2 * expected_pairs);
  each_pair([&](int i, int j) {
    if (i == j) return;
    triplets.emplace_back(i, j, 1.0);
    triplets.emplace_back(j, i, 1.0);
  });
  Sparse A(n_vertices, n_vertices);
  A.setFromTriplets(triplets.begin(), triplets.end(), [](double, double) { return 1.0; });
  return A;
}

// Every undirected edge of the faces (three per triangle) or tetrahedra (six): every pair of an element's corners.
Sparse face_adjacency(const Eigen::MatrixXi& F, int n_vertices) {
  check_faces(F, n_vertices);
  const int corners = static_cast<int>(F.cols());
  return pair_adjacency(n_vertices, static_cast<std::size_t>(F.rows()) * 6, [&](const auto& add) {
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (int c = 0; c < corners; ++c)
        for (int d = c + 1; d < corners; ++d) add(F(f, c), F(f, d));
  });
}

// The graph of a skeleton's segments (#E by 2).
Sparse segment_adjacency(const Eigen::MatrixXi& E, int n_vertices) {
  if (E.cols() != 2)
    throw Error(Exit::data, "segments must be #E by 2, not " + std::to_string(E.rows()) + " by " + std::to_string(E.cols()));
  for (Eigen::Index e = 0; e < E.rows(); ++e)
    if (E.row(e).minCoeff() < 0 || E.row(e).maxCoeff() >= n_vertices)
      throw Error(Exit::data, "segment " + std::to_string(e) + " has a vertex outside [0, " + std::to_string(n_vertices) + ")");
  return pair_adjacency(n_vertices, static_cast<std::size_t>(E.rows()), [&](const auto& add) {
    for (Eigen::Index e = 0; e < E.rows(); ++e) add(E(e, 0), E(e, 1));
  });
}

// A closed polygon's cycle (i, i + 1 mod #V).
Sparse cycle_adjacency(int n_vertices) {
  return pair_adjacency(n_vertices, static_cast<std::size_t>(n_vertices), [&](const auto& add) {
    for (int i = 0; i < n_vertices; ++i) add(i, (i + 1) % n_vertices);
  });
}

double guarded_cot(const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
  const double scale = u.norm() * v.norm();
  const double sine = std::max(u.cross(v).norm(), kSinFloor * scale);
  if (sine == 0) return 0;  // a zero-length edge: the angle does not exist
  return std::clamp(u.dot(v) / sine, -kCotMax, kCotMax);
}

Sparse cotangent_adjacency(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  const int n = static_cast<int>(V.rows());
  check_faces(F, n);
  if (V.cols() != 3)
    throw Error(Exit::usage, "the cotangent Laplacian needs 3-D vertices, not " + std::to_string(V.cols()) + "-D");
  std::vector<Triplet> triplets;
  triplets.reserve(static_cast<std::size_t>(F.rows()) * 12);
  if (F.cols() == 4) {
    // The volumetric analogue (the linear finite-element stiffness): W_ij = -sum_T vol_T grad phi_i . grad phi_j
    // = -sum_T N_i . N_j / (9 vol_T), N_i the area vector of the face opposite corner i (outward), which is
    // (1/6) l_kl cot theta_kl with theta_kl the dihedral angle at the opposite edge; for triangles the same
    // construction gives (cot alpha + cot beta) / 2. A tetrahedron flatter than kSinFloor (volume against its
    // longest edge cubed) has no usable gradients and adds nothing.
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      Eigen::Matrix3d E;
      for (int c = 0; c < 3; ++c) E.col(c) = (V.row(F(f, c + 1)) - V.row(F(f, 0))).transpose();
      double longest = 0;
      for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b) longest = std::max(longest, (V.row(F(f, a)) - V.row(F(f, b))).norm());
      const double det = E.determinant();
      if (!(std::abs(det) > kSinFloor * longest * longest * longest)) continue;
      Eigen::Matrix<double, 4, 3> grad;
      grad.bottomRows<3>() = E.inverse();  // row k: grad phi_{k+1}
      grad.row(0) = -grad.bottomRows<3>().colwise().sum();
      const double volume = std::abs(det) / 6;
      for (int a = 0; a < 4; ++a)
        for (int b = a + 1; b < 4; ++b) {
          const int i = F(f, a), j = F(f, b);
          if (i == j) continue;
          const double w = -volume * grad.row(a).dot(grad.row(b));
          triplets.emplace_back(i, j, w);
          triplets.emplace_back(j, i, w);
        }
    }
  }
  for (Eigen::Index f = 0; f < F.rows() && F.cols() == 3; ++f)
    for (int c = 0; c < 3; ++c) {
      const int i = F(f, (c + 1) % 3), j = F(f, (c + 2) % 3), k = F(f, c);
      if (i == j) continue;
      const Eigen::Vector3d u = (V.row(i) - V.row(k)).transpose(), v = (V.row(j) - V.row(k)).transpose();
      const double w = 0.5 * guarded_cot(u, v);
      triplets.emplace_back(i, j, w);
      triplets.emplace_back(j, i, w);
    }
  Sparse W(n, n);
  W.setFromTriplets(triplets.begin(), triplets.end());
  double mean = 0;
  for (Eigen::Index k = 0; k < W.nonZeros(); ++k) mean += std::abs(W.valuePtr()[k]);
  mean = W.nonZeros() > 0 ? mean / static_cast<double>(W.nonZeros()) : 0.0;
  const double min_weight = mean > 0 ? kWeightFloor * mean : 1.0;
  for (Eigen::Index k = 0; k < W.nonZeros(); ++k) W.valuePtr()[k] = std::max(W.valuePtr()[k], min_weight);
  return W;
}

Eigen::VectorXd row_sums(const Sparse& A) { return A * Eigen::VectorXd::Ones(A.cols()); }

// I - D^-1 A, with zero rows for isolated vertices.
Sparse laplacian_of(const Sparse& A, const Eigen::VectorXd& degree) {
  const int n = static_cast<int>(A.rows());
  std::vector<Triplet> triplets;
  triplets.reserve(static_cast<std::size_t>(A.nonZeros() + n));
  for (int j = 0; j < A.outerSize(); ++j)
    for (Sparse::InnerIterator it(A, j); it; ++it)
      triplets.emplace_back(static_cast<int>(it.row()), j, -it.value() / degree(it.row()));
  for (int i = 0; i < n; ++i)
    if (degree(i) > 0) triplets.emplace_back(i, i, 1.0);
  Sparse L(n, n);
  L.setFromTriplets(triplets.begin(), triplets.end());
  return L;
}

// Breadth-first search over a symmetric pattern; components numbered by their lowest vertex.
Eigen::VectorXi components_of(const Sparse& A) {
  const int n = static_cast<int>(A.rows());
  Eigen::VectorXi id = Eigen::VectorXi::Constant(n, -1);
  std::vector<int> queue;
  int next = 0;
  for (int s = 0; s < n; ++s) {
    if (id(s) >= 0) continue;
    id(s) = next;
    queue.assign(1, s);
    for (std::size_t q = 0; q < queue.size(); ++q)
      for (Sparse::InnerIterator it(A, queue[q]); it; ++it)
        if (id(it.row()) < 0) {
          id(it.row()) = next;
          queue.push_back(static_cast<int>(it.row()));
        }
    ++next;
  }
  return id;
}


void check_state_columns(const Eigen::MatrixXd& state, int n_vertices) {
  if (state.cols() != n_vertices)
    throw Error(Exit::data, "the transition state has " + std::to_string(state.cols()) +
                                " columns, not one per vertex (" + std::to_string(n_vertices) + ")");
}

void check_frame(const DifferentialPlan& plan, const Eigen::MatrixXd& state, int frame) {
  check_state_columns(state, plan.n_vertices);
  if (frame < 0 || frame >= state.rows())
    throw Error(Exit::usage,
                "frame " + std::to_string(frame) + " is outside [0, " + std::to_string(state.rows()) + ")");
}

void check_finite(const Eigen::MatrixXd& V, const std::string& what) {
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    for (Eigen::Index c = 0; c < V.cols(); ++c)
      if (!std::isfinite(V(i, c)))
        throw Error(Exit::data, what + " vertex " + std::to_string(i) + " has a NaN or infinite coordinate");
}

}  // namespace

Eigen::SparseMatrix<double> uniform_laplacian(const Eigen::MatrixXi& F, int n_vertices) {
  const Sparse A = face_adjacency(F, n_vertices);
  return laplacian_of(A, row_sums(A));
}

Eigen::SparseMatrix<double> cotangent_laplacian(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  const Sparse W = cotangent_adjacency(V, F);
  return laplacian_of(W, row_sums(W));
}

Eigen::VectorXi connected_components(const Eigen::MatrixXi& F, int n_vertices) {
  check_faces(F, n_vertices);
  // Union-find over each face's corners, a root always the least vertex of its set; then the components numbered
  // in the order of their least vertices, as components_of's search numbers them.
  std::vector<int> parent(static_cast<std::size_t>(std::max(0, n_vertices)));
  for (int i = 0; i < n_vertices; ++i) parent[static_cast<std::size_t>(i)] = i;
  const auto root = [&](int i) {
    while (parent[static_cast<std::size_t>(i)] != i) {
      const int up = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
      parent[static_cast<std::size_t>(i)] = up;  // path halving
      i = up;
    }
    return i;
  };
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (Eigen::Index c = 1; c < F.cols(); ++c) {
      const int a = root(F(f, 0)), b = root(F(f, c));
      if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    }
  Eigen::VectorXi id(n_vertices);
  int next = 0;
  for (int i = 0; i < n_vertices; ++i) {
    const int r = root(i);
    id(i) = r == i ? next++ : id(r);
  }
  return id;
}

double smoothstep(double x) { return x * x * (3 - 2 * x); }

Eigen::MatrixXd mask_state(const Eigen::VectorXd& mask, int n_frames) {
  if (n_frames < 1) throw Error(Exit::usage, "no frames to compute");
  for (Eigen::Index i = 0; i < mask.size(); ++i)
    if (!(mask(i) >= 0 && mask(i) <= 1))
      throw Error(Exit::data, "mask value " + std::to_string(i) + " is outside [0, 1]");
  Eigen::MatrixXd state(n_frames, mask.size());
  for (int f = 0; f < n_frames; ++f) state.row(f) = frame_time(f, n_frames) * mask.transpose();
  return state;
}

Eigen::MatrixXd onset_state(const Eigen::VectorXd& onset, double duration, int n_frames) {
  if (n_frames < 1) throw Error(Exit::usage, "no frames to compute");
  if (!(duration > 0) || !std::isfinite(duration)) throw Error(Exit::usage, "the transition duration must be > 0");
  for (Eigen::Index i = 0; i < onset.size(); ++i)
    if (!std::isfinite(onset(i))) throw Error(Exit::data, "onset " + std::to_string(i) + " is NaN or infinite");
  Eigen::MatrixXd state(n_frames, onset.size());
  for (int f = 0; f < n_frames; ++f) {
    const double ts = frame_time(f, n_frames);
    for (Eigen::Index i = 0; i < onset.size(); ++i)
      state(f, i) = smoothstep(std::clamp((ts - onset(i)) / duration, 0.0, 1.0));
  }
  return state;
}

DifferentialPlan make_differential_plan(const Shape& A, const Shape& B, const Eigen::MatrixXd& state,
                                        const DifferentialOptions& options) {
  const int n = A.n_vertices();
  if (B.V.rows() != A.V.rows() || B.V.cols() != A.V.cols())
    throw Error(Exit::data, "the shapes do not correspond: " + std::to_string(A.V.rows()) + " by " +
                                std::to_string(A.V.cols()) + " and " + std::to_string(B.V.rows()) + " by " +
                                std::to_string(B.V.cols()) + " vertices");
  if (A.F.rows() != B.F.rows() || A.F.cols() != B.F.cols() || A.F != B.F)
    throw Error(Exit::data, "the shapes do not correspond: their faces differ");
  if (A.E.rows() != B.E.rows() || A.E.cols() != B.E.cols() || A.E != B.E)
    throw Error(Exit::data, "the shapes do not correspond: their segments differ");
  if (A.T.rows() != B.T.rows() || A.T.cols() != B.T.cols() || A.T != B.T)
    throw Error(Exit::data, "the shapes do not correspond: their tetrahedra differ");
  if (n < 1) throw Error(Exit::data, "the shapes have no vertices");
  if (A.dim() != 2 && A.dim() != 3)
    throw Error(Exit::data, "vertices must be 2-D or 3-D, not " + std::to_string(A.dim()) + "-D");
  check_finite(A.V, "source");
  check_finite(B.V, "target");
  if (A.dim() == 3 && A.n_faces() == 0 && !A.is_skeleton() && !A.is_tet_mesh())
    throw Error(Exit::data, "the 3-D shapes have no faces, no segments and no tetrahedra");
  if (state.rows() < 1) throw Error(Exit::usage, "no frames to compute");
  check_state_columns(state, n);
  for (Eigen::Index f = 0; f < state.rows(); ++f)
    for (int i = 0; i < n; ++i)
      if (!(state(f, i) >= 0 && state(f, i) <= 1))
        throw Error(Exit::data, "the transition state of vertex " + std::to_string(i) + " in frame " +
                                    std::to_string(f) + " is outside [0, 1]");
  if (options.solve == Solve::least_squares && !(options.anchor_weight > 0 && std::isfinite(options.anchor_weight)))
    throw Error(Exit::usage, "the anchor weight must be > 0");

  DifferentialPlan plan;
  plan.laplacian = options.laplacian;
  plan.solve = options.solve;
  plan.n_vertices = n;
  plan.dim = A.dim();
  plan.V0 = A.V;
  plan.V1 = B.V;
  plan.anchor_weight = options.anchor_weight;

  Sparse adjacency;
  if (options.laplacian == LaplacianKind::cotangent) {
    if (A.n_faces() == 0 && !A.is_tet_mesh())
      throw Error(Exit::usage, std::string("the cotangent Laplacian needs a triangle or tetrahedral mesh, not a ") +
                                   (A.is_skeleton() ? "skeleton (use the uniform graph Laplacian)" : "polygon"));
    adjacency = cotangent_adjacency(A.V, A.is_tet_mesh() ? A.T : A.F);
  } else {
    adjacency = A.is_skeleton()   ? segment_adjacency(A.E, n)
                : A.is_tet_mesh() ? face_adjacency(A.T, n)
                : A.n_faces() > 0 ? face_adjacency(A.F, n)
                                  : cycle_adjacency(n);
  }
  plan.degree = row_sums(adjacency);
  plan.L = laplacian_of(adjacency, plan.degree);
  plan.delta0 = plan.L * plan.V0;
  plan.delta1 = plan.L * plan.V1;
  plan.component = components_of(adjacency);
  const int n_components = n > 0 ? plan.component.maxCoeff() + 1 : 0;

  std::vector<char> is_anchor(n, 0);
  if (!options.anchors.empty()) {
    for (int a : options.anchors) {
      if (a < 0 || a >= n)
        throw Error(Exit::data, "anchor " + std::to_string(a) + " is outside [0, " + std::to_string(n) + ")");
      is_anchor[a] = 1;
    }
  } else {
    for (int i = 0; i < n; ++i) is_anchor[i] = (state.col(i).array() == 0.0).all() ? 1 : 0;
    std::vector<char> anchored(n_components, 0);
    for (int i = 0; i < n; ++i) anchored[plan.component(i)] |= is_anchor[i];
    // Vertices are visited in order, so the first one seen of an unanchored component is its lowest.
    for (int i = 0; i < n; ++i)
      if (!anchored[plan.component(i)]) {
        is_anchor[i] = 1;
        anchored[plan.component(i)] = 1;
      }
  }
  {
    std::vector<char> anchored(n_components, 0);
    std::vector<int> size(n_components, 0), lowest(n_components, -1);
    for (int i = 0; i < n; ++i) {
      const int c = plan.component(i);
      anchored[c] |= is_anchor[i];
      if (size[c]++ == 0) lowest[c] = i;
    }
    for (int c = 0; c < n_components; ++c)
      if (!anchored[c])
        throw Error(Exit::data, "connected component " + std::to_string(c) + " (" + std::to_string(size[c]) +
                                    " vertices, lowest vertex " + std::to_string(lowest[c]) +
                                    ") has no anchor: its position would be undetermined");
  }
  for (int i = 0; i < n; ++i) (is_anchor[i] ? plan.anchors : plan.free).push_back(i);

  plan.slot.resize(n);
  if (options.solve == Solve::least_squares) {
    plan.free.resize(n);
    for (int i = 0; i < n; ++i) plan.free[i] = plan.slot(i) = i;
    const double w2 = options.anchor_weight * options.anchor_weight;
    Sparse K = Sparse(plan.L.transpose()) * plan.L;
    Sparse P(n, n);
    std::vector<Triplet> diagonal;
    for (int a : plan.anchors) diagonal.emplace_back(a, a, w2);
    P.setFromTriplets(diagonal.begin(), diagonal.end());
    plan.K = K + P;
    plan.K.makeCompressed();
    return plan;
  }

  for (int k = 0; k < plan.n_free(); ++k) plan.slot(plan.free[k]) = k;
  for (int k = 0; k < plan.n_anchors(); ++k) plan.slot(plan.anchors[k]) = -1 - k;
  // K = D - A split by the slots: D only touches the free block's diagonal, A both blocks.
  std::vector<Triplet> ff, fa;
  ff.reserve(static_cast<std::size_t>(adjacency.nonZeros() + n));
  for (int j = 0; j < n; ++j) {
    const int sj = plan.slot(j);
    if (sj >= 0) ff.emplace_back(sj, sj, plan.degree(j));
    for (Sparse::InnerIterator it(adjacency, j); it; ++it) {
      const int si = plan.slot(static_cast<int>(it.row()));
      if (si < 0) continue;
      if (sj >= 0)
        ff.emplace_back(si, sj, -it.value());
      else
        fa.emplace_back(si, -1 - sj, -it.value());
    }
  }
  plan.K.resize(plan.n_free(), plan.n_free());
  plan.K.setFromTriplets(ff.begin(), ff.end());
  plan.K_fa.resize(plan.n_free(), plan.n_anchors());
  plan.K_fa.setFromTriplets(fa.begin(), fa.end());
  return plan;
}

Eigen::MatrixXd interpolated_delta(const DifferentialPlan& plan, const Eigen::MatrixXd& state, int frame) {
  check_frame(plan, state, frame);
  const Eigen::VectorXd t = state.row(frame).transpose();
  return plan.delta0 + ((plan.delta1 - plan.delta0).array().colwise() * t.array()).matrix();
}

namespace {

// Each listed vertex on its own linear path at its transition state in `frame`: #vertices by dim.
Eigen::MatrixXd linear_paths(const DifferentialPlan& plan, const Eigen::MatrixXd& state, int frame,
                             const std::vector<int>& vertices) {
  Eigen::MatrixXd x(static_cast<Eigen::Index>(vertices.size()), plan.dim);
  for (std::size_t k = 0; k < vertices.size(); ++k) {
    const int i = vertices[k];
    const double t = state(frame, i);
    x.row(static_cast<Eigen::Index>(k)) = (1 - t) * plan.V0.row(i) + t * plan.V1.row(i);
  }
  return x;
}

}  // namespace

Eigen::MatrixXd anchor_positions(const DifferentialPlan& plan, const Eigen::MatrixXd& state, int frame) {
  check_frame(plan, state, frame);
  return linear_paths(plan, state, frame, plan.anchors);
}

Eigen::MatrixXd differential_rhs(const DifferentialPlan& plan, const Eigen::MatrixXd& state, int frame) {
  const Eigen::MatrixXd delta = interpolated_delta(plan, state, frame);
  const Eigen::MatrixXd a = anchor_positions(plan, state, frame);
  if (plan.solve == Solve::least_squares) {
    Eigen::MatrixXd rhs = plan.L.transpose() * delta;
    const double w2 = plan.anchor_weight * plan.anchor_weight;
    for (int k = 0; k < plan.n_anchors(); ++k) rhs.row(plan.anchors[k]) += w2 * a.row(k);
    return rhs;
  }
  Eigen::MatrixXd rhs(plan.n_free(), plan.dim);
  for (int k = 0; k < plan.n_free(); ++k) rhs.row(k) = plan.degree(plan.free[k]) * delta.row(plan.free[k]);
  rhs -= plan.K_fa * a;
  return rhs;
}

Eigen::MatrixXd assemble_frame(const DifferentialPlan& plan, const Eigen::MatrixXd& free_positions,
                               const Eigen::MatrixXd& state, int frame) {
  check_frame(plan, state, frame);
  if (free_positions.rows() != plan.n_free() || free_positions.cols() != plan.dim)
    throw Error(Exit::data, "the free positions are " + std::to_string(free_positions.rows()) + " by " +
                                std::to_string(free_positions.cols()) + ", not " + std::to_string(plan.n_free()) +
                                " by " + std::to_string(plan.dim));
  if (plan.solve == Solve::least_squares) return free_positions;
  Eigen::MatrixXd X(plan.n_vertices, plan.dim);
  for (int k = 0; k < plan.n_free(); ++k) X.row(plan.free[k]) = free_positions.row(k);
  const Eigen::MatrixXd a = anchor_positions(plan, state, frame);
  for (int k = 0; k < plan.n_anchors(); ++k) X.row(plan.anchors[k]) = a.row(k);
  return X;
}

Eigen::MatrixXd linear_warm_start(const DifferentialPlan& plan, const Eigen::MatrixXd& state, int frame) {
  check_frame(plan, state, frame);
  return linear_paths(plan, state, frame, plan.free);
}

struct DifferentialReference::Factor {
  Eigen::SimplicialLDLT<Sparse> ldlt;
};

DifferentialReference::DifferentialReference(const DifferentialPlan& plan) : plan_(plan) {
  auto factor = std::make_shared<Factor>();
  if (plan.n_free() > 0) {
    factor->ldlt.compute(Sparse(plan.K));
    if (factor->ldlt.info() != Eigen::Success || (factor->ldlt.vectorD().array() <= 0).any())
      throw Error(Exit::software, "the differential system is not positive definite");
  }
  factor_ = std::move(factor);
}

std::vector<double> DifferentialReference::frames(const Eigen::MatrixXd& state, int first, int count) const {
  const int n = plan_.n_vertices, dim = plan_.dim;
  std::vector<double> out(static_cast<std::size_t>(count) * n * dim);
  for (int k = 0; k < count; ++k) {
    Eigen::MatrixXd x(plan_.n_free(), dim);
    if (plan_.n_free() > 0) x = factor_->ldlt.solve(differential_rhs(plan_, state, first + k));
    const Eigen::MatrixXd X = assemble_frame(plan_, x, state, first + k);
    double* dst = out.data() + static_cast<std::size_t>(k) * n * dim;
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < dim; ++c) dst[i * dim + c] = X(i, c);
  }
  return out;
}

std::vector<double> differential_frames_reference(const DifferentialPlan& plan, const Eigen::MatrixXd& state) {
  return DifferentialReference(plan).frames(state, 0, static_cast<int>(state.rows()));
}

WarmStart warm_start_named(const std::string& name) {
  if (name == "zero") return WarmStart::zero;
  if (name == "linear") return WarmStart::linear;
  if (name == "neighbours") return WarmStart::neighbours;
  if (name == "bisection") return WarmStart::bisection;
  if (name == "projection") return WarmStart::projection;
  throw Error(Exit::usage, "warm start '" + name + "': expected zero, linear, neighbours, bisection or projection");
}

}  // namespace morphcl
