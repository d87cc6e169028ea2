// OBJ shapes: vertex order, faces in any order and fan-split, malformed lines reported with the line.
#include "test_io_support.hpp"
#include "test_skeleton_shapes.hpp"
#include "tinyobj_oracle.hpp"

using morphcl_test::bent_tree;
using morphcl_test::random_tree;

TEST_CASE("obj: vertex order is kept exactly", "[io]") {
  TempDir dir;
  // Faces use the vertices out of order, with texture coordinates and normals, in several groups.
  const std::string path = dir.write("order.obj",
                                     "# a comment\n"
                                     "mtllib missing.mtl\n"
                                     "o first\n"
                                     "v 0.30000000000000004 -1 2\n"
                                     "v 1e-3 2.5 -0\n"
                                     "vt 0 0\n"
                                     "vt 1 0\n"
                                     "vt 1 1\n"
                                     "vn 0 0 1\n"
                                     "v 3 4 5 1.0\n"
                                     "v 6 7 8 0.1 0.2 0.3\n"
                                     "g side\n"
                                     "usemtl red\n"
                                     "s 1\n"
                                     "f 4/1/1 2/2/1 1/3/1\n"
                                     "f 3//1 1//1 4//1\n"
                                     "l 1 2\n"
                                     "o second\n"
                                     "usemtl blue\n"
                                     "f -1 -3 -2 -4\n"
                                     "f 2/3 3/2 1/1\n");
  const Shape shape = morphcl::read_obj(path);
  REQUIRE(shape.source == path);
  REQUIRE(shape.V.rows() == 4);
  REQUIRE(shape.V.cols() == 3);
  CHECK(shape.V(0, 0) == 0.30000000000000004);
  CHECK(shape.V(0, 1) == -1.0);
  CHECK(shape.V(1, 0) == 1e-3);
  CHECK(std::signbit(shape.V(1, 2)));
  CHECK(shape.V.row(2) == Eigen::RowVector3d(3, 4, 5));
  CHECK(shape.V.row(3) == Eigen::RowVector3d(6, 7, 8));
  Eigen::MatrixXi expected(5, 3);
  expected << 3, 1, 0,  //
      2, 0, 3,          //
      3, 1, 2,          // the quad "-1 -3 -2 -4" is corners (3 1 2 0), split into a fan
      3, 2, 0,          //
      1, 2, 0;
  CHECK(shape.F == expected);
}

