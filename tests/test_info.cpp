// `morphcl info`'s analysis on meshes whose properties are known by construction.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/methods/info.hpp"
#include "morphcl/io/io.hpp"
#include "test_util.hpp"

using namespace morphcl;
namespace fs = std::filesystem;

namespace {

Shape cube() {
  Shape s;
  s.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) s.V.row(i) << (i & 1 ? 1 : -1), (i & 2 ? 1 : -1), (i & 4 ? 1 : -1);
  s.F.resize(12, 3);
  s.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5;
  s.source = "<cube>";
  return s;
}

// A k by k grid of squares, each split into two triangles: (k + 1)^2 vertices in the plane z = 0.
Shape grid(int k) {
  Shape s;
  s.V.resize((k + 1) * (k + 1), 3);
  for (int y = 0; y <= k; ++y)
    for (int x = 0; x <= k; ++x) s.V.row(y * (k + 1) + x) << x, y, 0;
  s.F.resize(2 * k * k, 3);
  int f = 0;
  for (int y = 0; y < k; ++y)
    for (int x = 0; x < k; ++x) {
      const int a = y * (k + 1) + x, b = a + 1, c = a + k + 1, d = c + 1;
      s.F.row(f++) << a, b, d;
      s.F.row(f++) << a, d, c;
    }
  s.source = "<grid>";
  return s;
}

}  // namespace

TEST_CASE("info: a cube is closed, one component, Euler characteristic 2", "[info]") {
  const ShapeInfo info = analyze_shape(cube());
  CHECK(info.n_vertices == 8);
  CHECK(info.n_faces == 12);
  CHECK(info.dim == 3);
  CHECK(info.n_edges == 18);
  CHECK(info.n_vertices - info.n_edges + info.n_faces == 2);
  CHECK(info.components == 1);
  CHECK(info.boundary_loops.empty());
  CHECK(info.degenerate_faces.empty());
  CHECK(info.duplicate_faces.empty());
  CHECK(info.non_manifold_edges.empty());
  CHECK(info.isolated_vertices == 0);
  CHECK(info.lo == Eigen::Vector3d(-1, -1, -1));
  CHECK(info.hi == Eigen::Vector3d(1, 1, 1));
}

TEST_CASE("info: a square grid has one boundary loop around its border", "[info]") {
  for (const int k : {1, 3, 7}) {
    INFO(k << " by " << k);
    const ShapeInfo info = analyze_shape(grid(k));
    CHECK(info.components == 1);
    REQUIRE(info.boundary_loops.size() == 1);
    CHECK(info.boundary_loops[0] == 4 * k);
    CHECK(info.n_vertices - info.n_edges + info.n_faces == 1);  // a disc
    CHECK(info.degenerate_faces.empty());
  }
}

TEST_CASE("info: two separate triangles are two components with two loops", "[info]") {
  Shape s;
  s.V.resize(7, 3);
  s.V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 5, 5, 6, 5, 5, 5, 6, 5, 9, 9, 9;  // vertex 6 is in no face
  s.F.resize(2, 3);
  s.F << 0, 1, 2, 3, 4, 5;
  const ShapeInfo info = analyze_shape(s);
  CHECK(info.components == 3);  // an isolated vertex is a component of its own
  CHECK(info.isolated_vertices == 1);
  CHECK(info.boundary_loops == std::vector<int>{3, 3});
}

TEST_CASE("info: repeated, zero-area and non-manifold faces are found", "[info]") {
  Shape s = grid(2);  // 9 vertices, 8 faces
  const Eigen::Index n = s.F.rows();
  s.F.conservativeResize(n + 4, 3);
  s.F.row(n) << s.F(3, 2), s.F(3, 0), s.F(3, 1);  // face 3 again, rotated
  s.F.row(n + 1) << 0, 1, 2;                      // collinear: zero area
  s.F.row(n + 2) << 4, 4, 5;                      // a repeated index
  s.F.row(n + 3) << 0, 4, 7;                      // a third face on edge 0-4 (faces 0 and 1 share it)
  const ShapeInfo info = analyze_shape(s);
  REQUIRE(info.duplicate_faces.size() == 1);
  CHECK(info.duplicate_faces[0] == std::pair<int, int>(3, static_cast<int>(n)));
  CHECK(info.degenerate_faces == std::vector<int>{static_cast<int>(n + 1), static_cast<int>(n + 2)});
  // Edge 0-4 now has faces 0, 1 and the new one; face 3's edges are used twice more by its copy.
  CHECK(std::find(info.non_manifold_edges.begin(), info.non_manifold_edges.end(), std::pair<int, int>(0, 4)) !=
        info.non_manifold_edges.end());
}

