// As-rigid-as-possible interpolation: the per-triangle maps and their polar factors, rotation angles made
// consistent over the face adjacency, the system matrix, and the factor-once reference of the frames.
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "morphcl/frames.hpp"
#include "morphcl/methods/affine_math.hpp"
#include "morphcl/methods/arap.hpp"
#include "morphcl/parallel_rows.hpp"
#include "morphcl/methods/differential.hpp"
#include "morphcl/error.hpp"

namespace morphcl {
namespace {

// A triangle with |e1 x e2| at most this fraction of its longest edge squared has no usable map.
constexpr double kDegenerate = 1e-12;
// A rotation angle below this (radians) has an axis that is rounding noise: the neighbour's axis is taken.
constexpr double kTinyAngle = 1e-9;
// How many offending triangles an error names.
constexpr int kNamed = 5;

std::string list_faces(const std::vector<int>& faces) {
  std::string text;
  for (std::size_t k = 0; k < faces.size() && k < static_cast<std::size_t>(kNamed); ++k)
    text += (k ? ", " : "") + std::to_string(faces[k]);
  if (faces.size() > static_cast<std::size_t>(kNamed))
    text += " and " + std::to_string(faces.size() - kNamed) + " more";
  return text;
}

// True when both shapes lie in the plane z = 0 exactly (or are 2-D already): the morph is then a 2-D one. A
// tetrahedral mesh is a volume, never planar.
bool planar(const Shape& A, const Shape& B) {
  if (A.dim() == 2) return true;
  if (A.is_tet_mesh()) return false;
  return A.V.col(2).cwiseAbs().maxCoeff() == 0 && B.V.col(2).cwiseAbs().maxCoeff() == 0;
}

// The elements of a shape: its triangles, or its tetrahedra.
const Eigen::MatrixXi& elements(const Shape& S) { return S.is_tet_mesh() ? S.T : S.F; }

void check_options(const Shape& A, const ArapOptions& options) {
  const int n_elements = static_cast<int>(elements(A).rows());
  if (options.seed_face < -1 || options.seed_face >= n_elements)
    throw Error(Exit::usage, std::string("the seed ") + (A.is_tet_mesh() ? "tetrahedron " : "face ") +
                                 std::to_string(options.seed_face) + " is outside [0, " + std::to_string(n_elements) +
                                 ")");
  if (options.anchor == Anchor::vertex && (options.anchor_vertex < 0 || options.anchor_vertex >= A.n_vertices()))
    throw Error(Exit::usage, "the anchor vertex " + std::to_string(options.anchor_vertex) + " is outside [0, " +
                                 std::to_string(A.n_vertices()) + ")");
}

// Tetrahedral meshes: 3-D, the same tetrahedra, indices in range, finite.
void check_tets(const Shape& A, const Shape& B) {
  if (A.dim() != 3)
    throw Error(Exit::data, A.source + ": a tetrahedral mesh needs 3-D vertices, not " + std::to_string(A.dim()) + "-D");
  if (A.T.cols() != 4 || A.T.rows() != B.T.rows() || A.T.cols() != B.T.cols() || A.T != B.T)
    throw Error(Exit::data, "the shapes do not correspond: " + A.source + " and " + B.source +
                                " have different tetrahedra (the same tetrahedra, in the same order, are needed)");
  for (Eigen::Index t = 0; t < A.T.rows(); ++t)
    for (int c = 0; c < 4; ++c)
      if (A.T(t, c) < 0 || A.T(t, c) >= A.n_vertices())
        throw Error(Exit::data, A.source + ": tetrahedron " + std::to_string(t) + " names vertex " +
                                    std::to_string(A.T(t, c)) + ", outside [0, " + std::to_string(A.n_vertices()) +
                                    ")");
  if (!A.V.allFinite()) throw Error(Exit::data, A.source + " has NaN or infinite coordinates");
  if (!B.V.allFinite()) throw Error(Exit::data, B.source + " has NaN or infinite coordinates");
}

void check_inputs(const Shape& A, const Shape& B, const ArapOptions& options) {
  if (A.V.rows() != B.V.rows() || A.V.cols() != B.V.cols())
    throw Error(Exit::data, "the shapes do not correspond: " + A.source + " is " + std::to_string(A.V.rows()) + " by " +
                                std::to_string(A.V.cols()) + ", " + B.source + " is " + std::to_string(B.V.rows()) +
                                " by " + std::to_string(B.V.cols()) + " (#V by dim)");
  if (A.dim() != 2 && A.dim() != 3)
    throw Error(Exit::data,
                "as-rigid-as-possible interpolation needs 2-D or 3-D vertices, not " + std::to_string(A.dim()) + "-D");
  if (A.is_tet_mesh() || B.is_tet_mesh()) {
    check_tets(A, B);
    check_options(A, options);
    return;
  }
  if (A.n_faces() == 0)
    throw Error(Exit::data, A.source +
                                " has no triangles: as-rigid-as-possible interpolation needs a "
                                "triangulation (a mesh), not a polygon, a skeleton or a point set");
  if (A.F.cols() != 3)
    throw Error(Exit::data, A.source + ": faces must be #F by 3 triangles, not " + std::to_string(A.F.rows()) + " by " +
                                std::to_string(A.F.cols()));
  if (A.F.rows() != B.F.rows() || A.F.cols() != B.F.cols() || A.F != B.F)
    throw Error(Exit::data, "the shapes do not correspond: " + A.source + " and " + B.source +
                                " have different faces (the same triangles, in the same order, are needed)");
  for (Eigen::Index f = 0; f < A.F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (A.F(f, c) < 0 || A.F(f, c) >= A.n_vertices())
        throw Error(Exit::data, A.source + ": face " + std::to_string(f) + " names vertex " +
                                    std::to_string(A.F(f, c)) + ", outside [0, " + std::to_string(A.n_vertices()) +
                                    ")");
  if (!A.V.allFinite()) throw Error(Exit::data, A.source + " has NaN or infinite coordinates");
  if (!B.V.allFinite()) throw Error(Exit::data, B.source + " has NaN or infinite coordinates");
  check_options(A, options);
}

// The elements a plan refuses, by kind, in increasing order.
struct BadElements {
  std::vector<int> degenerate_a, degenerate_b, mirrored;
};

// An element's map, polar decomposition and gradients cost about as much as a pass over this many values: what
// parallel_rows weighs against starting threads.
constexpr Eigen::Index kElementWork = 200;

// The edge matrix [e1 e2] of triangle f (Dim by 2).
template <int Dim>
Eigen::Matrix<double, Dim, 2> edges(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, int f) {
  Eigen::Matrix<double, Dim, 2> E;
  E.col(0) = (V.row(F(f, 1)) - V.row(F(f, 0))).transpose();
  E.col(1) = (V.row(F(f, 2)) - V.row(F(f, 0))).transpose();
  return E;
}

// |e1 x e2| (twice the area), 0 for a triangle with a repeated corner or too thin to have a map.
template <int Dim>
double doubled_area(const Eigen::Matrix<double, Dim, 2>& E, bool repeated) {
  if (repeated) return 0;
  const Eigen::Vector3d e1(E(0, 0), E(1, 0), Dim == 3 ? E(Dim - 1, 0) : 0.0);
  const Eigen::Vector3d e2(E(0, 1), E(1, 1), Dim == 3 ? E(Dim - 1, 1) : 0.0);
  const double longest = std::max({e1.squaredNorm(), e2.squaredNorm(), (e2 - e1).squaredNorm()});
  const double a = e1.cross(e2).norm();
  return a > kDegenerate * longest ? a : 0.0;
}

Eigen::Vector3d unit_normal(const Eigen::Matrix<double, 3, 2>& E) {
  return Eigen::Vector3d(E.col(0)).cross(Eigen::Vector3d(E.col(1))).normalized();
}

// R_f's own rotation, for propagate_angles to choose its branch: 2-D, angle(f) = atan2(R10, R00) in (-pi, pi];
// 3-D, Eigen's angle in [0, pi] into angle(f) and its axis into axis.row(f).
template <int Dim>
void store_rotation(ArapPlan& plan, int f, const Eigen::Matrix<double, Dim, Dim>& R) {
  if constexpr (Dim == 2) {
    plan.angle(f) = std::atan2(R(1, 0), R(0, 0));
  } else {
    const Eigen::AngleAxisd aa(R);
    plan.angle(f) = aa.angle();
    plan.axis.row(f) = aa.axis().transpose();
  }
}

// Element f's map M, its polar factors and rotation (store_rotation), and its corners' gradients g, into row f of
// the plan (S is exactly symmetric: polar_higham_fixed symmetrises it).
template <int Dim, int Corners>
void store_element(ArapPlan& plan, int f, const Eigen::Matrix<double, Dim, Dim>& M,
                   const Eigen::Matrix<double, Corners, Dim>& g) {
  const FixedPolarDecomposition<Dim> polar = polar_higham_fixed<Dim>(M, ReflectionPolicy::refuse);
  store_rotation<Dim>(plan, f, polar.R);
  for (int i = 0; i < Dim; ++i)
    for (int j = 0; j < Dim; ++j) {
      plan.A(f, i * Dim + j) = M(i, j);
      plan.S(f, i * Dim + j) = polar.S(i, j);
    }
  for (int j = 0; j < Corners; ++j)
    for (int d = 0; d < Dim; ++d) plan.G(f, j * Dim + d) = g(j, d);
}

// Triangle f's map A_T, its polar factors, its rotation (store_rotation) and its corners' gradients, in fixed
// sizes, into row f of the plan; a triangle without a map goes into `bad` instead.
template <int Dim>
void triangle_element(ArapPlan& plan, int f, BadElements& bad) {
  using Mat = Eigen::Matrix<double, Dim, Dim>;
  const bool repeated = plan.F(f, 0) == plan.F(f, 1) || plan.F(f, 1) == plan.F(f, 2) || plan.F(f, 0) == plan.F(f, 2);
  const Eigen::Matrix<double, Dim, 2> E0 = edges<Dim>(plan.V0, plan.F, f), E1 = edges<Dim>(plan.V1, plan.F, f);
  const double a0 = doubled_area<Dim>(E0, repeated), a1 = doubled_area<Dim>(E1, repeated);
  if (a0 == 0) bad.degenerate_a.push_back(f);
  if (a1 == 0) bad.degenerate_b.push_back(f);
  if (a0 == 0 || a1 == 0) return;
  Mat M;
  Eigen::Matrix<double, 2, Dim> pinv;
  if constexpr (Dim == 2) {
    pinv = E0.inverse();
    M = E1 * pinv;
    if (!(M.determinant() > 0)) {
      bad.mirrored.push_back(f);
      return;
    }
  } else {
    Eigen::Matrix3d P, Q;
    P << E0, unit_normal(E0);
    Q << E1, unit_normal(E1);
    M = Q * P.inverse();
    pinv = (E0.transpose() * E0).inverse() * E0.transpose();
  }
  plan.area(f) = 0.5 * a0;
  Eigen::Matrix<double, 3, 2> D;
  D << -1, -1, 1, 0, 0, 1;
  store_element<Dim, 3>(plan, f, M, Eigen::Matrix<double, 3, Dim>(plan.area(f) * D * pinv));
}

// The branch of an angle (theta + 2 pi m) closest to `near`.
double closest_branch(double theta, double near) { return theta + 2 * kPi * std::round((near - theta) / (2 * kPi)); }

// 3-D: the rotation vector of R (angle * axis) closest to `near` among all that represent R. With Eigen's axis k and
// angle theta in [0, pi], those are (theta + 2 pi m) k for every integer m: a negative multiple is the turn about -k
// (the other axis sign), so one scalar branch choice covers both. For R = I (up to rounding) the axis is noise,
// and the nearest multiple of 2 pi along near's direction is taken instead.
// R is given by Eigen's angle theta in [0, pi] and axis k (store_rotation).
std::pair<double, Eigen::Vector3d> closest_rotation_vector(double theta, const Eigen::Vector3d& k,
                                                           const Eigen::Vector3d& near) {
  if (theta < kTinyAngle) {
    const double length = near.norm();
    if (length == 0) return {0.0, Eigen::Vector3d::UnitX()};
    return {2 * kPi * std::round(length / (2 * kPi)), near / length};
  }
  return {closest_branch(theta, near.dot(k)), k};
}

// A CSR of n rows on the host's threads: list(r, entries) gives row r's entries, row_start their offsets, and
// put(r, entries, offset) stores them once reserve(total) has made room. Each row is listed twice, to count and
// then to fill, so that no row's entries wait in memory.
template <class Entry, class List, class Reserve, class Put>
void build_rows(int n, Eigen::Index work, const List& list, std::vector<int>& row_start, const Reserve& reserve,
                const Put& put) {
  row_start.assign(static_cast<std::size_t>(n) + 1, 0);
  parallel_rows(n, work, host_threads(), [&](Eigen::Index begin, Eigen::Index end, int) {
    std::vector<Entry> entries;
    for (auto r = static_cast<int>(begin); r < static_cast<int>(end); ++r) {
      list(r, entries);
      row_start[static_cast<std::size_t>(r) + 1] = static_cast<int>(entries.size());
    }
  });
  for (int r = 0; r < n; ++r) row_start[static_cast<std::size_t>(r) + 1] += row_start[static_cast<std::size_t>(r)];
  reserve(row_start.back());
  parallel_rows(n, work, host_threads(), [&](Eigen::Index begin, Eigen::Index end, int) {
    std::vector<Entry> entries;
    for (auto r = static_cast<int>(begin); r < static_cast<int>(end); ++r) {
      list(r, entries);
      put(r, entries, row_start[static_cast<std::size_t>(r)]);
    }
  });
}

// Elements sharing a side (triangles an edge, tetrahedra a triangle), as CSR: neighbours of f are
// adj[ptr[f] .. ptr[f + 1]), ascending. An element holding every vertex of f's side has that side (its vertices are
// distinct: the plan refuses repeated corners first), so the neighbours across the side opposite corner c are the
// other elements at one of its vertices that hold the rest; on the host's threads, from each vertex's elements.
void edge_adjacency(const Eigen::MatrixXi& F, int n_vertices, std::vector<int>& ptr, std::vector<int>& adj) {
  const int n_faces = static_cast<int>(F.rows()), corners = static_cast<int>(F.cols());
  std::vector<int> first(static_cast<std::size_t>(n_vertices) + 1, 0);
  for (int f = 0; f < n_faces; ++f)
    for (int c = 0; c < corners; ++c) ++first[static_cast<std::size_t>(F(f, c)) + 1];
  for (int v = 0; v < n_vertices; ++v) first[static_cast<std::size_t>(v) + 1] += first[static_cast<std::size_t>(v)];
  std::vector<int> at(first.begin(), first.end() - 1), incident(static_cast<std::size_t>(first.back()));
  for (int f = 0; f < n_faces; ++f)
    for (int c = 0; c < corners; ++c) incident[static_cast<std::size_t>(at[static_cast<std::size_t>(F(f, c))]++)] = f;
  const auto holds = [&](int g, int v) {
    for (int c = 0; c < corners; ++c)
      if (F(g, c) == v) return true;
    return false;
  };
  const auto neighbours = [&](int f, std::vector<int>& out) {
    out.clear();
    for (int c = 0; c < corners; ++c) {
      const int a = F(f, (c + 1) % corners);
      for (int k = first[static_cast<std::size_t>(a)]; k < first[static_cast<std::size_t>(a) + 1]; ++k) {
        const int g = incident[static_cast<std::size_t>(k)];
        bool shares = g != f;
        for (int d = 2; d < corners && shares; ++d) shares = holds(g, F(f, (c + d) % corners));
        if (shares) out.push_back(g);
      }
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  };
  build_rows<int>(
      n_faces, 16 * corners * corners, neighbours, ptr, [&](int total) { adj.resize(static_cast<std::size_t>(total)); },
      [&](int, const std::vector<int>& out, int offset) { std::copy(out.begin(), out.end(), adj.begin() + offset); });
}

// Breadth-first over shared edges from each seed, every face taking the branch of its rotation closest to the
// face it was reached from. A part joined to the visited faces only at a vertex continues from a face at that
// vertex; a part not joined at all is seeded afresh at its largest-area face, with `turns`. Each face's angle
// (and axis) holds its own rotation's (store_rotation) until the face is visited.
void propagate_angles(ArapPlan& plan, int seed_face, int turns) {
  const int n_faces = plan.n_faces();
  std::vector<int> ptr, adj;
  edge_adjacency(plan.F, plan.n_vertices, ptr, adj);
  std::vector<char> done(static_cast<std::size_t>(n_faces), 0);
  std::vector<int> vertex_face(static_cast<std::size_t>(plan.n_vertices), -1);
  std::vector<int> queue;
  queue.reserve(static_cast<std::size_t>(n_faces));

  // Gives face f the branch closest to face `from` (or a seed's branch when from < 0), and queues it.
  const auto visit = [&](int f, int from) {
    if (plan.dim == 2) {
      const double theta = plan.angle(f);
      plan.angle(f) = from < 0 ? theta + 2 * kPi * turns : closest_branch(theta, plan.angle(from));
    } else if (from < 0) {
      plan.angle(f) += 2 * kPi * turns;  // rotation_angle(R_f, turns), about Eigen's axis
    } else {
      const Eigen::Vector3d near = plan.angle(from) * plan.axis.row(from).transpose();
      const auto rv = closest_rotation_vector(plan.angle(f), plan.axis.row(f).transpose(), near);
      plan.angle(f) = rv.first;
      plan.axis.row(f) = rv.second.transpose();
    }
    done[static_cast<std::size_t>(f)] = 1;
    for (int c = 0; c < plan.corners(); ++c)
      if (vertex_face[static_cast<std::size_t>(plan.F(f, c))] < 0)
        vertex_face[static_cast<std::size_t>(plan.F(f, c))] = f;
    queue.push_back(f);
  };
  const auto run = [&](std::size_t head) {
    for (; head < queue.size(); ++head) {
      const int f = queue[head];
      for (int k = ptr[f]; k < ptr[f + 1]; ++k)
        if (!done[static_cast<std::size_t>(adj[k])]) visit(adj[k], f);
    }
  };

  int seed = seed_face;
  while (static_cast<int>(queue.size()) < n_faces) {
    if (seed < 0) {
      for (int f = 0; f < n_faces; ++f)
        if (!done[static_cast<std::size_t>(f)] && (seed < 0 || plan.area(f) > plan.area(seed))) seed = f;
    }
    plan.seeds.push_back(seed);
    std::size_t head = queue.size();
    visit(seed, -1);
    run(head);
    // Faces that touch the visited ones at a vertex only: continue from there until none is left.
    for (bool joined = true; joined && static_cast<int>(queue.size()) < n_faces;) {
      joined = false;
      for (int f = 0; f < n_faces; ++f) {
        if (done[static_cast<std::size_t>(f)]) continue;
        int from = -1;
        for (int c = 0; c < plan.corners() && from < 0; ++c) from = vertex_face[static_cast<std::size_t>(plan.F(f, c))];
        if (from < 0) continue;
        head = queue.size();
        visit(f, from);
        run(head);
        joined = true;
      }
    }
    seed = -1;
  }
}

// K = sum_T area_T G_T G_T^T = sum_T g_T g_T^T / area_T on the free vertices (a pin's rows and columns go), row
// by row from each free vertex's corners on the host's threads. The corners are in face order, so every entry
// sums its elements' terms in face order, as a sum of triplets in face order would.
void assemble_stiffness(ArapPlan& plan) {
  const int n = plan.n_free(), corners = plan.corners(), dim = plan.dim;
  // Row r's entries (column, value), ascending, each the sum of its terms in face order.
  const auto row_terms = [&](int r, std::vector<std::pair<int, double>>& terms) {
    terms.clear();
    for (int k = plan.corner_ptr[static_cast<std::size_t>(r)]; k < plan.corner_ptr[static_cast<std::size_t>(r) + 1];
         ++k) {
      const int f = plan.corner_face[static_cast<std::size_t>(k)], j = plan.corner_local[static_cast<std::size_t>(k)];
      for (int q = 0; q < corners; ++q) {
        const int c = plan.slot(plan.F(f, q));
        if (c < 0) continue;
        double w = 0;
        for (int d = 0; d < dim; ++d) w += plan.G(f, j * dim + d) * plan.G(f, q * dim + d);
        terms.emplace_back(c, w / plan.area(f));
      }
    }
    // Insertion sort: stable, and a row has a few dozen terms; then each column's terms summed in order.
    for (std::size_t t = 1; t < terms.size(); ++t) {
      const std::pair<int, double> term = terms[t];
      std::size_t at = t;
      for (; at > 0 && terms[at - 1].first > term.first; --at) terms[at] = terms[at - 1];
      terms[at] = term;
    }
    std::size_t kept = 0;
    for (std::size_t t = 0; t < terms.size(); ++t) {
      if (kept > 0 && terms[kept - 1].first == terms[t].first)
        terms[kept - 1].second += terms[t].second;
      else
        terms[kept++] = terms[t];
    }
    terms.resize(kept);
  };
  std::vector<int> row_start;
  build_rows<std::pair<int, double>>(
      n, 8 * corners * corners, row_terms, row_start,
      [&](int total) {
        plan.K.resize(n, n);
        plan.K.resizeNonZeros(total);
      },
      [&](int, const std::vector<std::pair<int, double>>& entries, int offset) {
        for (const auto& [column, value] : entries) {
          plan.K.innerIndexPtr()[offset] = column;
          plan.K.valuePtr()[offset++] = value;
        }
      });
  std::copy(row_start.begin(), row_start.end(), plan.K.outerIndexPtr());
}

}  // namespace

ArapPlan make_arap_plan(const Shape& A, const Shape& B, const ArapOptions& options) {
  check_inputs(A, B, options);
  ArapPlan plan;
  plan.n_vertices = A.n_vertices();
  plan.output_dim = A.dim();
  plan.dim = planar(A, B) ? 2 : 3;
  const bool volume = A.is_tet_mesh();
  const int dim = plan.dim, n_faces = static_cast<int>(elements(A).rows()), corners = volume ? 4 : 3;
  plan.V0 = A.V.leftCols(dim);
  plan.V1 = B.V.leftCols(dim);
  plan.F = elements(A);
  plan.anchor = options.anchor;
  plan.anchor_vertex = options.anchor_vertex;

  // Per triangle: the map, its polar factors, and the hat-function gradients; bad triangles are collected.
  plan.area.resize(n_faces);
  plan.A.resize(n_faces, dim * dim);
  plan.S.resize(n_faces, dim * dim);
  plan.G.resize(n_faces, corners * dim);
  plan.angle.resize(n_faces);
  if (dim == 3) plan.axis.resize(n_faces, 3);
  Eigen::Matrix<double, 4, 3> D4;
  D4 << -1, -1, -1, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  const auto tetrahedron = [&](int f, BadElements& bad) {
    // A tetrahedron fixes its map exactly: A_T = [e1' e2' e3'] [e1 e2 e3]^-1, and its hat functions' gradients
    // are the rows of D4 [e1 e2 e3]^-1.
    bool repeated = false;
    double longest = 0;
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) {
        repeated = repeated || plan.F(f, a) == plan.F(f, b);
        longest = std::max({longest, (plan.V0.row(plan.F(f, a)) - plan.V0.row(plan.F(f, b))).norm(),
                            (plan.V1.row(plan.F(f, a)) - plan.V1.row(plan.F(f, b))).norm()});
      }
    Eigen::Matrix3d E0, E1;
    for (int c = 0; c < 3; ++c) {
      E0.col(c) = (plan.V0.row(plan.F(f, c + 1)) - plan.V0.row(plan.F(f, 0))).transpose();
      E1.col(c) = (plan.V1.row(plan.F(f, c + 1)) - plan.V1.row(plan.F(f, 0))).transpose();
    }
    const double floor = kDegenerate * longest * longest * longest;
    const double d0 = E0.determinant(), d1 = E1.determinant();
    const bool bad0 = repeated || !(std::abs(d0) > floor), bad1 = repeated || !(std::abs(d1) > floor);
    if (bad0) bad.degenerate_a.push_back(f);
    if (bad1) bad.degenerate_b.push_back(f);
    if (bad0 || bad1) return;
    if (!((d0 > 0) == (d1 > 0))) {
      bad.mirrored.push_back(f);
      return;
    }
    const Eigen::Matrix3d inverse = E0.inverse();
    const Eigen::Matrix3d M = E1 * inverse;
    plan.area(f) = std::abs(d0) / 6;
    store_element<3, 4>(plan, f, M, Eigen::Matrix<double, 4, 3>(plan.area(f) * D4 * inverse));
  };
  // The elements are independent: on the host's threads, a contiguous range of them each, whose lists of bad
  // elements are joined in order (an exception of the first range to fail is the first element's to fail).
  std::vector<BadElements> bad(static_cast<std::size_t>(host_threads()));
  parallel_rows(n_faces, kElementWork, host_threads(), [&](Eigen::Index begin, Eigen::Index end, int part) {
    for (auto f = static_cast<int>(begin); f < static_cast<int>(end); ++f)
      if (volume)
        tetrahedron(f, bad[static_cast<std::size_t>(part)]);
      else if (dim == 2)
        triangle_element<2>(plan, f, bad[static_cast<std::size_t>(part)]);
      else
        triangle_element<3>(plan, f, bad[static_cast<std::size_t>(part)]);
  });
  std::vector<int> degenerate_a, degenerate_b, mirrored;
  for (const BadElements& part : bad) {
    degenerate_a.insert(degenerate_a.end(), part.degenerate_a.begin(), part.degenerate_a.end());
    degenerate_b.insert(degenerate_b.end(), part.degenerate_b.begin(), part.degenerate_b.end());
    mirrored.insert(mirrored.end(), part.mirrored.begin(), part.mirrored.end());
  }
  if (volume && !degenerate_a.empty())
    throw Error(Exit::data, A.source + ": " + std::to_string(degenerate_a.size()) +
                                " degenerate tetrahedra (zero volume or a repeated vertex), which have no map: "
                                "tetrahedron " +
                                list_faces(degenerate_a));
  if (volume && !degenerate_b.empty())
    throw Error(Exit::data, B.source + ": " + std::to_string(degenerate_b.size()) +
                                " degenerate tetrahedra (zero volume or a repeated vertex), whose rotation is "
                                "undefined: tetrahedron " +
                                list_faces(degenerate_b));
  if (volume && !mirrored.empty())
    throw Error(Exit::data, B.source + ": " + std::to_string(mirrored.size()) +
                                " tetrahedra are inverted (det A_T < 0: turned inside out relative to " + A.source +
                                "), and no rotation takes a tetrahedron to its mirror image: tetrahedron " +
                                list_faces(mirrored));
  if (!degenerate_a.empty())
    throw Error(Exit::data, A.source + ": " + std::to_string(degenerate_a.size()) +
                                " degenerate triangle(s) (zero area or a repeated corner), which have no map: face " +
                                list_faces(degenerate_a));
  if (!degenerate_b.empty())
    throw Error(Exit::data, B.source + ": " + std::to_string(degenerate_b.size()) +
                                " degenerate triangle(s) (zero area or a repeated corner), whose rotation is "
                                "undefined: face " +
                                list_faces(degenerate_b));
  if (!mirrored.empty())
    throw Error(Exit::data, B.source + ": " + std::to_string(mirrored.size()) +
                                " triangle(s) are mirrored (det A_T < 0: " + "turned over in the plane relative to " +
                                A.source + "), and no rotation takes a triangle to its mirror image: face " +
                                list_faces(mirrored));

  propagate_angles(plan, options.seed_face, options.turns);

  // One pin per connected component: the anchor vertex for its component, else the component's lowest vertex.
  plan.component = connected_components(plan.F, plan.n_vertices);
  const int n_components = plan.component.size() ? plan.component.maxCoeff() + 1 : 0;
  plan.pins.assign(static_cast<std::size_t>(n_components), -1);
  for (int i = plan.n_vertices - 1; i >= 0; --i) plan.pins[static_cast<std::size_t>(plan.component(i))] = i;
  if (plan.anchor == Anchor::vertex)
    plan.pins[static_cast<std::size_t>(plan.component(plan.anchor_vertex))] = plan.anchor_vertex;
  plan.c0 = Eigen::MatrixXd::Zero(n_components, dim);
  plan.c1 = Eigen::MatrixXd::Zero(n_components, dim);
  Eigen::VectorXd count = Eigen::VectorXd::Zero(n_components);
  for (int i = 0; i < plan.n_vertices; ++i) {
    plan.c0.row(plan.component(i)) += plan.V0.row(i);
    plan.c1.row(plan.component(i)) += plan.V1.row(i);
    count(plan.component(i)) += 1;
  }
  for (int k = 0; k < n_components; ++k) {
    plan.c0.row(k) /= count(k);
    plan.c1.row(k) /= count(k);
  }
  plan.slot = Eigen::VectorXi::Constant(plan.n_vertices, -1);
  std::vector<char> pinned(static_cast<std::size_t>(plan.n_vertices), 0);
  for (int p : plan.pins) pinned[static_cast<std::size_t>(p)] = 1;
  for (int i = 0; i < plan.n_vertices; ++i)
    if (!pinned[static_cast<std::size_t>(i)]) {
      plan.slot(i) = plan.n_free();
      plan.free.push_back(i);
    }

  // The corners at each free vertex, in face order.
  plan.corner_ptr.assign(static_cast<std::size_t>(plan.n_free()) + 1, 0);
  for (int f = 0; f < n_faces; ++f)
    for (int j = 0; j < corners; ++j) {
      const int r = plan.slot(plan.F(f, j));
      if (r >= 0) ++plan.corner_ptr[static_cast<std::size_t>(r) + 1];
    }
  for (int r = 0; r < plan.n_free(); ++r) plan.corner_ptr[r + 1] += plan.corner_ptr[r];
  plan.corner_face.resize(static_cast<std::size_t>(plan.corner_ptr.back()));
  plan.corner_local.resize(plan.corner_face.size());
  std::vector<int> next(plan.corner_ptr.begin(), plan.corner_ptr.end() - 1);
  for (int f = 0; f < n_faces; ++f)
    for (int j = 0; j < corners; ++j) {
      const int r = plan.slot(plan.F(f, j));
      if (r < 0) continue;
      const int k = next[static_cast<std::size_t>(r)]++;
      plan.corner_face[static_cast<std::size_t>(k)] = f;
      plan.corner_local[static_cast<std::size_t>(k)] = j;
    }
  assemble_stiffness(plan);
  return plan;
}

namespace {

// A_T(t) in fixed size: R(t angle) ((1 - t) I + t S), R about +z in 2-D, about the face's axis in 3-D.
template <int Dim>
Eigen::Matrix<double, Dim, Dim> element_map(const ArapPlan& plan, int face, double t) {
  using Mat = Eigen::Matrix<double, Dim, Dim>;
  Mat S;
  for (int i = 0; i < Dim; ++i)
    for (int j = 0; j < Dim; ++j) S(i, j) = plan.S(face, i * Dim + j);
  const double phi = t * plan.angle(face);
  Mat Rt;
  if constexpr (Dim == 2) {
    Rt << std::cos(phi), -std::sin(phi), std::sin(phi), std::cos(phi);
  } else {
    Rt = Eigen::AngleAxisd(phi, Eigen::Vector3d(plan.axis.row(face).transpose())).toRotationMatrix();
  }
  return Rt * ((1 - t) * Mat::Identity() + t * S);
}

template <int Dim>
Eigen::MatrixXd rhs_of(const ArapPlan& plan, double t) {
  std::vector<Eigen::Matrix<double, Dim, Dim>> maps(static_cast<std::size_t>(plan.n_faces()));
  for (int f = 0; f < plan.n_faces(); ++f) maps[static_cast<std::size_t>(f)] = element_map<Dim>(plan, f, t);
  Eigen::MatrixXd b(plan.n_free(), Dim);
  for (int r = 0; r < plan.n_free(); ++r) {
    Eigen::Matrix<double, Dim, 1> sum = Eigen::Matrix<double, Dim, 1>::Zero();
    for (int k = plan.corner_ptr[r]; k < plan.corner_ptr[r + 1]; ++k) {
      const int f = plan.corner_face[static_cast<std::size_t>(k)], j = plan.corner_local[static_cast<std::size_t>(k)];
      Eigen::Matrix<double, Dim, 1> g;
      for (int d = 0; d < Dim; ++d) g(d) = plan.G(f, j * Dim + d);
      sum += maps[static_cast<std::size_t>(f)] * g;
    }
    b.row(r) = sum.transpose();
  }
  return b;
}

}  // namespace

Eigen::MatrixXd arap_element_map(const ArapPlan& plan, int face, double t) {
  if (face < 0 || face >= plan.n_faces())
    throw Error(Exit::usage,
                "face " + std::to_string(face) + " is outside [0, " + std::to_string(plan.n_faces()) + ")");
  if (plan.dim == 2) return element_map<2>(plan, face, t);
  return element_map<3>(plan, face, t);
}

Eigen::MatrixXd arap_rhs(const ArapPlan& plan, double t) {
  if (!std::isfinite(t)) throw Error(Exit::data, "a transition parameter is not finite");
  return plan.dim == 2 ? rhs_of<2>(plan, t) : rhs_of<3>(plan, t);
}

void arap_place_into(const ArapPlan& plan, const double* X, double t, double* out) {
  const int dim = plan.dim, od = plan.output_dim, n_components = plan.n_components();
  const auto at = [](int row, int width, int column) {
    return static_cast<std::size_t>(row) * static_cast<std::size_t>(width) + static_cast<std::size_t>(column);
  };
  // Each component's translation: its centroid onto the centroid path, or the anchor onto its path.
  std::vector<double> mean(static_cast<std::size_t>(n_components) * dim, 0.0);
  std::vector<double> count(static_cast<std::size_t>(n_components), 0.0);
  for (int i = 0; i < plan.n_vertices; ++i) {
    const int k = plan.component(i);
    for (int d = 0; d < dim; ++d) mean[at(k, dim, d)] += X[at(i, dim, d)];
    count[static_cast<std::size_t>(k)] += 1;
  }
  std::vector<double> shift(mean.size());
  for (int k = 0; k < n_components; ++k)
    for (int d = 0; d < dim; ++d)
      shift[at(k, dim, d)] =
          (1 - t) * plan.c0(k, d) + t * plan.c1(k, d) - mean[at(k, dim, d)] / count[static_cast<std::size_t>(k)];
  if (plan.anchor == Anchor::vertex) {
    const int a = plan.anchor_vertex;
    for (int d = 0; d < dim; ++d)
      shift[at(plan.component(a), dim, d)] = (1 - t) * plan.V0(a, d) + t * plan.V1(a, d) - X[at(a, dim, d)];
  }
  for (int i = 0; i < plan.n_vertices; ++i) {
    const int k = plan.component(i);
    for (int d = 0; d < dim; ++d) out[at(i, od, d)] = X[at(i, dim, d)] + shift[at(k, dim, d)];
    for (int d = dim; d < od; ++d) out[at(i, od, d)] = 0.0;
  }
}

Eigen::MatrixXd arap_place(const ArapPlan& plan, const Eigen::MatrixXd& free_positions, double t) {
  const int dim = plan.dim;
  if (free_positions.rows() != plan.n_free() || free_positions.cols() != dim)
    throw Error(Exit::software, "arap_place: expected #free by dim = " + std::to_string(plan.n_free()) + " by " +
                                    std::to_string(dim) + " positions");
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  RowMajor X = RowMajor::Zero(plan.n_vertices, dim);
  for (int r = 0; r < plan.n_free(); ++r) X.row(plan.free[static_cast<std::size_t>(r)]) = free_positions.row(r);
  RowMajor out(plan.n_vertices, plan.output_dim);
  arap_place_into(plan, X.data(), t, out.data());
  return out;
}

std::vector<double> arap_frames_reference(const ArapPlan& plan, const std::vector<double>& ts) {
  for (double t : ts)
    if (!std::isfinite(t)) throw Error(Exit::data, "a transition parameter is not finite");
  const std::size_t per_frame = static_cast<std::size_t>(plan.n_vertices) * static_cast<std::size_t>(plan.output_dim);
  std::vector<double> frames(per_frame * ts.size());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
  if (plan.n_free() > 0) {
    ldlt.compute(Eigen::SparseMatrix<double>(plan.K));
    if (ldlt.info() != Eigen::Success)
      throw Error(Exit::software,
                  "the factorisation of the ARAP system (" + std::to_string(plan.n_free()) + " unknowns) failed");
  }
  for (std::size_t f = 0; f < ts.size(); ++f) {
    Eigen::MatrixXd x(plan.n_free(), plan.dim);
    if (plan.n_free() > 0) x = ldlt.solve(arap_rhs(plan, ts[f]));
    const Eigen::MatrixXd frame = arap_place(plan, x, ts[f]);
    for (int i = 0; i < plan.n_vertices; ++i)
      for (int c = 0; c < plan.output_dim; ++c)
        frames[per_frame * f + static_cast<std::size_t>(i) * plan.output_dim + c] = frame(i, c);
  }
  return frames;
}

ArapWarmStart arap_warm_start_named(const std::string& name) {
  if (name == "projection") return ArapWarmStart::projection;
  if (name == "neighbours") return ArapWarmStart::neighbours;
  if (name == "linear") return ArapWarmStart::linear;
  throw Error(Exit::usage, "warm start '" + name + "': expected projection, neighbours or linear");
}

}  // namespace morphcl