namespace {

/// A random OBJ text and the shape it holds: vertices with w or colours, texture coordinates and normals, faces of
/// 3 to 7 corners in every corner form with forward and relative indices, groups, objects, materials, smoothing,
/// comments, vertex weights, points, loose 'l' edges, blank lines, tabs and runs of spaces, LF, CRLF and CR line ends.
struct RandomObj {
  std::string text;
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
};

RandomObj random_obj(std::mt19937& rng, int n_vertices, int n_faces) {
  std::uniform_int_distribution<int> pick(0, 1 << 20);
  const auto chance = [&](int percent) { return pick(rng) % 100 < percent; };
  const auto gap = [&] {
    const int g = pick(rng) % 6;
    return g < 3 ? std::string(" ") : g == 3 ? std::string("\t") : g == 4 ? std::string("  ") : std::string(" \t ");
  };
  const auto end_of_line = [&] {
    const int e = pick(rng) % 8;
    return e < 5 ? std::string("\n") : e < 7 ? std::string("\r\n") : std::string("\r");
  };
  std::normal_distribution<double> coordinate(0.0, 10.0);
  const auto number = [&](double value) {
    char buffer[40];
    const int style = pick(rng) % 4;
    std::snprintf(buffer, sizeof buffer, style == 0 ? "%.17e" : "%.17g", value);
    std::string out = buffer;
    if (style == 2 && value >= 0) out = "+" + out;
    return out;
  };
  RandomObj obj;
  obj.V.resize(n_vertices, 3);
  const int n_texture = 1 + pick(rng) % 4, n_normals = 1 + pick(rng) % 4;
  std::string& t = obj.text;
  for (int k = 0; k < n_texture; ++k) t += "vt" + gap() + "0.5" + gap() + "0.25" + end_of_line();
  for (int k = 0; k < n_normals; ++k) t += "vn 0 0 1" + end_of_line();
  // Vertices and faces interleaved in a random order; each face is placed after a random number of vertices.
  std::vector<int> faces_after(static_cast<std::size_t>(n_faces));
  for (int& a : faces_after) a = pick(rng) % (n_vertices + 1);
  std::sort(faces_after.begin(), faces_after.end());
  std::vector<int> triangles;
  std::size_t next_face = 0;
  for (int defined = 0; defined <= n_vertices; ++defined) {
    for (; next_face < faces_after.size() && faces_after[next_face] == defined; ++next_face) {
      if (chance(20)) t += (chance(50) ? "g part" : "o thing") + std::to_string(next_face) + end_of_line();
      if (chance(10)) t += "usemtl m" + end_of_line();
      if (chance(10)) t += "s " + std::to_string(pick(rng) % 2) + end_of_line();
      const int corners = 3 + pick(rng) % 5;
      const int form = pick(rng) % 4;  // v, v/vt, v//vn, v/vt/vn: one form per face, as writers do
      std::vector<int> vertices;
      t += "f";
      for (int c = 0; c < corners; ++c) {
        const int v = pick(rng) % n_vertices;
        vertices.push_back(v);
        // A relative index counts back from the vertices defined so far, so only those can be named by one.
        const bool relative = v < defined && chance(30);
        std::string corner = std::to_string(relative ? v - defined : v + 1);
        const std::string vt = std::to_string(1 + pick(rng) % n_texture), vn = std::to_string(1 + pick(rng) % n_normals);
        if (form == 1) corner += "/" + vt;
        if (form == 2) corner += "//" + vn;
        if (form == 3) corner += "/" + vt + "/" + vn;
        t += gap() + corner;
      }
      if (chance(20)) t += gap();
      t += end_of_line();
      for (int c = 1; c + 1 < corners; ++c) triangles.insert(triangles.end(), {vertices[0], vertices[c], vertices[c + 1]});
      // A loose edge, left out of a mesh (its two vertices differ: a segment of no length is an error).
      if (vertices[0] != vertices[1] && chance(10))
        t += "l " + std::to_string(vertices[0] + 1) + " " + std::to_string(vertices[1] + 1) + end_of_line();
    }
    if (defined == n_vertices) break;
    if (chance(10)) t += "# a comment" + end_of_line();
    if (chance(5)) t += end_of_line();
    std::string line = "v";
    for (int c = 0; c < 3; ++c) {
      obj.V(defined, c) = chance(10) ? static_cast<double>(pick(rng) % 7 - 3) : coordinate(rng);
      line += gap() + number(obj.V(defined, c));
    }
    const int extra = pick(rng) % 6;
    if (extra == 0) line += " 1.0";
    if (extra == 1) line += " 0.1 0.2 0.3";
    t += line + end_of_line();
    if (chance(5)) t += "vw " + std::to_string(defined + 1) + " 0 1" + end_of_line();
    if (chance(5)) t += "p " + std::to_string(defined + 1) + end_of_line();
  }
  obj.F = Eigen::Map<Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>>(
      triangles.data(), static_cast<Eigen::Index>(triangles.size() / 3), 3);
  return obj;
}

}  // namespace

TEST_CASE("obj: random files read exactly as written, and as tinyobjloader reads them", "[io]") {
  const unsigned seed = test_seed(0x0b1);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  TempDir dir;
  int files = 0;
  for (const int n_vertices : {1, 3, 7, 93, 1000}) {
    for (const int n_faces : {1, 3, 17, 200}) {
      const RandomObj obj = random_obj(rng, n_vertices, n_faces);
      const std::string path = dir.write("random" + std::to_string(files++) + ".obj", obj.text);
      INFO(path << ": " << n_vertices << " vertices, " << n_faces << " faces");
      const Shape shape = morphcl::read_obj(path);
      REQUIRE(shape.V == obj.V);
      REQUIRE(shape.F == obj.F);
      REQUIRE(morphcl::testing::tinyobj_disagreement(obj.text, shape).empty());
    }
  }
}

