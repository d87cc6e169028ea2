// `morphcl info`: counts, extent, topology and defects of shapes; correspondence; what a run will need.
#include "morphcl/methods/info.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>

#include "core/vertex_sort.hpp"
#include "runtime/device_frames.hpp"
#include "morphcl/methods/differential.hpp"
#include "morphcl/tet.hpp"

namespace morphcl {
namespace {

using Edge = std::pair<int, int>;  // a < b

Edge undirected(int a, int b) { return a < b ? Edge{a, b} : Edge{b, a}; }

/// The least vertex of a key: an undirected edge's first, a sorted face's or tetrahedron's first corner.
int least_vertex(const Edge& e) { return e.first; }
template <std::size_t N>
int least_vertex(const std::array<int, N>& corners) {
  return corners[0];
}
template <class Key, class Value>
void sort_by_key(std::vector<std::pair<Key, Value>>& items) {
  detail::sort_by_least_vertex(items, [](const std::pair<Key, Value>& x) { return least_vertex(x.first); });
}

/// The copies among (key, index) pairs given in index order: (the first index with the key, a later one), in the
/// later one's order; `unique` gets each key once, in key order. Sorted lists, not maps: with a million faces a map's
/// nodes took about a second a shape, several times the sort.
template <class Key>
std::vector<std::pair<int, int>> copies_of(std::vector<std::pair<Key, int>> keys, std::vector<Key>* unique = nullptr) {
  sort_by_key(keys);
  std::vector<std::pair<int, int>> copies;
  for (std::size_t k = 0; k < keys.size();) {
    std::size_t end = k + 1;
    for (; end < keys.size() && keys[end].first == keys[k].first; ++end)
      copies.push_back({keys[k].second, keys[end].second});
    if (unique) unique->push_back(keys[k].first);
    k = end;
  }
  std::sort(copies.begin(), copies.end(), [](const auto& x, const auto& y) { return x.second < y.second; });
  return copies;
}

// Chains boundary half-edges (a -> b of a face whose edge has no other face) into loops.
std::vector<int> chain_loops(std::vector<Edge> half_edges) {
  std::sort(half_edges.begin(), half_edges.end());
  std::vector<bool> used(half_edges.size(), false);
  // The first unused half-edge leaving v, found by binary search over the sorted list.
  auto next_from = [&](int v) -> long {
    auto it = std::lower_bound(half_edges.begin(), half_edges.end(), Edge{v, -1});
    for (; it != half_edges.end() && it->first == v; ++it) {
      const long k = it - half_edges.begin();
      if (!used[static_cast<std::size_t>(k)]) return k;
    }
    return -1;
  };
  std::vector<int> loops;
  for (std::size_t start = 0; start < half_edges.size(); ++start) {
    if (used[start]) continue;
    used[start] = true;
    int length = 1;
    const int origin = half_edges[start].first;
    int at = half_edges[start].second;
    while (at != origin) {
      const long k = next_from(at);
      if (k < 0) break;  // an open chain: orientations disagree
      used[static_cast<std::size_t>(k)] = true;
      ++length;
      at = half_edges[static_cast<std::size_t>(k)].second;
    }
    loops.push_back(length);
  }
  return loops;
}

std::string count(long n, const char* what) { return std::to_string(n) + " " + what; }

// At most 15 characters for a %.9g number ("-1.23456789e-38"), 24 for %.17g.
constexpr std::uint64_t kNumberChars = 15;

std::uint64_t decimal_digits(std::uint64_t n) {
  std::uint64_t d = 1;
  while (n >= 10) {
    n /= 10;
    ++d;
  }
  return d;
}

std::uint64_t npy_bytes(std::uint64_t frames, std::uint64_t vertices, std::uint64_t dim, std::uint64_t real) {
  const std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + std::to_string(frames) + ", " +
                           std::to_string(vertices) + ", " + std::to_string(dim) + "), }";
  const std::uint64_t header = (10 + dict.size() + 1 + 63) / 64 * 64;
  return header + frames * vertices * dim * real;
}

// A skeleton: the segment graph's components, ends and branches, zero-length and repeated segments.
void analyze_segments(const Shape& shape, ShapeInfo& info) {
  const int n = info.n_vertices;
  info.skeleton = true;
  info.n_segments = shape.n_segments();
  std::vector<int> parent(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) parent[static_cast<std::size_t>(i)] = i;
  const auto root = [&](int i) {
    while (parent[static_cast<std::size_t>(i)] != i)
      i = parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    return i;
  };
  std::vector<std::pair<Edge, int>> keys;
  for (int e = 0; e < info.n_segments; ++e) {
    const int a = shape.E(e, 0), b = shape.E(e, 1);
    if (std::min(a, b) < 0 || std::max(a, b) >= n) {
      info.degenerate_segments.push_back(e);
      continue;
    }
    if (a == b || shape.V.row(a) == shape.V.row(b)) info.degenerate_segments.push_back(e);
    if (a == b) continue;
    keys.push_back({undirected(a, b), e});
    parent[static_cast<std::size_t>(root(a))] = root(b);
  }
  std::vector<Edge> edges;
  info.duplicate_segments = copies_of(std::move(keys), &edges);
  std::vector<int> degree(static_cast<std::size_t>(n), 0);
  for (const Edge& edge : edges) {
    ++degree[static_cast<std::size_t>(edge.first)];
    ++degree[static_cast<std::size_t>(edge.second)];
  }
  info.n_edges = static_cast<int>(edges.size());
  for (int i = 0; i < n; ++i) {
    const int d = degree[static_cast<std::size_t>(i)];
    info.isolated_vertices += d == 0;
    info.end_vertices += d == 1;
    info.branch_vertices += d >= 3;
    info.components += root(i) == i;
  }
}

// A tetrahedral mesh: volume, orientation, degenerate and repeated tetrahedra, the boundary surface, components.
void analyze_tets(const Shape& shape, ShapeInfo& info) {
  const int n = info.n_vertices;
  info.tet_mesh = true;
  info.n_tets = shape.n_tets();
  std::vector<int> valid, repeated;
  std::vector<std::pair<std::array<int, 4>, int>> keys;
  for (int t = 0; t < info.n_tets; ++t) {
    std::array<int, 4> key{shape.T(t, 0), shape.T(t, 1), shape.T(t, 2), shape.T(t, 3)};
    if (*std::min_element(key.begin(), key.end()) < 0 || *std::max_element(key.begin(), key.end()) >= n) {
      info.degenerate_tets.push_back(t);
      continue;
    }
    valid.push_back(t);
    std::sort(key.begin(), key.end());
    repeated.push_back(key[0] == key[1] || key[1] == key[2] || key[2] == key[3]);
    keys.push_back({key, t});
  }
  info.duplicate_tets = copies_of(std::move(keys));
  Eigen::MatrixXi T(static_cast<Eigen::Index>(valid.size()), 4);
  for (std::size_t k = 0; k < valid.size(); ++k) T.row(static_cast<Eigen::Index>(k)) = shape.T.row(valid[k]);
  // The signed volumes of every tetrahedron in range, in one call; a repeated vertex is degenerate whatever its
  // volume rounds to.
  const Eigen::VectorXd volume = tet_volumes(shape.V, T);
  for (std::size_t k = 0; k < valid.size(); ++k) {
    const int t = valid[k];
    if (repeated[k]) {
      info.degenerate_tets.push_back(t);
      continue;
    }
    const double v = volume(static_cast<Eigen::Index>(k));
    double longest = 0;
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) longest = std::max(longest, (shape.V.row(T(k, a)) - shape.V.row(T(k, b))).norm());
    info.volume += std::abs(v);
    if (!(std::abs(v) > 1e-12 * longest * longest * longest))
      info.degenerate_tets.push_back(t);
    else if (v < 0)
      info.inverted_tets.push_back(t);
  }
  std::sort(info.degenerate_tets.begin(), info.degenerate_tets.end());
  info.n_boundary_faces = static_cast<int>(boundary_faces(T).rows());
  info.n_edges = static_cast<int>(tet_edges(T).rows());
  std::vector<bool> referenced(static_cast<std::size_t>(n), false);
  for (Eigen::Index k = 0; k < T.size(); ++k) referenced[static_cast<std::size_t>(T.data()[k])] = true;
  info.isolated_vertices = static_cast<int>(std::count(referenced.begin(), referenced.end(), false));
  if (n > 0) info.components = connected_components(T, n).maxCoeff() + 1;
}

}  // namespace