TEST_CASE("info: duplicates, edges and boundaries agree with a count by maps on meshes of repeated faces",
          "[info]") {
  const unsigned seed = morphcl_test::test_seed(301);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const int k : {1, 3, 9}) {
    INFO("grid of " << k << " by " << k);
    Shape s = grid(k);
    // Copies of random faces (some turned or reversed, some copied twice), then the faces shuffled.
    std::vector<Eigen::RowVector3i> faces;
    for (Eigen::Index f = 0; f < s.F.rows(); ++f) faces.push_back(s.F.row(f));
    std::uniform_int_distribution<int> pick(0, static_cast<int>(s.F.rows()) - 1), turn(0, 5);
    for (int c = 0; c < 2 * k; ++c) {
      Eigen::RowVector3i f = s.F.row(pick(rng));
      const int t = turn(rng);
      if (t & 1) std::swap(f(1), f(2));
      for (int r = 0; r < t / 2; ++r) f = Eigen::RowVector3i(f(1), f(2), f(0));
      faces.push_back(f);
    }
    std::shuffle(faces.begin(), faces.end(), rng);
    s.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
    for (std::size_t f = 0; f < faces.size(); ++f) s.F.row(static_cast<Eigen::Index>(f)) = faces[f];

    // The count by maps: each face's first earlier copy; each undirected edge's directed uses in face order.
    std::vector<std::pair<int, int>> duplicates;
    std::map<std::array<int, 3>, int> first;
    std::map<std::pair<int, int>, std::vector<std::pair<int, int>>> uses;
    for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
      std::array<int, 3> key = {s.F(f, 0), s.F(f, 1), s.F(f, 2)};
      for (int c = 0; c < 3; ++c) {
        const int a = key[static_cast<std::size_t>(c)], b = key[static_cast<std::size_t>((c + 1) % 3)];
        uses[{std::min(a, b), std::max(a, b)}].push_back({a, b});
      }
      std::sort(key.begin(), key.end());
      const auto [it, inserted] = first.emplace(key, f);
      if (!inserted) duplicates.push_back({it->second, f});
    }
    std::vector<std::pair<int, int>> non_manifold;
    int boundary_edges = 0;
    for (const auto& [e, u] : uses) {
      if (u.size() > 2) non_manifold.push_back(e);
      if (u.size() == 1) ++boundary_edges;
    }

    const ShapeInfo info = analyze_shape(s);
    CHECK(info.duplicate_faces == duplicates);
    CHECK(info.n_edges == static_cast<int>(uses.size()));
    CHECK(info.non_manifold_edges == non_manifold);
    CHECK(info.components == 1);
    // The loops (or, where a copy turned a border face over, open chains) take every edge of one face.
    int chained = 0;
    for (const int length : info.boundary_loops) chained += length;
    CHECK(chained == boundary_edges);
  }
}

TEST_CASE("info: a polygon is one loop of all its edges", "[info]") {
  const Shape arm = bent_arm(1.0, 5);
  const ShapeInfo info = analyze_shape(arm);
  CHECK(info.dim == 2);
  CHECK(info.components == 1);
  CHECK(info.boundary_loops == std::vector<int>{arm.n_vertices()});
  CHECK(info.degenerate_faces.empty());
  Shape repeated = arm;
  repeated.V.row(3) = repeated.V.row(2);
  CHECK(analyze_shape(repeated).degenerate_faces == std::vector<int>{2});
}

TEST_CASE("info: correspondence differences name the shape and what differs", "[info]") {
  const Shape a = icosphere(1);
  Shape b = bumpy_copy(a, 0.3);
  b.source = "b.obj";
  CHECK(correspondence_differences({a, b}).empty());
  Shape c = b;
  std::swap(c.F(7, 0), c.F(7, 1));
  c.source = "c.obj";
  const auto faces = correspondence_differences({a, c});
  REQUIRE(faces.size() == 1);
  CHECK(faces[0].find("c.obj") != std::string::npos);
  CHECK(faces[0].find("face 7") != std::string::npos);
  Shape d = icosphere(2);
  d.source = "d.obj";
  const auto counts = correspondence_differences({a, d});
  REQUIRE(counts.size() == 2);
  CHECK(counts[0].find("162 vertices, not 42") != std::string::npos);
  CHECK(counts[1].find("320 faces, not 80") != std::string::npos);
}

TEST_CASE("info: the run estimate matches the files the writer makes", "[info][io]") {
  const Shape sphere = icosphere(1);
  const fs::path dir = fs::temp_directory_path() / ("morphcl-info-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  for (const int n_frames : {1, 3, 17}) {
    INFO(n_frames << " frames");
    const RunEstimate run = estimate_run(sphere, 2, n_frames);
    std::vector<float> values(static_cast<std::size_t>(n_frames) * sphere.n_vertices() * 3);
    for (std::size_t k = 0; k < values.size(); ++k) values[k] = -1.0f / 3.0f * static_cast<float>(k % 97);
    FrameBlock block;
    block.n_frames = n_frames;
    block.n_vertices = sphere.n_vertices();
    block.f32 = values.data();
    for (const auto& [format, bytes] : run.output_bytes) {
      if (format != "npy" && format != "ply" && format != "obj" && format != "off" && format != "glb") continue;
      INFO(format);
      fs::create_directories(dir / (std::to_string(n_frames) + format));
      const std::string out = (dir / (std::to_string(n_frames) + format) / ("f." + format)).string();
      FrameWriter writer(make_output_spec(out, "", "frame", sphere, n_frames), sphere, n_frames);
      writer.write(block);
      std::uintmax_t total = 0;
      for (const auto& path : writer.finish()) total += fs::file_size(path);
      if (format == "npy" || format == "ply") {
        CHECK(total == bytes);
      } else {
        CHECK(total <= bytes);
      }
      // GLB's bound is its binary chunk exactly and a JSON bound: within 400 bytes an accessor of the file.
      if (format == "glb") CHECK(bytes - total <= static_cast<std::uintmax_t>(400 * (2 * n_frames + 3) + 1024));
    }
    REQUIRE(run.device.size() == 2);
    CHECK(run.device[0].block_frames == n_frames);
    CHECK(run.device[0].block_bytes == static_cast<std::uint64_t>(n_frames) * sphere.n_vertices() * 3 * 4);
    CHECK(run.device[1].block_bytes == 2 * run.device[0].block_bytes);
  }
  fs::remove_all(dir);
  // A run too large for one block is split into blocks of at most 256 MiB.
  const RunEstimate big = estimate_run(icosphere(6), 2, 100000);
  CHECK(big.device[0].block_frames < 100000);
  CHECK(big.device[0].block_bytes <= (std::uint64_t(256) << 20));
}