TEST_CASE("obj: the fuzz corpus reads as tinyobjloader reads it", "[io]") {
  int meshes = 0;
  for (const auto& entry : fs::directory_iterator(MORPHCL_OBJ_CORPUS)) {
    const std::string path = entry.path().string();
    INFO(path);
    const Shape shape = morphcl::read_obj(path);
    CHECK(morphcl::testing::tinyobj_disagreement(read_bytes(path), shape).empty());
    meshes += shape.is_skeleton() ? 0 : 1;
  }
  CHECK(meshes >= 4);
}

TEST_CASE("obj: the oracle names a face that tinyobjloader reads otherwise", "[io]") {
  TempDir dir;
  const std::string text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3 4\n";
  Shape shape = morphcl::read_obj(dir.write("quad.obj", text));
  REQUIRE(morphcl::testing::tinyobj_disagreement(text, shape).empty());
  shape.F(1, 2) = 1;
  CHECK_THAT(morphcl::testing::tinyobj_disagreement(text, shape), Catch::Contains("triangle 1 differs"));
  shape.F.conservativeResize(1, 3);
  CHECK_THAT(morphcl::testing::tinyobj_disagreement(text, shape), Catch::Contains("2 triangles, read_obj 1"));
  shape.V.conservativeResize(3, 3);
  CHECK_THAT(morphcl::testing::tinyobj_disagreement(text, shape), Catch::Contains("4 vertices, read_obj 3"));
}

TEST_CASE("obj: faces may come before their vertices, and CRLF and CR line ends count as lines", "[io]") {
  TempDir dir;
  const std::string path = dir.write("crlf.obj", "f 1 2 3\r\nv 0 0 0\r\nv 1 0 0\rv 0 1 0\r\nv 0 0 nan\r\n");
  REQUIRE_ERROR(morphcl::read_obj(path), Exit::data, at(path, 5), "finite");
  const std::string good = dir.write("good.obj", "f 1 2 3\r\nv 0 0 0\r\nv 1 0 0\rv 0 1 0\r\n");
  const Shape shape = morphcl::read_obj(good);
  REQUIRE(shape.n_vertices() == 3);
  REQUIRE(shape.F == Eigen::RowVector3i(0, 1, 2));
}

TEST_CASE("obj: faces with more than three corners are split into a fan", "[io]") {
  TempDir dir;
  const Mesh mesh;
  require_same_mesh(morphcl::read_obj(dir.write("m.obj", mesh.obj())), mesh);
}

TEST_CASE("obj: malformed numbers, NaN and Inf are rejected with the line", "[io]") {
  TempDir dir;
  const auto bad_vertex = [&](const std::string& line) {
    return dir.write("bad.obj", "v 0 0 0\nv 1 0 0\n" + line + "\nf 1 2 3\n");
  };
  const std::string path = dir.file("bad.obj");
  SECTION("not a number") {
    REQUIRE_ERROR(morphcl::read_obj(bad_vertex("v 0 abc 0")), Exit::data, at(path, 3), "expected a number", "'abc'");
  }
  SECTION("trailing garbage") {
    REQUIRE_ERROR(morphcl::read_obj(bad_vertex("v 0 1e5x 0")), Exit::data, at(path, 3), "'1e5x'");
  }
  SECTION("comma decimal") {
    REQUIRE_ERROR(morphcl::read_obj(bad_vertex("v 0,5 1 0")), Exit::data, at(path, 3), "'0,5'");
  }
  SECTION("nan") {
    REQUIRE_ERROR(morphcl::read_obj(bad_vertex("v nan 1 0")), Exit::data, at(path, 3), "expected a finite number");
  }
  SECTION("inf") {
    REQUIRE_ERROR(morphcl::read_obj(bad_vertex("v 0 1 -inf")), Exit::data, at(path, 3), "expected a finite number");
  }
  SECTION("overflow") {
    REQUIRE_ERROR(morphcl::read_obj(bad_vertex("v 0 1e999 0")), Exit::data, at(path, 3), "finite");
  }
  SECTION("too few") {
    // Two numbers are a 2-D skeleton's vertex, which cannot follow 3-D ones; one is never a vertex.
    REQUIRE_ERROR(morphcl::read_obj(bad_vertex("v 0 1")), Exit::data, at(path, 3), "a 2-D vertex",
                  "3-D vertices from line 1");
    REQUIRE_ERROR(morphcl::read_obj(bad_vertex("v 0")), Exit::data, at(path, 3), "found 1");
  }
  SECTION("five numbers") {
    REQUIRE_ERROR(morphcl::read_obj(bad_vertex("v 0 1 2 3 4")), Exit::data, at(path, 3), "found 5");
  }
  SECTION("colour") { REQUIRE_ERROR(morphcl::read_obj(bad_vertex("v 0 1 2 0.5 x 1")), Exit::data, at(path, 3), "'x'"); }
}