ShapeInfo analyze_shape(const Shape& shape) {
  ShapeInfo info;
  info.source = shape.source;
  info.n_vertices = shape.n_vertices();
  info.n_faces = shape.n_faces();
  info.dim = shape.dim();
  if (info.n_vertices > 0) {
    info.lo = shape.V.colwise().minCoeff().transpose();
    info.hi = shape.V.colwise().maxCoeff().transpose();
  }
  const int n = info.n_vertices;

  if (shape.is_skeleton()) {
    analyze_segments(shape, info);
    return info;
  }
  if (shape.is_tet_mesh()) {
    analyze_tets(shape, info);
    return info;
  }
  if (shape.is_polygon()) {
    info.components = n > 0 ? 1 : 0;
    info.n_edges = n;
    if (n > 0) info.boundary_loops = {n};
    for (int i = 0; i < n; ++i)
      if (shape.V.row(i) == shape.V.row((i + 1) % n) && n > 1) info.degenerate_faces.push_back(i);
    return info;
  }

  // Faces whose indices are out of range are degenerate and take no part in the topology.
  std::vector<int> valid;
  for (int f = 0; f < info.n_faces; ++f) {
    const int a = shape.F(f, 0), b = shape.F(f, 1), c = shape.F(f, 2);
    if (std::min({a, b, c}) < 0 || std::max({a, b, c}) >= n || a == b || b == c || a == c) {
      info.degenerate_faces.push_back(f);
      if (std::min({a, b, c}) < 0 || std::max({a, b, c}) >= n) continue;
    } else {
      const Eigen::Vector3d p = shape.V.row(a).transpose(), q = shape.V.row(b).transpose(),
                            r = shape.V.row(c).transpose();
      const Eigen::Vector3d e1 = q - p, e2 = r - p;
      if (!(e1.cross(e2).norm() > 1e-12 * e1.norm() * e2.norm())) info.degenerate_faces.push_back(f);
    }
    valid.push_back(f);
  }

  Eigen::MatrixXi F(static_cast<Eigen::Index>(valid.size()), 3);
  for (std::size_t k = 0; k < valid.size(); ++k) F.row(static_cast<Eigen::Index>(k)) = shape.F.row(valid[k]);
  if (n > 0) info.components = connected_components(F, n).maxCoeff() + 1;

  std::vector<bool> referenced(static_cast<std::size_t>(n), false);
  std::vector<std::pair<std::array<int, 3>, int>> keys;  // (sorted corners, face)
  std::vector<std::pair<Edge, Edge>> uses;               // (undirected edge, directed use)
  keys.reserve(valid.size());
  uses.reserve(valid.size() * 3);
  for (const int f : valid) {
    std::array<int, 3> key = {shape.F(f, 0), shape.F(f, 1), shape.F(f, 2)};
    for (const int v : key) referenced[static_cast<std::size_t>(v)] = true;
    for (int c = 0; c < 3; ++c) {
      const int a = key[static_cast<std::size_t>(c)], b = key[static_cast<std::size_t>((c + 1) % 3)];
      if (a != b) uses.push_back({undirected(a, b), {a, b}});
    }
    std::sort(key.begin(), key.end());
    keys.push_back({key, f});
  }
  info.isolated_vertices = static_cast<int>(std::count(referenced.begin(), referenced.end(), false));
  info.duplicate_faces = copies_of(std::move(keys));
  // Each edge's uses side by side, edges in order.
  sort_by_key(uses);
  std::vector<Edge> boundary;
  info.n_edges = 0;
  for (std::size_t k = 0; k < uses.size();) {
    std::size_t end = k + 1;
    while (end < uses.size() && uses[end].first == uses[k].first) ++end;
    ++info.n_edges;
    if (end - k == 1) boundary.push_back(uses[k].second);
    if (end - k > 2) info.non_manifold_edges.push_back(uses[k].first);
    k = end;
  }
  info.boundary_loops = chain_loops(boundary);
  return info;
}