TEST_CASE("obj: face indices out of range are reported with the line", "[io]") {
  TempDir dir;
  const auto bad_face = [&](const std::string& line) {
    return dir.write("face.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n" + line + "\n");
  };
  const std::string path = dir.file("face.obj");
  SECTION("too large") {
    REQUIRE_ERROR(morphcl::read_obj(bad_face("f 1 2 4")), Exit::data, at(path, 5), "out of range", "3 vertices");
  }
  SECTION("huge") { REQUIRE_ERROR(morphcl::read_obj(bad_face("f 1 2 99999999999999999999")), Exit::data, at(path, 5)); }
  SECTION("zero") { REQUIRE_ERROR(morphcl::read_obj(bad_face("f 0 1 2")), Exit::data, at(path, 5), "'0'"); }
  SECTION("relative") {
    REQUIRE_ERROR(morphcl::read_obj(bad_face("f -1 -2 -4")), Exit::data, at(path, 5), "-4", "out of range");
  }
  SECTION("two corners") { REQUIRE_ERROR(morphcl::read_obj(bad_face("f 1 2")), Exit::data, at(path, 5), "at least 3"); }
  SECTION("malformed") { REQUIRE_ERROR(morphcl::read_obj(bad_face("f 1 2 3x")), Exit::data, at(path, 5), "'3x'"); }
  SECTION("zero texture index") {
    REQUIRE_ERROR(morphcl::read_obj(bad_face("f 1/0 2 3")), Exit::data, at(path, 5), "'1/0'");
  }
  SECTION("too many slashes") { REQUIRE_ERROR(morphcl::read_obj(bad_face("f 1/1/1/1 2 3")), Exit::data, at(path, 5)); }
  SECTION("trailing comment") {
    REQUIRE_ERROR(morphcl::read_obj(bad_face("f 1 2 3 # c")), Exit::data, at(path, 5), "'#'");
  }
}

TEST_CASE("obj: empty files, files without vertices and files without faces are data errors", "[io]") {
  TempDir dir;
  REQUIRE_ERROR(morphcl::read_obj(dir.write("empty.obj", "")), Exit::data, "empty.obj", "empty");
  REQUIRE_ERROR(morphcl::read_obj(dir.write("blank.obj", "\n \n")), Exit::data, "blank.obj", "empty");
  REQUIRE_ERROR(morphcl::read_obj(dir.write("none.obj", "# nothing\no thing\n")), Exit::data, "none.obj",
                "no vertices");
  REQUIRE_ERROR(morphcl::read_obj(dir.write("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n")), Exit::data, "points.obj",
                "no faces");
}

TEST_CASE("obj: vertex weight lines are ignored, even with a joint id beyond int's range", "[io]") {
  TempDir dir;
  // Vertex weights are not read (tinyobjloader, the tests' oracle, converts the joint id to int unchecked, undefined
  // behaviour past int's range, so the oracle blanks them out), and the error lines after them keep their numbers.
  const std::string path = dir.write(
      "vw.obj", "v 0 0 0\nvw 0 888888888888888888888888888888888888888888888888888888888888888 1\nv 1 0 0\n"
                "vw 1 0 0.5 1 0.5\nv 0 1 0\nf 1 2 3\n");
  const Shape shape = morphcl::read_obj(path);
  REQUIRE(shape.n_vertices() == 3);
  REQUIRE(shape.V.row(1) == Eigen::RowVector3d(1, 0, 0));
  REQUIRE(shape.F == Eigen::RowVector3i(0, 1, 2));
  const std::string bad = dir.write("bad.obj", "vw 0 1e300 1\nv 0 0 0\nv 1 0 0\nv 0 1 x\nf 1 2 3\n");
  REQUIRE_ERROR(morphcl::read_obj(bad), Exit::data, at(bad, 4), "'x'");
}