std::vector<std::string> correspondence_differences(const std::vector<Shape>& shapes) {
  std::vector<std::string> out;
  if (shapes.empty()) return out;
  const Shape& a = shapes[0];
  for (std::size_t k = 1; k < shapes.size(); ++k) {
    const Shape& b = shapes[k];
    const std::string prefix = b.source + " vs " + a.source + ": ";
    if (b.dim() != a.dim())
      out.push_back(prefix + (b.is_polygon() ? "a 2-D polygon" : "a 3-D mesh") + ", not " +
                    (a.is_polygon() ? "a 2-D polygon" : "a 3-D mesh"));
    if (b.n_vertices() != a.n_vertices())
      out.push_back(prefix + count(b.n_vertices(), "vertices") + ", not " + std::to_string(a.n_vertices()));
    if (b.n_faces() != a.n_faces()) {
      out.push_back(prefix + count(b.n_faces(), "faces") + ", not " + std::to_string(a.n_faces()));
    } else {
      int first = -1, differ = 0;
      for (int f = 0; f < a.n_faces(); ++f)
        if (a.F.row(f) != b.F.row(f)) {
          if (first < 0) first = f;
          ++differ;
        }
      if (differ > 0) {
        out.push_back(prefix + count(differ, differ == 1 ? "face differs" : "faces differ") + ", the first is face " +
                      std::to_string(first) + ": (" + std::to_string(b.F(first, 0)) + " " +
                      std::to_string(b.F(first, 1)) + " " + std::to_string(b.F(first, 2)) + "), not (" +
                      std::to_string(a.F(first, 0)) + " " + std::to_string(a.F(first, 1)) + " " +
                      std::to_string(a.F(first, 2)) + ")");
      }
    }
    if (b.n_segments() != a.n_segments()) {
      out.push_back(prefix + count(b.n_segments(), "segments") + ", not " + std::to_string(a.n_segments()));
    } else {
      int first = -1, differ = 0;
      for (int e = 0; e < a.n_segments(); ++e)
        if (a.E.row(e) != b.E.row(e)) {
          if (first < 0) first = e;
          ++differ;
        }
      if (differ > 0)
        out.push_back(prefix + count(differ, differ == 1 ? "segment differs" : "segments differ") +
                      ", the first is segment " + std::to_string(first) + ": (" + std::to_string(b.E(first, 0)) +
                      " " + std::to_string(b.E(first, 1)) + "), not (" + std::to_string(a.E(first, 0)) + " " +
                      std::to_string(a.E(first, 1)) + ")");
    }
    if (b.n_tets() != a.n_tets()) {
      out.push_back(prefix + count(b.n_tets(), "tetrahedra") + ", not " + std::to_string(a.n_tets()));
    } else {
      int first = -1, differ = 0;
      for (int t = 0; t < a.n_tets(); ++t)
        if (a.T.row(t) != b.T.row(t)) {
          if (first < 0) first = t;
          ++differ;
        }
      const auto tet = [&](const Shape& s) {
        return "(" + std::to_string(s.T(first, 0)) + " " + std::to_string(s.T(first, 1)) + " " +
               std::to_string(s.T(first, 2)) + " " + std::to_string(s.T(first, 3)) + ")";
      };
      if (differ > 0)
        out.push_back(prefix + count(differ, differ == 1 ? "tetrahedron differs" : "tetrahedra differ") +
                      ", the first is tetrahedron " + std::to_string(first) + ": " + tet(b) + ", not " + tet(a));
    }
  }
  return out;
}