TEST_CASE("obj: 'l' elements alone make a skeleton, each polyline split into its segments", "[io][skeleton]") {
  TempDir dir;
  // Polylines of two and more vertices, with texture indices, relative indices and vertices defined later.
  const std::string path = dir.write("arm.obj",
                                     "v 0 0 0\n"
                                     "v 1 0 0\n"
                                     "l 1 2 3 4\n"
                                     "v 2 0 0\n"
                                     "v 2 1 0\n"
                                     "vt 0 0\n"
                                     "l 2/1 -1/1\n"
                                     "l 5 3\n"
                                     "v 3 3 3\n");
  const Shape shape = morphcl::read_obj(path);
  REQUIRE(shape.n_vertices() == 5);
  CHECK(shape.n_faces() == 0);
  CHECK(shape.is_skeleton());
  CHECK(!shape.is_polygon());
  Eigen::MatrixXi expected(5, 2);
  expected << 0, 1,  //
      1, 2,          //
      2, 3,          //
      1, 3,          // "-1" on line 7 is vertex 4, the last defined before it
      4, 2;
  CHECK(shape.E == expected);
  CHECK(shape.V.row(4) == Eigen::RowVector3d(3, 3, 3));

  // In a file with faces, 'l' elements are the mesh's loose edges: the shape is the mesh.
  const Shape mesh = morphcl::read_obj(dir.write("mesh.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nl 1 2\n"));
  CHECK(mesh.n_faces() == 1);
  CHECK(mesh.n_segments() == 0);

  // Written as a sequence and read back: the same vertices and segments, frame by frame.
  check_round_trip<float>("obj", shape);
  check_round_trip<double>("obj", shape);
}

TEST_CASE("obj: 'l' elements with several spaces or tabs between their vertices read as written", "[io][skeleton]") {
  // tinyobjloader reads "l   1 2" as three vertices (1 1 2); the reader's pass reads what 'l' lines hold.
  TempDir dir;
  const Shape shape = morphcl::read_obj(dir.write("spaced.obj",
                                                  "v 0 0 0\nv 1 0 0\nv 2 0 0\n"
                                                  "l   1 2\n"
                                                  "l\t2 \t 3  \r\n"));
  Eigen::MatrixXi expected(2, 2);
  expected << 0, 1,  //
      1, 2;
  CHECK(shape.E == expected);
  // In a file with faces too: the faces are read and the 'l' lines left out.
  const Shape mesh = morphcl::read_obj(dir.write("mesh.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl   1 2\nf 1 2 3\n"));
  CHECK(mesh.n_faces() == 1);
  CHECK(mesh.n_segments() == 0);
}

TEST_CASE("obj: 'v x y' lines with 'l' elements make a 2-D skeleton, and mixed dimensions and 2-D faces are refused",
          "[io][skeleton]") {
  TempDir dir;
  const Shape shape = morphcl::read_obj(dir.write("flat.obj", "# a 2-D polyline\nv 0 0\nv 1 0.5\nv 2 -0.25\nl 1 2 3\n"));
  REQUIRE(shape.dim() == 2);
  CHECK(shape.is_skeleton());
  CHECK_FALSE(shape.is_polygon());
  Eigen::MatrixXd V(3, 2);
  V << 0, 0, 1, 0.5, 2, -0.25;
  CHECK(shape.V == V);
  Eigen::MatrixXi E(2, 2);
  E << 0, 1, 1, 2;
  CHECK(shape.E == E);
  const std::string mixed = dir.write("mixed.obj", "v 0 0\nv 1 0\nv 2 0 0\nl 1 2 3\n");
  REQUIRE_THROWS_MATCHES(morphcl::read_obj(mixed), Error,
                         fails_with(Exit::data, {at(mixed, 3), "a 3-D vertex", "2-D vertices from line 1"}));
  REQUIRE_ERROR(morphcl::read_obj(dir.write("faces.obj", "v 0 0\nv 1 0\nv 0 1\nf 1 2 3\n")), Exit::data,
                "faces.obj", "2-D vertices ('v x y', from line 1) with 'f' faces");
}

TEST_CASE("obj: malformed 'l' elements are reported with the line", "[io][skeleton]") {
  TempDir dir;
  const std::string head = "v 0 0 0\nv 1 0 0\nv 2 0 0\n";
  const auto bad = [&](const std::string& name, const std::string& line, std::vector<std::string> parts) {
    const std::string path = dir.write(name, head + line + "\n");
    INFO(line);
    parts.insert(parts.begin(), at(path, 4));
    REQUIRE_THROWS_MATCHES(morphcl::read_obj(path), Error, fails_with(Exit::data, parts));
  };
  bad("one.obj", "l 1", {"at least 2 vertices after 'l', found 1"});
  bad("none.obj", "l", {"at least 2 vertices after 'l', found 0"});
  bad("zero.obj", "l 1 0", {"like 7 or 7/2", "'0'"});
  bad("word.obj", "l 1 x", {"like 7 or 7/2", "'x'"});
  bad("normal.obj", "l 1//2 2", {"like 7 or 7/2", "'1//2'"});
  bad("far.obj", "l 1 4", {"vertex index 4 is out of range: the file has 3 vertices"});
  bad("before.obj", "l 1 -4", {"vertex index -4 is out of range: 3 vertices are defined before this line"});
  bad("self.obj", "l 1 2 2", {"the segment from vertex 2 to itself has no length"});
  REQUIRE_ERROR(morphcl::read_obj(dir.write("points.obj", head)), Exit::data, "points.obj",
                "no faces", "'l' lines for a skeleton");
}

TEST_CASE("obj: skeletons correspond only with the same segments in the same order", "[io][skeleton]") {
  const Shape a = random_tree(7, test_seed(21));
  INFO("seed " << test_seed(21));
  Shape b = bent_tree(a, 0.3, test_seed(22));
  CHECK_NOTHROW(morphcl::check_correspondence({a, b}));
  Shape fewer = b;
  fewer.E.conservativeResize(5, 2);
  REQUIRE_ERROR(morphcl::check_correspondence({a, fewer}), Exit::data, "has 5 segments", "has 6");
  Shape other = b;
  std::swap(other.E(3, 0), other.E(3, 1));
  REQUIRE_ERROR(morphcl::check_correspondence({a, other}), Exit::data, "segment 3 is (", "'s segment 3 is (");
  // A mesh and a skeleton of the same vertices do not correspond either.
  Shape mesh = b;
  mesh.E.resize(0, 2);
  mesh.F.resize(1, 3);
  mesh.F << 0, 1, 2;
  REQUIRE_THROWS_AS(morphcl::check_correspondence({a, mesh}), Error);
}

TEST_CASE("obj: frames of a 2-D skeleton are written with z = 0 and read back as a 3-D skeleton", "[io][skeleton]") {
  TempDir dir;
  const Shape tree = random_tree(7, test_seed(23));
  INFO("seed " << test_seed(23));
  Shape flat = tree;
  flat.V = tree.V.leftCols(2);
  CHECK(!flat.is_polygon());
  constexpr int n_frames = 3;
  const std::vector<double> values = moving_frames<double>(flat, n_frames);
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("flat"), "obj", "s", flat, n_frames);
  morphcl::FrameWriter writer(spec, flat, n_frames);
  write_in_blocks(writer, values, flat, n_frames, 2);
  const auto paths = writer.finish();
  REQUIRE(paths.size() == n_frames);
  for (int f = 0; f < n_frames; ++f) {
    const Shape back = morphcl::read_shape(paths[static_cast<std::size_t>(f)]);
    REQUIRE(back.dim() == 3);
    CHECK(back.E == flat.E);
    for (int i = 0; i < 7; ++i) {
      for (int c = 0; c < 2; ++c) CHECK(back.V(i, c) == values[(static_cast<std::size_t>(f) * 7 + i) * 2 + c]);
      CHECK(back.V(i, 2) == 0.0);
    }
  }
}