RunEstimate estimate_run(const Shape& topology, int n_shapes, int n_frames) {
  RunEstimate r;
  r.n_frames = n_frames;
  const std::uint64_t N = static_cast<std::uint64_t>(std::max(0, n_frames));
  const std::uint64_t V = static_cast<std::uint64_t>(topology.n_vertices());
  const std::uint64_t F = static_cast<std::uint64_t>(topology.n_faces());
  const std::uint64_t dim = static_cast<std::uint64_t>(topology.dim());
  // A face line "f a b c\n" with 1-based indices of at most digits(V) characters each.
  const std::uint64_t index_chars = decimal_digits(std::max<std::uint64_t>(V, 1));
  const std::uint64_t vertex_line = 2 + dim * (kNumberChars + 1);
  if (topology.is_tet_mesh()) {
    // The text sequences, bounded like obj: every number at most kNumberChars, every index at most index_chars;
    // vtu's XML around the arrays in under 1 KiB, an offset at most digits(4 T), a cell type 2 characters.
    const std::uint64_t T = static_cast<std::uint64_t>(topology.n_tets());
    const std::uint64_t offset_chars = decimal_digits(std::max<std::uint64_t>(4 * T, 1));
    r.output_bytes.push_back(
        {"vtu", N * (1024 + V * 3 * (kNumberChars + 1) + T * (4 * (index_chars + 1) + offset_chars + 1 + 3))});
    // msh 2.2: a node line "i x y z", an element line "i 4 2 0 1 a b c d".
    const std::uint64_t tet_chars = decimal_digits(std::max<std::uint64_t>(T, 1));
    r.output_bytes.push_back({"msh", N * (256 + V * (index_chars + 1 + 3 * (kNumberChars + 1)) +
                                          T * (tet_chars + 10 + 4 * (index_chars + 1)))});
    r.output_bytes.push_back({"pc2", 32 + N * V * 12});
    r.output_bytes.push_back({"mdd", 8 + N * 4 + N * V * 12});
  } else if (topology.is_skeleton()) {
    const std::uint64_t E = static_cast<std::uint64_t>(topology.n_segments());
    r.output_bytes.push_back({"obj", N * (V * vertex_line + E * (2 + 2 * (index_chars + 1)))});
    r.output_bytes.push_back({"pc2", 32 + N * V * 12});
    r.output_bytes.push_back({"mdd", 8 + N * 4 + N * V * 12});
  } else if (topology.is_polygon()) {
    r.output_bytes.push_back({"txt", N * V * (dim * (kNumberChars + 1))});
  } else {
    r.output_bytes.push_back({"obj", N * (V * vertex_line + F * (2 + 3 * (index_chars + 1)))});
    const std::string counts = std::to_string(V) + " " + std::to_string(F) + " 0\n";
    r.output_bytes.push_back(
        {"off", N * (4 + counts.size() + V * dim * (kNumberChars + 1) + F * (2 + 3 * (index_chars + 1)))});
    const std::string ply_header = "ply\nformat binary_little_endian 1.0\ncomment written by morphcl\nelement vertex " +
                                   std::to_string(V) +
                                   "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                                   std::to_string(F) + "\nproperty list uchar int vertex_indices\nend_header\n";
    r.output_bytes.push_back({"ply", N * (ply_header.size() + V * 3 * 4 + F * 13)});
    // GLB: the binary chunk exactly (frame 0 and a target per frame, the indices, the times and the one-hot weights),
    // the JSON at most 300 characters an accessor and 100 its view, 30 a target, 2 a weight, 512 the rest.
    const std::uint64_t accessors = N > 0 ? 2 * N + 3 : 1;
    r.output_bytes.push_back({"glb", 28 + (N > 0 ? (N + 1) * V * 12 + 4 * N + 4 * N * N : 0) + F * 12 +
                                         accessors * 400 + N * 32 + 512});
    r.output_bytes.push_back({"pc2", 32 + N * V * 12});
    r.output_bytes.push_back({"mdd", 8 + N * 4 + N * V * 12});
  }
  r.output_bytes.push_back({"npy", npy_bytes(N, V, dim, 4)});

  for (const std::uint64_t real : {std::uint64_t(4), std::uint64_t(8)}) {
    RunEstimate::Device d;
    d.precision = real == 4 ? "float" : "double";
    const std::uint64_t frame_bytes = std::max<std::uint64_t>(1, V * dim * real);
    d.block_frames =
        static_cast<int>(std::max<std::uint64_t>(1, std::min<std::uint64_t>(N, kMaxBlockBytes / frame_bytes)));
    d.block_bytes = static_cast<std::uint64_t>(d.block_frames) * V * dim * real;
    d.input_bytes = static_cast<std::uint64_t>(std::max(1, n_shapes)) *
                    (V * dim * real + static_cast<std::uint64_t>(d.block_frames) * real);
    r.device.push_back(d);
  }
  return r;
}

}  // namespace morphcl
