// Reading shapes, masks and weights, and writing frames: formats, round trips, naming, and every input error
// naming its file and line (or byte).
#include <catch2/catch.hpp>

#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/io/io.hpp"
#include "test_skip.hpp"
#include "test_tempdir.hpp"

namespace fs = std::filesystem;
using morphcl::Error;
using morphcl::Exit;
using morphcl::FrameFormat;
using morphcl::Shape;

namespace {

// A directory of its own per test, named after this file.
struct TempDir : morphcl_test::TempDir {
  TempDir() : morphcl_test::TempDir("io") {}
};

using morphcl_test::read_bytes;

/// Matches a morphcl::Error with the given code whose message contains every one of `parts`.
class ErrorMatcher : public Catch::MatcherBase<Error> {
 public:
  ErrorMatcher(Exit code, std::vector<std::string> parts) : code_(code), parts_(std::move(parts)) {}
  bool match(const Error& error) const override {
    actual_ = std::to_string(error.exit_code()) + " \"" + error.what() + "\"";
    if (error.code() != code_) return false;
    for (const std::string& part : parts_) {
      if (std::string(error.what()).find(part) == std::string::npos) return false;
    }
    return true;
  }
  std::string describe() const override {
    std::string text = "is an Error with code " + std::to_string(static_cast<int>(code_)) + " containing";
    for (const std::string& part : parts_) text += " \"" + part + "\"";
    return text + " (got " + actual_ + ")";
  }

 private:
  Exit code_;
  std::vector<std::string> parts_;
  mutable std::string actual_;
};

ErrorMatcher fails_with(Exit code, std::vector<std::string> parts) { return ErrorMatcher(code, std::move(parts)); }

#define REQUIRE_ERROR(expr, code, ...) REQUIRE_THROWS_MATCHES(expr, Error, fails_with(code, {__VA_ARGS__}))

std::string at(const std::string& path, int line) { return path + ":" + std::to_string(line) + ":"; }

// -------------------------------------------------------------------------------------------- a test mesh

/// A square pyramid: the base is a quad (split into a fan), the sides are triangles.
struct Mesh {
  std::vector<std::array<double, 3>> vertices{
      {0.0, 0.0, 0.0}, {1.5, 0.0, -0.25}, {1.5, 1.0, 0.0}, {0.0, 1.0, 0.125}, {0.75, 0.5, 1.25}};
  std::vector<std::vector<int>> faces{{0, 3, 2, 1}, {0, 1, 4}, {1, 2, 4}, {2, 3, 4}, {3, 0, 4}};

  Eigen::MatrixXd V() const {
    Eigen::MatrixXd v(static_cast<Eigen::Index>(vertices.size()), 3);
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      for (int c = 0; c < 3; ++c) v(static_cast<Eigen::Index>(i), c) = vertices[i][static_cast<std::size_t>(c)];
    }
    return v;
  }
  Eigen::MatrixXi F() const {
    std::vector<int> triangles;
    for (const auto& face : faces) {
      for (std::size_t k = 1; k + 1 < face.size(); ++k)
        triangles.insert(triangles.end(), {face[0], face[k], face[k + 1]});
    }
    Eigen::MatrixXi f(static_cast<Eigen::Index>(triangles.size() / 3), 3);
    for (Eigen::Index t = 0; t < f.rows(); ++t) {
      for (int c = 0; c < 3; ++c) f(t, c) = triangles[static_cast<std::size_t>(t * 3 + c)];
    }
    return f;
  }
  Shape shape(const std::string& source) const {
    Shape s;
    s.V = V();
    s.F = F();
    s.source = source;
    return s;
  }

  std::string obj() const {
    std::ostringstream out;
    out.precision(17);
    for (const auto& v : vertices) out << "v " << v[0] << ' ' << v[1] << ' ' << v[2] << '\n';
    for (const auto& face : faces) {
      out << 'f';
      for (const int i : face) out << ' ' << i + 1;
      out << '\n';
    }
    return out.str();
  }
  std::string off() const {
    std::ostringstream out;
    out.precision(17);
    out << "OFF\n" << vertices.size() << ' ' << faces.size() << " 0\n";
    for (const auto& v : vertices) out << v[0] << ' ' << v[1] << ' ' << v[2] << '\n';
    for (const auto& face : faces) {
      out << face.size();
      for (const int i : face) out << ' ' << i;
      out << '\n';
    }
    return out.str();
  }
};

// -------------------------------------------------------------------------------------------- PLY builder

/// One property of a PLY element; a list when count_type is set.
struct PlyProp {
  std::string type;
  std::string name;
  std::string count_type;
};

/// A PLY element with its rows: one vector of values per property (one value for a scalar, the items for a list).
struct PlyElem {
  std::string name;
  std::vector<PlyProp> props;
  std::vector<std::vector<std::vector<double>>> rows;
};

void append_binary(std::string& out, const std::string& type, double value) {
  const auto put = [&](auto typed) {
    char bytes[sizeof typed];
    std::memcpy(bytes, &typed, sizeof typed);
    out.append(bytes, sizeof typed);  // the PLY tests REQUIRE a little-endian host
  };
  if (type == "char" || type == "int8") {
    put(static_cast<std::int8_t>(value));
  } else if (type == "uchar" || type == "uint8") {
    put(static_cast<std::uint8_t>(value));
  } else if (type == "short" || type == "int16") {
    put(static_cast<std::int16_t>(value));
  } else if (type == "ushort" || type == "uint16") {
    put(static_cast<std::uint16_t>(value));
  } else if (type == "int" || type == "int32") {
    put(static_cast<std::int32_t>(value));
  } else if (type == "uint" || type == "uint32") {
    put(static_cast<std::uint32_t>(value));
  } else if (type == "float" || type == "float32") {
    put(static_cast<float>(value));
  } else if (type == "double" || type == "float64") {
    put(value);
  } else {
    FAIL("unknown type " << type);
  }
}

std::string ply_header(const std::string& format, const std::vector<PlyElem>& elements) {
  std::string out = "ply\nformat " + format + " 1.0\ncomment made by test_io\nobj_info nothing\n";
  for (const PlyElem& element : elements) {
    out += "element " + element.name + " " + std::to_string(element.rows.size()) + "\n";
    for (const PlyProp& p : element.props) {
      out += p.count_type.empty() ? "property " + p.type + " " + p.name + "\n"
                                  : "property list " + p.count_type + " " + p.type + " " + p.name + "\n";
    }
  }
  return out + "end_header\n";
}

std::string ply_file(bool binary, const std::vector<PlyElem>& elements) {
  std::string out = ply_header(binary ? "binary_little_endian" : "ascii", elements);
  std::ostringstream text;
  text.precision(17);
  for (const PlyElem& element : elements) {
    for (const auto& row : element.rows) {
      for (std::size_t p = 0; p < element.props.size(); ++p) {
        const PlyProp& prop = element.props[p];
        if (!prop.count_type.empty()) {
          if (binary) append_binary(out, prop.count_type, static_cast<double>(row[p].size()));
          text << row[p].size() << ' ';
        }
        for (const double value : row[p]) {
          if (binary) append_binary(out, prop.type, value);
          text << value << ' ';
        }
      }
      text << '\n';
    }
  }
  return binary ? out : out + text.str();
}

/// The test mesh with extra properties and elements a reader has to skip.
std::vector<PlyElem> mesh_elements(const Mesh& mesh, const std::string& coord_type = "float",
                                   const std::string& count_type = "uchar", const std::string& index_type = "int") {
  PlyElem vertex{
      "vertex", {{coord_type, "x", ""}, {coord_type, "y", ""}, {"uchar", "red", ""}, {coord_type, "z", ""}}, {}};
  for (const auto& v : mesh.vertices) vertex.rows.push_back({{v[0]}, {v[1]}, {200}, {v[2]}});
  PlyElem material{"material", {{"float", "shine", ""}, {"short", "id", ""}}, {{{0.5}, {3}}, {{0.25}, {-4}}}};
  PlyElem edge{"edge", {{"int", "pair", "uchar"}, {"char", "crease", ""}}, {{{0, 1}, {1}}, {{1, 2, 3}, {-1}}}};
  PlyElem face{"face", {{"ushort", "flags", ""}, {index_type, "vertex_indices", count_type}}, {}};
  for (const auto& f : mesh.faces) face.rows.push_back({{7}, std::vector<double>(f.begin(), f.end())});
  return {vertex, material, face, edge};
}

std::size_t header_size(const std::string& ply) { return ply.find("end_header\n") + std::strlen("end_header\n"); }

void require_same_mesh(const Shape& shape, const Mesh& mesh) {
  REQUIRE(shape.dim() == 3);
  REQUIRE(shape.V == mesh.V());
  REQUIRE(shape.F == mesh.F());
}

bool little_endian_host() {
  const std::uint16_t probe = 1;
  unsigned char first = 0;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

}  // namespace

// ================================================================================================ OBJ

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
  SECTION("too few") { REQUIRE_ERROR(morphcl::read_obj(bad_vertex("v 0 1")), Exit::data, at(path, 3), "found 2"); }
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

// ================================================================================================ OFF

TEST_CASE("off: header variants, comments and face colours", "[io]") {
  TempDir dir;
  const Mesh mesh;
  std::string body = mesh.off();
  body = body.substr(body.find('\n') + 1);  // without "OFF"
  SECTION("standard") { require_same_mesh(morphcl::read_off(dir.write("a.off", mesh.off())), mesh); }
  SECTION("no header") { require_same_mesh(morphcl::read_off(dir.write("b.off", body)), mesh); }
  SECTION("counts on the header line") {
    require_same_mesh(morphcl::read_off(dir.write("c.off", "OFF " + body)), mesh);
  }
  SECTION("comments, blank lines, CRLF and colours") {
    std::string text = "# made by hand\r\nOFF\r\n\r\n5 5 8 # counts\r\n";
    for (const auto& v : mesh.vertices)
      text += std::to_string(v[0]) + " " + std::to_string(v[1]) + "\t" + std::to_string(v[2]) + "\r\n";
    text +=
        "4 0 3 2 1 255 0 0\r\n# a comment between faces\r\n3 0 1 4 0.5 0.5 0.5 1\r\n3 1 2 4\r\n3 2 3 4\r\n3 3 0 4\r\n";
    require_same_mesh(morphcl::read_off(dir.write("d.off", text)), mesh);
  }
}

TEST_CASE("off: wrong counts, malformed numbers and bad indices are reported with the line", "[io]") {
  TempDir dir;
  const std::string path = dir.file("bad.off");
  const std::string head = "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n";  // vertices on lines 3..6
  const auto off = [&](const std::string& text) { return dir.write("bad.off", text); };
  SECTION("ends in the vertices") {
    REQUIRE_ERROR(morphcl::read_off(off("OFF\n4 2 0\n0 0 0\n1 0 0\n")), Exit::data, at(path, 4), "2 of 4 vertices");
  }
  SECTION("ends in the faces") {
    REQUIRE_ERROR(morphcl::read_off(off(head + "3 0 1 2\n")), Exit::data, at(path, 7), "1 of 2 faces");
  }
  SECTION("too few numbers") {
    REQUIRE_ERROR(morphcl::read_off(off("OFF\n4 2 0\n0 0 0\n1 0\n")), Exit::data, at(path, 4), "found 2");
  }
  SECTION("too many numbers") {
    REQUIRE_ERROR(morphcl::read_off(off("OFF\n4 2 0\n0 0 0 1\n")), Exit::data, at(path, 3), "found 4");
  }
  SECTION("malformed") {
    REQUIRE_ERROR(morphcl::read_off(off("OFF\n4 2 0\n0 0 0\n1 0 0.0.1\n")), Exit::data, at(path, 4), "'0.0.1'");
  }
  SECTION("nan") {
    REQUIRE_ERROR(morphcl::read_off(off("OFF\n4 2 0\n0 0 0\n1 NaN 0\n")), Exit::data, at(path, 4), "finite");
  }
  SECTION("inf") { REQUIRE_ERROR(morphcl::read_off(off("OFF\n4 2 0\ninf 0 0\n")), Exit::data, at(path, 3), "finite"); }
  SECTION("index out of range") {
    REQUIRE_ERROR(morphcl::read_off(off(head + "3 0 1 2\n3 0 2 4\n")), Exit::data, at(path, 8), "out of range");
  }
  SECTION("negative index") {
    REQUIRE_ERROR(morphcl::read_off(off(head + "3 0 1 -1\n3 0 2 3\n")), Exit::data, at(path, 7), "out of range");
  }
  SECTION("two corners") {
    REQUIRE_ERROR(morphcl::read_off(off(head + "2 0 1\n3 0 2 3\n")), Exit::data, at(path, 7), "at least 3");
  }
  SECTION("fewer indices than corners") {
    REQUIRE_ERROR(morphcl::read_off(off(head + "4 0 1 2\n3 0 2 3\n")), Exit::data, at(path, 7), "expected 4");
  }
  SECTION("bad colour") {
    REQUIRE_ERROR(morphcl::read_off(off(head + "3 0 1 2 red\n3 0 2 3\n")), Exit::data, at(path, 7), "'red'");
  }
  SECTION("content after the faces") {
    REQUIRE_ERROR(morphcl::read_off(off(head + "3 0 1 2\n3 0 2 3\n3 0 1 3\n")), Exit::data, at(path, 9),
                  "after the last face");
  }
  SECTION("two counts") { REQUIRE_ERROR(morphcl::read_off(off("OFF\n4 2\n")), Exit::data, at(path, 2), "3 counts"); }
  SECTION("bad count") { REQUIRE_ERROR(morphcl::read_off(off("OFF\n4 x 0\n")), Exit::data, at(path, 2), "'x'"); }
  SECTION("other header") { REQUIRE_ERROR(morphcl::read_off(off("COFF\n4 2 0\n")), Exit::data, at(path, 1), "'COFF'"); }
  SECTION("header only") { REQUIRE_ERROR(morphcl::read_off(off("OFF\n")), Exit::data, at(path, 1), "counts"); }
  SECTION("empty") { REQUIRE_ERROR(morphcl::read_off(off("")), Exit::data, path, "empty"); }
  SECTION("no faces") {
    REQUIRE_ERROR(morphcl::read_off(off("OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n")), Exit::data, path, "no faces");
  }
  SECTION("no vertices") {
    REQUIRE_ERROR(morphcl::read_off(off("OFF\n0 0 0\n")), Exit::data, at(path, 2), "no vertices");
  }
}

// ================================================================================================ PLY

TEST_CASE("ply: ascii and binary give the same mesh as OBJ and OFF", "[io]") {
  REQUIRE(little_endian_host());
  TempDir dir;
  const Mesh mesh;
  const Shape from_obj = morphcl::read_obj(dir.write("m.obj", mesh.obj()));
  const Shape from_off = morphcl::read_off(dir.write("m.off", mesh.off()));
  const Shape from_ascii = morphcl::read_ply(dir.write("a.ply", ply_file(false, mesh_elements(mesh))));
  const Shape from_binary = morphcl::read_ply(dir.write("b.ply", ply_file(true, mesh_elements(mesh))));
  require_same_mesh(from_obj, mesh);
  require_same_mesh(from_off, mesh);
  require_same_mesh(from_ascii, mesh);
  require_same_mesh(from_binary, mesh);
}

TEST_CASE("ply: every property type and alias is read", "[io]") {
  REQUIRE(little_endian_host());
  TempDir dir;
  Mesh mesh;
  // Integer coordinates, so that every type can hold them.
  mesh.vertices = {{0, 0, 0}, {2, 0, -1}, {2, 1, 0}, {0, 1, 3}, {1, 1, 2}};
  const char* coord_types[] = {"char", "short", "int",   "float",   "double",
                               "int8", "int16", "int32", "float32", "float64"};
  const char* unsigned_types[] = {"uchar", "ushort", "uint", "uint8", "uint16", "uint32"};
  for (const bool binary : {false, true}) {
    for (const char* type : coord_types) {
      INFO((binary ? "binary " : "ascii ") << "coordinates " << type);
      require_same_mesh(morphcl::read_ply(dir.write("t.ply", ply_file(binary, mesh_elements(mesh, type)))), mesh);
    }
    for (const char* type : unsigned_types) {
      INFO((binary ? "binary " : "ascii ") << "count and index type " << type);
      const std::string index_type = type;
      Mesh positive = mesh;
      for (auto& v : positive.vertices) {
        for (double& x : v) x = std::abs(x);
      }
      require_same_mesh(
          morphcl::read_ply(dir.write("t.ply", ply_file(binary, mesh_elements(mesh, "float", type, type)))), mesh);
      require_same_mesh(morphcl::read_ply(dir.write("t.ply", ply_file(binary, mesh_elements(positive, type)))),
                        positive);
    }
  }
  // "vertex_index" is accepted as the name of the corner list too.
  auto elements = mesh_elements(mesh);
  elements[2].props[1].name = "vertex_index";
  require_same_mesh(morphcl::read_ply(dir.write("vi.ply", ply_file(true, elements))), mesh);
}

TEST_CASE("ply: big-endian files are unsupported", "[io]") {
  TempDir dir;
  const Mesh mesh;
  std::string text = ply_file(true, mesh_elements(mesh));
  text.replace(text.find("binary_little_endian"), std::strlen("binary_little_endian"), "binary_big_endian");
  const std::string path = dir.write("big.ply", text);
  REQUIRE_ERROR(morphcl::read_ply(path), Exit::data, at(path, 2), "unsupported: binary_big_endian");
}

TEST_CASE("ply: header errors name the line", "[io]") {
  TempDir dir;
  const std::string path = dir.file("h.ply");
  const auto ply = [&](const std::string& text) { return dir.write("h.ply", text); };
  const std::string vertex = "element vertex 1\nproperty float x\nproperty float y\nproperty float z\n";
  const std::string face = "element face 1\nproperty list uchar int vertex_indices\n";
  SECTION("not a PLY file") {
    REQUIRE_ERROR(morphcl::read_ply(ply("plyx\n")), Exit::data, at(path, 1), "expected 'ply'");
  }
  SECTION("empty") { REQUIRE_ERROR(morphcl::read_ply(ply("")), Exit::data, path, "empty"); }
  SECTION("no format") {
    REQUIRE_ERROR(morphcl::read_ply(ply("ply\n" + vertex + face + "end_header\n")), Exit::data, at(path, 8), "format");
  }
  SECTION("bad version") {
    REQUIRE_ERROR(morphcl::read_ply(ply("ply\nformat ascii 2.0\n")), Exit::data, at(path, 2), "'2.0'");
  }
  SECTION("bad format") {
    REQUIRE_ERROR(morphcl::read_ply(ply("ply\nformat text 1.0\n")), Exit::data, at(path, 2), "'text'");
  }
  SECTION("unknown type") {
    REQUIRE_ERROR(morphcl::read_ply(ply("ply\nformat ascii 1.0\nelement vertex 1\nproperty float33 x\n")), Exit::data,
                  at(path, 4), "'float33'");
  }
  SECTION("float list count") {
    REQUIRE_ERROR(morphcl::read_ply(ply("ply\nformat ascii 1.0\n" + vertex +
                                        "element face 1\nproperty list float int vertex_indices\n")),
                  Exit::data, at(path, 8), "integer");
  }
  SECTION("property without element") {
    REQUIRE_ERROR(morphcl::read_ply(ply("ply\nformat ascii 1.0\nproperty float x\n")), Exit::data, at(path, 3),
                  "before any");
  }
  SECTION("bad element count") {
    REQUIRE_ERROR(morphcl::read_ply(ply("ply\nformat ascii 1.0\nelement vertex -3\n")), Exit::data, at(path, 3),
                  "'-3'");
  }
  SECTION("unknown keyword") {
    REQUIRE_ERROR(morphcl::read_ply(ply("ply\nformat ascii 1.0\nvertex 3\n")), Exit::data, at(path, 3), "'vertex'");
  }
  SECTION("no end_header") {
    REQUIRE_ERROR(morphcl::read_ply(ply("ply\nformat ascii 1.0\n" + vertex)), Exit::data, path, "end_header");
  }
  SECTION("missing z") {
    REQUIRE_ERROR(
        morphcl::read_ply(ply("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n" + face +
                              "end_header\n")),
        Exit::data, path, "no property z");
  }
  SECTION("no corner list") {
    REQUIRE_ERROR(morphcl::read_ply(ply("ply\nformat ascii 1.0\n" + vertex +
                                        "element face 1\nproperty list uchar int corners\nend_header\n")),
                  Exit::data, path, "vertex_indices");
  }
  SECTION("float corner list") {
    REQUIRE_ERROR(morphcl::read_ply(ply("ply\nformat ascii 1.0\n" + vertex +
                                        "element face 1\nproperty list uchar float vertex_indices\nend_header\n")),
                  Exit::data, path, "integer");
  }
  SECTION("no faces") {
    REQUIRE_ERROR(morphcl::read_ply(ply("ply\nformat ascii 1.0\n" + vertex + "end_header\n0 0 0\n")), Exit::data, path,
                  "no faces");
  }
  SECTION("no vertices") {
    REQUIRE_ERROR(morphcl::read_ply(ply("ply\nformat ascii 1.0\n" + face + "end_header\n3 0 0 0\n")), Exit::data, path,
                  "no vertices");
  }
}

TEST_CASE("ply: ascii data errors name the line", "[io]") {
  TempDir dir;
  const std::string path = dir.file("d.ply");
  const std::string header =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  // Data starts on line 11.
  const auto ply = [&](const std::string& data) { return dir.write("d.ply", header + data); };
  const std::string vertices = "0 0 0 1\n1 0 0 1\n0 1 0 1\n";
  SECTION("valid") { REQUIRE(morphcl::read_ply(ply(vertices + "3 0 1 2\n")).n_faces() == 1); }
  SECTION("too few values") {
    REQUIRE_ERROR(morphcl::read_ply(ply("0 0 0 1\n1 0 0\n")), Exit::data, at(path, 12), "vertex 1");
  }
  SECTION("too many values") {
    REQUIRE_ERROR(morphcl::read_ply(ply("0 0 0 1 5\n")), Exit::data, at(path, 11), "found 5");
  }
  SECTION("malformed") {
    REQUIRE_ERROR(morphcl::read_ply(ply("0 0 0 1\n1 0x 0 1\n")), Exit::data, at(path, 12), "'0x'");
  }
  SECTION("nan") { REQUIRE_ERROR(morphcl::read_ply(ply("0 0 0 1\n1 0 nan 1\n")), Exit::data, at(path, 12), "finite"); }
  SECTION("integer out of range") {
    REQUIRE_ERROR(morphcl::read_ply(ply("0 0 0 300\n")), Exit::data, at(path, 11), "'300'");
  }
  SECTION("index out of range") {
    REQUIRE_ERROR(morphcl::read_ply(ply(vertices + "3 0 1 3\n")), Exit::data, at(path, 14), "out of range");
  }
  SECTION("two corners") {
    REQUIRE_ERROR(morphcl::read_ply(ply(vertices + "2 0 1\n")), Exit::data, at(path, 14), "at least 3");
  }
  SECTION("list shorter than its count") {
    REQUIRE_ERROR(morphcl::read_ply(ply(vertices + "4 0 1 2\n")), Exit::data, at(path, 14), "ends before");
  }
  SECTION("file ends early") {
    REQUIRE_ERROR(morphcl::read_ply(ply(vertices)), Exit::data, at(path, 13), "0 of 1 face");
  }
  SECTION("content after the data") {
    REQUIRE_ERROR(morphcl::read_ply(ply(vertices + "3 0 1 2\n3 0 1 2\n")), Exit::data, at(path, 15),
                  "after the last element");
  }
}

TEST_CASE("ply: binary value errors give the byte offset", "[io]") {
  REQUIRE(little_endian_host());
  TempDir dir;
  const Mesh mesh;
  const std::string path = dir.file("v.ply");
  const std::size_t vertex_row = 4 + 4 + 1 + 4;  // x y red z
  SECTION("nan") {
    auto elements = mesh_elements(mesh);
    elements[0].rows[2][1] = {std::numeric_limits<double>::quiet_NaN()};
    const std::string text = ply_file(true, elements);
    const std::size_t byte = header_size(text) + 2 * vertex_row + 4;
    REQUIRE_ERROR(morphcl::read_ply(dir.write("v.ply", text)), Exit::data,
                  path + ": byte " + std::to_string(byte) + ":", "vertex 2", "nan");
  }
  SECTION("inf") {
    auto elements = mesh_elements(mesh);
    elements[0].rows[0][3] = {std::numeric_limits<double>::infinity()};
    const std::string text = ply_file(true, elements);
    const std::size_t byte = header_size(text) + 9;
    REQUIRE_ERROR(morphcl::read_ply(dir.write("v.ply", text)), Exit::data,
                  path + ": byte " + std::to_string(byte) + ":", "inf");
  }
  SECTION("index out of range") {
    auto elements = mesh_elements(mesh);
    elements[2].rows[1][1] = {0, 1, 5};
    REQUIRE_ERROR(morphcl::read_ply(dir.write("v.ply", ply_file(true, elements))), Exit::data, path + ": byte ",
                  "face 1", "out of range");
  }
  SECTION("negative index") {
    auto elements = mesh_elements(mesh);
    elements[2].rows[0][1] = {0, -1, 2};
    REQUIRE_ERROR(morphcl::read_ply(dir.write("v.ply", ply_file(true, elements))), Exit::data, path + ": byte ",
                  "face 0", "out of range");
  }
  SECTION("two corners") {
    auto elements = mesh_elements(mesh);
    elements[2].rows[4][1] = {0, 1};
    REQUIRE_ERROR(morphcl::read_ply(dir.write("v.ply", ply_file(true, elements))), Exit::data, path + ": byte ",
                  "face 4", "at least 3");
  }
  SECTION("bytes after the data") {
    const std::string text = ply_file(true, mesh_elements(mesh)) + "\n";
    REQUIRE_ERROR(morphcl::read_ply(dir.write("v.ply", text)), Exit::data,
                  path + ": byte " + std::to_string(text.size() - 1) + ":", "1 bytes");
  }
}

TEST_CASE("ply: truncated binary data is an error at every offset", "[io]") {
  REQUIRE(little_endian_host());
  TempDir dir;
  const Mesh mesh;
  const std::string text = ply_file(true, mesh_elements(mesh));
  const std::string path = dir.file("cut.ply");
  const std::size_t data_start = header_size(text);
  for (std::size_t cut = 0; cut < text.size(); ++cut) {
    INFO("cut at byte " << cut << " of " << text.size());
    dir.write("cut.ply", text.substr(0, cut));
    if (cut >= data_start) {
      REQUIRE_ERROR(morphcl::read_ply(path), Exit::data, path + ": byte ", "ends in");
    } else {
      REQUIRE_ERROR(morphcl::read_ply(path), Exit::data, path);
    }
  }
  // Cut inside the y of vertex 2: the message says where and what.
  const std::size_t vertex_row = 4 + 4 + 1 + 4;
  const std::size_t y = data_start + 2 * vertex_row + 4;
  dir.write("cut.ply", text.substr(0, y + 2));
  REQUIRE_ERROR(morphcl::read_ply(path), Exit::data, path + ": byte " + std::to_string(y) + ":", "vertex 2 of 5",
                "property y", "needs 4 more bytes, 2 left");
  // Cut inside the skipped "material" element (fixed size) and the skipped "edge" element (lists).
  const std::size_t material = data_start + 5 * vertex_row;
  dir.write("cut.ply", text.substr(0, material + 7));
  REQUIRE_ERROR(morphcl::read_ply(path), Exit::data, path + ": byte " + std::to_string(material + 6) + ":",
                "material 1 of 2");
  dir.write("cut.ply", text.substr(0, text.size() - 2));
  REQUIRE_ERROR(morphcl::read_ply(path), Exit::data, path + ": byte ", "edge 1 of 2");
}

// ================================================================================================ polygon

TEST_CASE("polygon: one x y pair per line, comments and blank lines ignored", "[io]") {
  TempDir dir;
  const std::string path = dir.write("p.xy", "# a triangle and a bit\n\n0 0\n  1.5\t-2 # right\n\r\n0 1\n-1e-2 +3\n");
  const Shape shape = morphcl::read_polygon(path);
  REQUIRE(shape.is_polygon());
  REQUIRE(shape.n_faces() == 0);
  Eigen::MatrixXd expected(4, 2);
  expected << 0, 0, 1.5, -2, 0, 1, -1e-2, 3;
  REQUIRE(shape.V == expected);
}

TEST_CASE("polygon: bad lines are reported with the line", "[io]") {
  TempDir dir;
  const std::string path = dir.file("bad.txt");
  const auto txt = [&](const std::string& text) { return dir.write("bad.txt", text); };
  SECTION("three numbers") {
    REQUIRE_ERROR(morphcl::read_polygon(txt("0 0\n1 0 0\n0 1\n")), Exit::data, at(path, 2), "found 3");
  }
  SECTION("one number") {
    REQUIRE_ERROR(morphcl::read_polygon(txt("0 0\n1 0\n\n0\n")), Exit::data, at(path, 4), "found 1");
  }
  SECTION("nan") { REQUIRE_ERROR(morphcl::read_polygon(txt("0 0\n1 nan\n0 1\n")), Exit::data, at(path, 2), "finite"); }
  SECTION("malformed") {
    REQUIRE_ERROR(morphcl::read_polygon(txt("0 0\n1 0\n0 1..\n")), Exit::data, at(path, 3), "'1..'");
  }
  SECTION("two vertices") {
    REQUIRE_ERROR(morphcl::read_polygon(txt("0 0\n1 0\n")), Exit::data, path, "at least 3", "found 2");
  }
  SECTION("empty") { REQUIRE_ERROR(morphcl::read_polygon(txt("")), Exit::data, path, "empty"); }
  SECTION("comments only") { REQUIRE_ERROR(morphcl::read_polygon(txt("# x y\n")), Exit::data, path, "no vertices"); }
}

// ================================================================================================ dispatch

TEST_CASE("read_shape: dispatches on the extension, case-insensitively", "[io]") {
  REQUIRE(little_endian_host());
  TempDir dir;
  const Mesh mesh;
  require_same_mesh(morphcl::read_shape(dir.write("a.OBJ", mesh.obj())), mesh);
  require_same_mesh(morphcl::read_shape(dir.write("a.Off", mesh.off())), mesh);
  require_same_mesh(morphcl::read_shape(dir.write("a.ply", ply_file(true, mesh_elements(mesh)))), mesh);
  REQUIRE(morphcl::read_shape(dir.write("a.XY", "0 0\n1 0\n0 1\n")).is_polygon());
  REQUIRE(morphcl::read_shape(dir.write("a.txt", "0 0\n1 0\n0 1\n")).n_vertices() == 3);
  REQUIRE_ERROR(morphcl::read_shape(dir.write("a.stl", "solid")), Exit::usage, "a.stl", ".stl",
                ".obj, .off, .ply, .txt or .xy");
  REQUIRE_ERROR(morphcl::read_shape(dir.write("noext", "")), Exit::usage, "noext", "no extension");
  const std::string missing = dir.file("missing.obj");
  REQUIRE_ERROR(morphcl::read_shape(missing), Exit::no_input, "cannot open " + missing + ": No such file or directory");
  REQUIRE_ERROR(morphcl::read_mask(missing, 3), Exit::no_input, "cannot open " + missing);
  REQUIRE_ERROR(morphcl::read_weights(missing, 3), Exit::no_input, "cannot open " + missing);
  fs::create_directory(dir.file("folder.obj"));
  REQUIRE_ERROR(morphcl::read_shape(dir.file("folder.obj")), Exit::no_input, "folder.obj");
}

TEST_CASE("check_correspondence: names the shape and what differs", "[io]") {
  const Mesh mesh;
  const Shape a = mesh.shape("a.obj");
  Shape b = mesh.shape("b.obj");
  b.V *= 2.0;
  REQUIRE_NOTHROW(morphcl::check_correspondence({a, b, a}));
  REQUIRE_NOTHROW(morphcl::check_correspondence({a}));
  REQUIRE_NOTHROW(morphcl::check_correspondence({}));
  SECTION("vertex count") {
    b.V.conservativeResize(4, 3);
    REQUIRE_ERROR(morphcl::check_correspondence({a, a, b}), Exit::data, "b.obj: has 4 vertices, a.obj has 5");
  }
  SECTION("dimension") {
    b.V.conservativeResize(5, 2);
    REQUIRE_ERROR(morphcl::check_correspondence({a, b}), Exit::data, "b.obj: has dimension 2, a.obj has dimension 3");
  }
  SECTION("face count") {
    b.F.conservativeResize(5, 3);
    REQUIRE_ERROR(morphcl::check_correspondence({a, b}), Exit::data, "b.obj: has 5 faces, a.obj has 6");
  }
  SECTION("a face") {
    b.F(4, 2) = 3;
    REQUIRE_ERROR(morphcl::check_correspondence({a, b}), Exit::data,
                  "b.obj: face 4 is (2 3 3), a.obj's face 4 is (2 3 4)");
  }
}

// ================================================================================================ masks, weights

TEST_CASE("mask: exactly one value in [0, 1] per vertex", "[io]") {
  TempDir dir;
  const std::string path = dir.file("m.txt");
  const auto mask = [&](const std::string& text) { return dir.write("m.txt", text); };
  SECTION("valid") {
    const Eigen::VectorXd values = morphcl::read_mask(mask("# mask\n0\n\n0.25 # a quarter\n1\n"), 3);
    REQUIRE(values == Eigen::Vector3d(0, 0.25, 1));
  }
  SECTION("too few") {
    REQUIRE_ERROR(morphcl::read_mask(mask("0\n1\n"), 3), Exit::data, path + ": found 2 mask values, expected 3");
  }
  SECTION("too many") {
    REQUIRE_ERROR(morphcl::read_mask(mask("0\n1\n# c\n0.5\n1\n"), 3), Exit::data, at(path, 5), "too many",
                  "expected 3");
  }
  SECTION("above 1") {
    REQUIRE_ERROR(morphcl::read_mask(mask("0\n1.5\n1\n"), 3), Exit::data, at(path, 2), "outside [0, 1]");
  }
  SECTION("below 0") {
    REQUIRE_ERROR(morphcl::read_mask(mask("0\n1\n-0.1\n"), 3), Exit::data, at(path, 3), "outside [0, 1]");
  }
  SECTION("nan") { REQUIRE_ERROR(morphcl::read_mask(mask("0\nnan\n1\n"), 3), Exit::data, at(path, 2), "finite"); }
  SECTION("two per line") {
    REQUIRE_ERROR(morphcl::read_mask(mask("0 1\n1\n"), 3), Exit::data, at(path, 1), "one mask value per line");
  }
  SECTION("malformed") {
    REQUIRE_ERROR(morphcl::read_mask(mask("0\nhalf\n1\n"), 3), Exit::data, at(path, 2), "'half'");
  }
}

TEST_CASE("weights: rows of one finite number per shape", "[io]") {
  TempDir dir;
  const std::string path = dir.file("w.txt");
  const auto weights = [&](const std::string& text) { return dir.write("w.txt", text); };
  SECTION("valid") {
    const Eigen::MatrixXd w = morphcl::read_weights(weights("# a b c\n1 0 0\n\n0.5 0.5 0 # half way\n-0.5 1 0.5\n"), 3);
    Eigen::MatrixXd expected(3, 3);
    expected << 1, 0, 0, 0.5, 0.5, 0, -0.5, 1, 0.5;
    REQUIRE(w == expected);
  }
  SECTION("too few columns") {
    REQUIRE_ERROR(morphcl::read_weights(weights("1 0 0\n0.5 0.5\n"), 3), Exit::data, at(path, 2), "expected 3 weights",
                  "found 2");
  }
  SECTION("too many columns") {
    REQUIRE_ERROR(morphcl::read_weights(weights("1 0 0 0\n"), 3), Exit::data, at(path, 1), "expected 3", "found 4");
  }
  SECTION("inf") {
    REQUIRE_ERROR(morphcl::read_weights(weights("1 0\ninf 0\n"), 2), Exit::data, at(path, 2), "finite");
  }
  SECTION("malformed") {
    REQUIRE_ERROR(morphcl::read_weights(weights("1 0\n1 O\n"), 2), Exit::data, at(path, 2), "'O'");
  }
  SECTION("no rows") {
    REQUIRE_ERROR(morphcl::read_weights(weights("# nothing\n"), 2), Exit::data, path, "no weight rows");
  }
  SECTION("empty") { REQUIRE_ERROR(morphcl::read_weights(weights(""), 2), Exit::data, path, "empty"); }
}

// ================================================================================================ fuzz

TEST_CASE("fuzz: mutated PLY, OFF and OBJ files give a valid shape or an Error, never anything else", "[io]") {
  TempDir dir;
  const Mesh mesh;
  const unsigned seed = Catch::rngSeed();
  INFO("seed " << seed << " (rerun with --rng-seed " << seed << ")");
  std::mt19937 random(seed);
  const struct {
    const char* name;
    std::string text;
  } inputs[] = {
      {"a.ply", ply_file(false, mesh_elements(mesh))},
      {"b.ply", ply_file(true, mesh_elements(mesh))},
      {"c.ply", ply_file(true, mesh_elements(mesh, "double", "uint", "ushort"))},
      {"d.off", mesh.off()},
      {"e.obj", mesh.obj()},
  };
  const char interesting[] = {'0', '1', '9', '-', '.', 'e', ' ', '\n', '\r', '#', '/', 'n', '\0', '\x7f', '\xff'};
  int valid = 0;
  int errors = 0;
  for (const auto& input : inputs) {
    for (int iteration = 0; iteration < 400; ++iteration) {
      std::string text = input.text;
      const int n_mutations = 1 + static_cast<int>(random() % 4);
      for (int m = 0; m < n_mutations && !text.empty(); ++m) {
        const std::size_t at_byte = random() % text.size();
        switch (random() % 5) {
          case 0: text[at_byte] = static_cast<char>(random() % 256); break;
          case 1: text[at_byte] = interesting[random() % sizeof interesting]; break;
          case 2: text.insert(at_byte, 1, interesting[random() % sizeof interesting]); break;
          case 3: text.erase(at_byte, 1 + random() % 8); break;
          default: text.resize(at_byte); break;
        }
      }
      INFO(input.name << " iteration " << iteration);
      const std::string path = dir.write(input.name, text);
      try {
        const Shape shape = morphcl::read_shape(path);
        REQUIRE(shape.dim() == 3);
        REQUIRE(shape.n_vertices() > 0);
        REQUIRE(shape.n_faces() > 0);
        REQUIRE(shape.V.allFinite());
        REQUIRE(shape.F.minCoeff() >= 0);
        REQUIRE(shape.F.maxCoeff() < shape.n_vertices());
        ++valid;
      } catch (const Error& error) {
        REQUIRE(error.code() == Exit::data);
        REQUIRE(std::string(error.what()).find(path) == 0);
        ++errors;
      }
    }
  }
  CHECK(valid > 0);
  CHECK(errors > 0);
}

// ================================================================================================ output names

TEST_CASE("output: frame files are numbered from 1 with 4 digits", "[io]") {
  TempDir dir;
  const Shape shape = Mesh().shape("pyramid.obj");
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("frames"), "", "pyramid", shape, 9999);
  REQUIRE(spec.format == FrameFormat::obj);
  CHECK(morphcl::frame_path(spec, 0) == (dir.path() / "frames" / "pyramid.0001.obj").string());
  CHECK(morphcl::frame_path(spec, 9998) == (dir.path() / "frames" / "pyramid.9999.obj").string());
  const morphcl::OutputSpec named = morphcl::make_output_spec(dir.file("out.ply"), "", "ignored", shape, 10);
  REQUIRE(named.format == FrameFormat::ply);
  CHECK(morphcl::frame_path(named, 0) == dir.file("out.0001.ply"));
  CHECK(morphcl::frame_path(named, 9) == dir.file("out.0010.ply"));
}

TEST_CASE("output: 10000 frames or more get wider numbers", "[io]") {
  const Shape shape = Mesh().shape("pyramid.obj");
  CHECK(morphcl::frame_path(morphcl::make_output_spec("m.obj", "", "", shape, 10000), 0) == "m.00001.obj");
  CHECK(morphcl::frame_path(morphcl::make_output_spec("m.obj", "", "", shape, 10000), 9999) == "m.10000.obj");
  CHECK(morphcl::frame_path(morphcl::make_output_spec("m.obj", "", "", shape, 123456), 41) == "m.000042.obj");
  CHECK(morphcl::frame_path(morphcl::make_output_spec("m.off", "", "", shape, 1), 0) == "m.0001.off");
  CHECK(morphcl::frame_path(morphcl::make_output_spec("m.OFF", "", "", shape, 1), 0) == "m.0001.OFF");
}

TEST_CASE("output: printf patterns need exactly one integer conversion", "[io]") {
  const Shape shape = Mesh().shape("pyramid.obj");
  const auto pattern = [&](const std::string& output) { return morphcl::make_output_spec(output, "", "", shape, 100); };
  CHECK(morphcl::frame_path(pattern("f_%03d.obj"), 4) == "f_005.obj");
  CHECK(morphcl::frame_path(pattern("f_%d.ply"), 99) == "f_100.ply");
  CHECK(morphcl::frame_path(pattern("100%%_%i.off"), 0) == "100%_1.off");
  CHECK(pattern("f_%d.ply").format == FrameFormat::ply);
  CHECK(pattern("f_%d").format == FrameFormat::obj);
  for (const char* bad : {"f_%d_%d.obj", "f_%s.obj", "f_%q.obj", "f_%%.obj", "f.obj%", "f_%*d.obj", "f_%ld.obj",
                          "f_%f.obj", "f_%99999d.obj"}) {
    INFO(bad);
    REQUIRE_ERROR(pattern(bad), Exit::usage, "bad output pattern", bad);
  }
  REQUIRE_ERROR(pattern("f_%d.npy"), Exit::usage, "single file");
}

TEST_CASE("output: a directory is created, with its parents", "[io]") {
  TempDir dir;
  const Shape mesh = Mesh().shape("pyramid.obj");
  const std::string target = dir.file("a/b/c");
  const morphcl::OutputSpec spec = morphcl::make_output_spec(target, "off", "my%shape", mesh, 3);
  REQUIRE(fs::is_directory(target));
  REQUIRE(spec.format == FrameFormat::off);
  CHECK(morphcl::frame_path(spec, 2) == (fs::path(target) / "my%shape.0003.off").string());
  const morphcl::OutputSpec npy = morphcl::make_output_spec(target, "npy", "s", mesh, 3);
  CHECK(morphcl::frame_path(npy, 2) == (fs::path(target) / "s.npy").string());
  const std::string file = dir.write("plain", "x");
  REQUIRE_ERROR(morphcl::make_output_spec(file, "", "s", mesh, 3), Exit::cant_create,
                "cannot create directory " + file);
  REQUIRE_ERROR(morphcl::make_output_spec(file + "/sub", "", "s", mesh, 3), Exit::cant_create, file + "/sub");
}

TEST_CASE("output: the format follows the option, the name or the shape", "[io]") {
  TempDir dir;
  const Shape mesh = Mesh().shape("pyramid.obj");
  Shape polygon;
  polygon.V = Eigen::MatrixXd::Random(4, 2);
  polygon.F.resize(0, 3);
  polygon.source = "square.xy";
  CHECK(morphcl::make_output_spec(dir.file("p"), "", "s", polygon, 2).format == FrameFormat::polygon);
  CHECK(morphcl::frame_path(morphcl::make_output_spec(dir.file("p"), "", "s", polygon, 2), 0) ==
        (dir.path() / "p" / "s.0001.txt").string());
  CHECK(morphcl::make_output_spec(dir.file("m"), "", "s", mesh, 2).format == FrameFormat::obj);
  CHECK(morphcl::make_output_spec("x.XY", "", "s", polygon, 2).format == FrameFormat::polygon);
  const morphcl::OutputSpec npy = morphcl::make_output_spec("x.npy", "", "s", polygon, 2);
  CHECK(npy.format == FrameFormat::npy);
  CHECK(morphcl::frame_path(npy, 1) == "x.npy");
  CHECK(morphcl::make_output_spec("x.npy", "NPY", "s", mesh, 2).format == FrameFormat::npy);
  REQUIRE_ERROR(morphcl::make_output_spec("x.obj", "ply", "s", mesh, 2), Exit::usage, "x.obj", "ply");
  REQUIRE_ERROR(morphcl::make_output_spec("x.obj", "", "s", polygon, 2), Exit::usage, "square.xy", "polygon", "obj");
  REQUIRE_ERROR(morphcl::make_output_spec(dir.file("d"), "off", "s", polygon, 2), Exit::usage, "polygon");
  REQUIRE_ERROR(morphcl::make_output_spec("x.txt", "", "s", mesh, 2), Exit::usage, "pyramid.obj", "mesh", "txt");
  REQUIRE_ERROR(morphcl::make_output_spec("x", "stl", "s", mesh, 2), Exit::usage, "'stl'",
                "obj, ply, off, txt, svg, npy, pc2, mdd, glb or usda");
  REQUIRE_ERROR(morphcl::make_output_spec("", "", "s", mesh, 2), Exit::usage, "empty");

  CHECK(morphcl::parse_frame_format("obj") == FrameFormat::obj);
  CHECK(morphcl::parse_frame_format("ply") == FrameFormat::ply);
  CHECK(morphcl::parse_frame_format("off") == FrameFormat::off);
  CHECK(morphcl::parse_frame_format("txt") == FrameFormat::polygon);
  CHECK(morphcl::parse_frame_format("npy") == FrameFormat::npy);
  REQUIRE_ERROR(morphcl::parse_frame_format("xyz"), Exit::usage, "'xyz'");
  CHECK(morphcl::frame_format_from_path("a/b.c/frame.PLY", FrameFormat::obj) == FrameFormat::ply);
  CHECK(morphcl::frame_format_from_path("a/b.off/frame", FrameFormat::npy) == FrameFormat::npy);
  CHECK(morphcl::frame_format_from_path("s.xy", FrameFormat::obj) == FrameFormat::polygon);
  for (const FrameFormat format : {FrameFormat::obj, FrameFormat::ply, FrameFormat::off, FrameFormat::polygon,
                                   FrameFormat::npy, FrameFormat::svg}) {
    CHECK(morphcl::parse_frame_format(morphcl::extension_of(format)) == format);
  }
  CHECK(std::string(morphcl::extension_of(FrameFormat::polygon)) == "txt");
}

// ================================================================================================ writer

namespace {

/// Frames of a shape that move every vertex by amounts with many significant digits.
template <typename T>
std::vector<T> moving_frames(const Shape& shape, int n_frames) {
  std::vector<T> values;
  for (int f = 0; f < n_frames; ++f) {
    for (int i = 0; i < shape.n_vertices(); ++i) {
      for (int c = 0; c < shape.dim(); ++c) {
        values.push_back(static_cast<T>(shape.V(i, c) + std::sin(1.0 + f * 0.7 + i * 0.3 + c) / 3.0));
      }
    }
  }
  return values;
}

/// Feeds the frames to the writer in blocks of `block_size` frames.
template <typename T>
void write_in_blocks(morphcl::FrameWriter& writer, const std::vector<T>& values, const Shape& shape, int n_frames,
                     int block_size, int stop_after = -1) {
  const std::size_t per_frame = static_cast<std::size_t>(shape.n_vertices()) * shape.dim();
  for (int first = 0; first < n_frames; first += block_size) {
    if (stop_after >= 0 && first >= stop_after) return;
    morphcl::FrameBlock block;
    block.first_frame = first;
    block.n_frames = std::min(block_size, n_frames - first);
    block.n_vertices = shape.n_vertices();
    block.dim = shape.dim();
    const T* data = values.data() + static_cast<std::size_t>(first) * per_frame;
    if constexpr (std::is_same_v<T, float>) {
      block.f32 = data;
    } else {
      block.f64 = data;
    }
    writer.write(block);
  }
}

bool no_part_files(const TempDir& dir) {
  for (const std::string& name : dir.list()) {
    if (name.find(".part") != std::string::npos) return false;
  }
  return true;
}

/// The files of `dir` whose names start with `stem` + ".part-": the temporaries of that output.
std::vector<std::string> parts_of(const TempDir& dir, const std::string& stem) {
  std::vector<std::string> found;
  for (const std::string& name : dir.list())
    if (name.rfind(stem + ".part-", 0) == 0) found.push_back(name);
  return found;
}

template <typename T>
void check_round_trip(const std::string& format, const Shape& shape) {
  TempDir dir;
  constexpr int n_frames = 5;
  const std::vector<T> values = moving_frames<T>(shape, n_frames);
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("out"), format, "s", shape, n_frames);
  std::vector<std::string> paths;
  {
    morphcl::FrameWriter writer(spec, shape, n_frames);
    write_in_blocks(writer, values, shape, n_frames, 2);
    paths = writer.finish();
  }
  REQUIRE(paths.size() == static_cast<std::size_t>(n_frames));
  REQUIRE(no_part_files(dir));
  REQUIRE(dir.list().size() == static_cast<std::size_t>(n_frames));
  for (int f = 0; f < n_frames; ++f) {
    INFO("frame " << f << " in " << paths[static_cast<std::size_t>(f)]);
    REQUIRE(paths[static_cast<std::size_t>(f)] == morphcl::frame_path(spec, f));
    const Shape back = morphcl::read_shape(paths[static_cast<std::size_t>(f)]);
    REQUIRE(back.dim() == shape.dim());
    REQUIRE(back.n_vertices() == shape.n_vertices());
    REQUIRE(back.F == shape.F);
    for (int i = 0; i < shape.n_vertices(); ++i) {
      for (int c = 0; c < shape.dim(); ++c) {
        const T expected = values[(static_cast<std::size_t>(f) * shape.n_vertices() + i) * shape.dim() + c];
        REQUIRE(static_cast<T>(back.V(i, c)) == expected);
      }
    }
  }
}

Shape test_polygon() {
  Shape polygon;
  polygon.V.resize(5, 2);
  polygon.V << 0, 0, 2, 0, 2.5, 1, 1, 2, -0.5, 1;
  polygon.F.resize(0, 3);
  polygon.source = "pentagon.xy";
  return polygon;
}

std::string npy_dict(const std::string& bytes) {
  REQUIRE(bytes.size() >= 10);
  const std::size_t length =
      static_cast<unsigned char>(bytes[8]) | static_cast<std::size_t>(static_cast<unsigned char>(bytes[9])) << 8;
  REQUIRE(bytes.size() >= 10 + length);
  return bytes.substr(10, length);
}

/// python3 with numpy, if there is one: $MORPHCL_PYTHON first, then python3 on the PATH.
std::string python_with_numpy() {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("MORPHCL_PYTHON")) candidates.emplace_back(env);
  candidates.emplace_back("python3");
  for (const std::string& python : candidates) {
    if (std::system((python + " -c \"import numpy\" > /dev/null 2>&1").c_str()) == 0) return python;
  }
  return "";
}

template <typename T>
void check_npy(const Shape& shape) {
  TempDir dir;
  constexpr int n_frames = 7;
  const std::vector<T> values = moving_frames<T>(shape, n_frames);
  const std::string path = dir.file("frames.npy");
  const morphcl::OutputSpec spec = morphcl::make_output_spec(path, "", "s", shape, n_frames);
  REQUIRE(spec.format == FrameFormat::npy);
  {
    morphcl::FrameWriter writer(spec, shape, n_frames);
    write_in_blocks(writer, values, shape, n_frames, 3);
    REQUIRE(parts_of(dir, "frames.npy").size() == 1);
    REQUIRE_FALSE(fs::exists(path));
    REQUIRE(writer.finish() == std::vector<std::string>{path});
  }
  REQUIRE(dir.list() == std::vector<std::string>{"frames.npy"});

  const std::string bytes = read_bytes(path);
  REQUIRE(bytes.compare(0, 8, std::string("\x93NUMPY\x01\x00", 8)) == 0);
  const std::string dict = npy_dict(bytes);
  const std::string descr = std::is_same_v<T, float> ? "<f4" : "<f8";
  const std::string shape_text = "(" + std::to_string(n_frames) + ", " + std::to_string(shape.n_vertices()) + ", " +
                                 std::to_string(shape.dim()) + ")";
  REQUIRE(dict.substr(0, dict.find('}') + 1) ==
          "{'descr': '" + descr + "', 'fortran_order': False, 'shape': " + shape_text + ", }");
  REQUIRE(dict.back() == '\n');
  REQUIRE(dict.find_first_not_of(' ', dict.find('}') + 1) == dict.size() - 1);
  REQUIRE((10 + dict.size()) % 64 == 0);
  REQUIRE(bytes.size() == 10 + dict.size() + values.size() * sizeof(T));
  std::vector<T> data(values.size());
  std::memcpy(data.data(), bytes.data() + 10 + dict.size(), values.size() * sizeof(T));
  REQUIRE(data == values);

  const std::string python = python_with_numpy();
  if (python.empty()) {
    morphcl_test::skip("python3 with numpy not found (set MORPHCL_PYTHON to one): numpy.load is not checked");
    return;
  }
  const std::string script = dir.write("load.py",
                                       "import sys, numpy\n"
                                       "a = numpy.load(sys.argv[1])\n"
                                       "with open(sys.argv[2], 'w') as out:\n"
                                       "    out.write(a.dtype.str + '\\n')\n"
                                       "    out.write(' '.join(str(n) for n in a.shape) + '\\n')\n"
                                       "    for x in a.ravel(): out.write(repr(float(x)) + '\\n')\n");
  const std::string result = dir.file("result.txt");
  REQUIRE(std::system((python + " " + script + " " + path + " " + result).c_str()) == 0);
  std::istringstream lines(read_bytes(result));
  std::string dtype;
  int frames = 0;
  int vertices = 0;
  int dim = 0;
  lines >> dtype >> frames >> vertices >> dim;
  CHECK(dtype == descr);
  CHECK(frames == n_frames);
  CHECK(vertices == shape.n_vertices());
  CHECK(dim == shape.dim());
  for (const T expected : values) {
    std::string token;
    REQUIRE(lines >> token);
    double value = 0.0;
    REQUIRE(std::from_chars(token.data(), token.data() + token.size(), value).ec == std::errc());
    REQUIRE(value == static_cast<double>(expected));
  }
}

}  // namespace

TEST_CASE("writer: every format round-trips through our readers", "[io]") {
  const Shape mesh = Mesh().shape("pyramid.obj");
  for (const char* format : {"obj", "off", "ply"}) {
    INFO("format " << format);
    check_round_trip<float>(format, mesh);
    check_round_trip<double>(format, mesh);
  }
  check_round_trip<float>("txt", test_polygon());
  check_round_trip<double>("txt", test_polygon());
}

TEST_CASE("writer: NPY files have the header and data numpy expects", "[io]") {
  REQUIRE(little_endian_host());
  check_npy<float>(Mesh().shape("pyramid.obj"));
  check_npy<double>(Mesh().shape("pyramid.obj"));
  check_npy<double>(test_polygon());
}

TEST_CASE("writer: each frame file is final as soon as it is written, under the run's claim", "[io]") {
  TempDir dir;
  const Shape mesh = Mesh().shape("pyramid.obj");
  const std::vector<double> values = moving_frames<double>(mesh, 3);
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("f.obj"), "", "", mesh, 3);
  morphcl::FrameWriter writer(spec, mesh, 3);
  REQUIRE(dir.list() == std::vector<std::string>{".f.%04d.obj.lock"});
  write_in_blocks(writer, values, mesh, 3, 1, 2);
  REQUIRE(dir.list() == std::vector<std::string>{".f.%04d.obj.lock", "f.0001.obj", "f.0002.obj"});
  // A second writer of the same output (another run) is refused while this one holds it.
  REQUIRE_ERROR(morphcl::FrameWriter(spec, mesh, 3), Exit::cant_create, "being written by another morphcl run");
  morphcl::FrameBlock last;
  last.first_frame = 2;
  last.n_frames = 1;
  last.n_vertices = mesh.n_vertices();
  last.dim = 3;
  last.f64 = values.data() + 2 * static_cast<std::size_t>(mesh.n_vertices()) * 3;
  writer.write(last);
  const std::vector<std::string> paths = writer.finish();
  REQUIRE(paths == std::vector<std::string>{dir.file("f.0001.obj"), dir.file("f.0002.obj"), dir.file("f.0003.obj")});
  REQUIRE(dir.list() == std::vector<std::string>{"f.0001.obj", "f.0002.obj", "f.0003.obj"});
  const std::string obj = read_bytes(paths[0]);
  CHECK(obj.compare(0, 2, "v ") == 0);
  CHECK(obj.find("\nf 1 4 3\n") != std::string::npos);
}

namespace {

/// While alive, the process may write files of at most `bytes`: past that, write(2) fails with EFBIG, as it fails
/// with ENOSPC on a full disk (SIGXFSZ ignored, so the call returns the error instead of the signal ending us).
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    REQUIRE(getrlimit(RLIMIT_FSIZE, &saved_) == 0);
    previous_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit limit = saved_;
    limit.rlim_cur = std::min(bytes, saved_.rlim_max);
    REQUIRE(setrlimit(RLIMIT_FSIZE, &limit) == 0);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, previous_);
  }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

 private:
  rlimit saved_{};
  void (*previous_)(int) = SIG_DFL;
};

}  // namespace

TEST_CASE("writer: a write that fails mid-file names the file and the reason, and leaves nothing behind", "[io]") {
  const Shape sphere = morphcl::icosphere(4);  // 2562 vertices: 30 KiB a float frame, about 90 KiB as OBJ text
  constexpr int n_frames = 8;
  const std::vector<float> values = moving_frames<float>(sphere, n_frames);
  for (const char* name : {"f.npy", "f.pc2", "f.mdd", "f.%04d.obj", "f.%04d.ply"}) {
    INFO(name);
    TempDir dir;
    const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file(name), "", "f", sphere, n_frames);
    const bool single = morphcl::is_single_file(spec.format);
    {
      morphcl::FrameWriter writer(spec, sphere, n_frames);
      const FileSizeLimit limit(64 * 1024);
      // A single file passes 64 KiB in its third frame, a sequence within its first frame file (OBJ text and
      // PLY's faces make a frame file of about 90 KiB).
      const std::string temporary = single ? dir.file(name) : dir.file("f.0001.");
      const auto write_all = [&] {
        write_in_blocks(writer, values, sphere, n_frames, 2);
        writer.finish();
      };
      REQUIRE_ERROR(write_all(), Exit::io, "cannot write " + temporary, ".part-", std::strerror(EFBIG));
    }
    // A single file is whole or absent; a sequence keeps the frames it finished, and no temporary stays.
    CHECK(no_part_files(dir));
    for (const std::string& left : dir.list()) {
      INFO("left: " << left);
      CHECK(!single);
      CHECK(left.find(".lock") == std::string::npos);
      CHECK(fs::file_size(dir.file(left)) <= 64 * 1024);
    }
  }
}

TEST_CASE("writer: a writer destroyed without finish keeps complete frames and no temporary", "[io]") {
  const Shape mesh = Mesh().shape("pyramid.obj");
  const std::vector<float> values = moving_frames<float>(mesh, 4);
  for (const char* format : {"obj", "ply", "off", "npy"}) {
    INFO("format " << format);
    TempDir dir;
    {
      const morphcl::OutputSpec spec =
          morphcl::make_output_spec(dir.file(std::string("out.") + format), "", "", mesh, 4);
      morphcl::FrameWriter writer(spec, mesh, 4);
      write_in_blocks(writer, values, mesh, 4, 2, 2);
      REQUIRE_FALSE(dir.list().empty());
    }
    if (std::string(format) == "npy") {
      REQUIRE(dir.list().empty());  // a single file is whole or absent
    } else {
      REQUIRE(dir.list() == std::vector<std::string>{std::string("out.0001.") + format, std::string("out.0002.") + format});
    }
  }
}

TEST_CASE("writer: missing frames are an io error", "[io]") {
  TempDir dir;
  const Shape mesh = Mesh().shape("pyramid.obj");
  const std::vector<float> values = moving_frames<float>(mesh, 4);
  SECTION("npy: nothing is kept") {
    const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("out.npy"), "", "", mesh, 4);
    morphcl::FrameWriter writer(spec, mesh, 4);
    write_in_blocks(writer, values, mesh, 4, 2, 2);
    REQUIRE_ERROR(writer.finish(), Exit::io, "out.npy", "2 of 4 frames");
    REQUIRE(dir.list().empty());
  }
  SECTION("a sequence: the complete frames are kept, no .part is left") {
    const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("out.off"), "", "", mesh, 4);
    morphcl::FrameWriter writer(spec, mesh, 4);
    write_in_blocks(writer, values, mesh, 4, 1, 3);
    REQUIRE_ERROR(writer.finish(), Exit::io, "3 of 4 frames");
    REQUIRE(dir.list() == std::vector<std::string>{"out.0001.off", "out.0002.off", "out.0003.off"});
  }
}

TEST_CASE("writer: outputs that cannot be created are cant_create errors", "[io]") {
  TempDir dir;
  const Shape mesh = Mesh().shape("pyramid.obj");
  const std::vector<double> values = moving_frames<double>(mesh, 2);
  const std::string missing = dir.file("missing");
  // The claim (a lock file beside the output) is the first file a writer creates.
  const morphcl::OutputSpec spec = morphcl::make_output_spec(missing + "/f.%02d.ply", "", "", mesh, 2);
  REQUIRE_ERROR(morphcl::FrameWriter(spec, mesh, 2), Exit::cant_create,
                "cannot create the lock file " + missing + "/.f.%02d.ply.lock", "No such file or directory");
  const morphcl::OutputSpec npy = morphcl::make_output_spec(missing + "/f.npy", "", "", mesh, 2);
  REQUIRE_ERROR(morphcl::FrameWriter(npy, mesh, 2), Exit::cant_create, "cannot create the lock file",
                missing + "/f.npy");
  REQUIRE(dir.list().empty());
  (void)values;
}

TEST_CASE("writer: blocks must come in order and fit the topology", "[io]") {
  TempDir dir;
  const Shape mesh = Mesh().shape("pyramid.obj");
  const std::vector<double> values = moving_frames<double>(mesh, 4);
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("o.obj"), "", "", mesh, 4);
  morphcl::FrameWriter writer(spec, mesh, 4);
  morphcl::FrameBlock block;
  block.n_frames = 1;
  block.n_vertices = mesh.n_vertices();
  block.f64 = values.data();
  block.first_frame = 1;
  REQUIRE_ERROR(writer.write(block), Exit::software, "start at frame 0");
  block.first_frame = 0;
  block.n_vertices = 4;
  REQUIRE_ERROR(writer.write(block), Exit::software, "expected 5");
  block.n_vertices = mesh.n_vertices();
  block.n_frames = 5;
  REQUIRE_ERROR(writer.write(block), Exit::software, "of 4");
  Shape polygon = test_polygon();
  REQUIRE_ERROR(morphcl::FrameWriter(spec, polygon, 4), Exit::usage, "polygon");
}

// ================================================================================================ SVG

namespace {

/// The value of attribute `name` of the first `<tag ...>` element of an XML document.
std::string xml_attribute(const std::string& xml, const std::string& tag, const std::string& name) {
  const std::size_t start = xml.find("<" + tag + " ");
  INFO("<" << tag << " " << name << "=...>");
  REQUIRE(start != std::string::npos);
  const std::string element = xml.substr(start, xml.find('>', start) - start);
  const std::size_t at = element.find(" " + name + "=\"");
  REQUIRE(at != std::string::npos);
  const std::size_t value = at + name.size() + 3;
  const std::size_t close = element.find('"', value);
  REQUIRE(close != std::string::npos);
  return element.substr(value, close - value);
}

std::size_t count_of(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (std::size_t at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

/// A whole token as a T (from_chars, so a float is read as a float, not rounded twice).
template <typename T>
T parse_number(std::string_view token) {
  T value{};
  const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
  INFO("the number '" << token << "'");
  REQUIRE(result.ec == std::errc());
  REQUIRE(result.ptr == token.data() + token.size());
  return value;
}

/// What an SVG frame file says: its viewBox, pixel size, stroke width and the polygon's points.
template <typename T>
struct SvgFrame {
  std::array<double, 4> view_box{};  ///< min-x, min-y, width, height
  double width = 0.0;
  double height = 0.0;
  double stroke_width = 0.0;
  std::vector<std::array<T, 2>> points;
};

/// Reads one of our SVG frames, checking that it is a standalone SVG 1.1 document with one unfilled polygon drawn
/// in a group that flips y.
template <typename T>
SvgFrame<T> read_svg(const std::string& path) {
  INFO("SVG file " << path);
  const std::string svg = read_bytes(path);
  const std::string declaration = "<?xml version=\"1.0\" ";
  REQUIRE(svg.compare(0, declaration.size(), declaration) == 0);
  REQUIRE(xml_attribute(svg, "svg", "xmlns") == "http://www.w3.org/2000/svg");
  REQUIRE(xml_attribute(svg, "svg", "version") == "1.1");
  REQUIRE(xml_attribute(svg, "g", "transform") == "scale(1,-1)");
  REQUIRE(count_of(svg, "<polygon ") == 1);
  REQUIRE(count_of(svg, "<") == 6);  // <?xml, <svg, <g, <polygon, </g>, </svg>
  REQUIRE(xml_attribute(svg, "polygon", "fill") == "none");
  REQUIRE(!xml_attribute(svg, "polygon", "stroke").empty());
  REQUIRE(svg.size() >= 7);
  REQUIRE(svg.compare(svg.size() - 7, 7, "</svg>\n") == 0);

  SvgFrame<T> frame;
  std::istringstream box(xml_attribute(svg, "svg", "viewBox"));
  for (double& value : frame.view_box) {
    std::string token;
    REQUIRE(box >> token);
    value = parse_number<double>(token);
  }
  std::string rest;
  REQUIRE_FALSE(box >> rest);
  frame.width = parse_number<double>(xml_attribute(svg, "svg", "width"));
  frame.height = parse_number<double>(xml_attribute(svg, "svg", "height"));
  frame.stroke_width = parse_number<double>(xml_attribute(svg, "polygon", "stroke-width"));
  std::istringstream points(xml_attribute(svg, "polygon", "points"));
  for (std::string token; points >> token;) {
    const std::size_t comma = token.find(',');
    INFO("the point '" << token << "'");
    REQUIRE(comma != std::string::npos);
    const std::string_view pair = token;
    frame.points.push_back({parse_number<T>(pair.substr(0, comma)), parse_number<T>(pair.substr(comma + 1))});
  }
  return frame;
}

/// The viewBox holds every point (y flipped, in double as a renderer computes it), with a margin of about 5% of
/// the larger side of the points' bounding box when that is not empty, and the stroke stays inside the margin.
template <typename T>
void require_fitted_view_box(const SvgFrame<T>& frame) {
  const auto& [min_x, min_y, width, height] = frame.view_box;
  INFO("viewBox " << min_x << ' ' << min_y << ' ' << width << ' ' << height);
  REQUIRE(std::isfinite(min_x));
  REQUIRE(std::isfinite(min_y));
  REQUIRE(width > 0.0);
  REQUIRE(height > 0.0);
  REQUIRE(!frame.points.empty());
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto& point : frame.points) {
    const double x = static_cast<double>(point[0]);
    const double y = -static_cast<double>(point[1]);  // the group flips y
    INFO("point " << x << ", " << -y);
    REQUIRE(min_x <= x);
    REQUIRE(x <= min_x + width);
    REQUIRE(min_y <= y);
    REQUIRE(y <= min_y + height);
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  }
  const double extent = std::max(x1 - x0, y1 - y0);
  REQUIRE(frame.stroke_width > 0.0);
  if (extent > 0.0) {
    const double margin = 0.05 * extent;
    const double slack = 1e-6 * extent + 4 * std::numeric_limits<double>::epsilon() *
                                              std::max({std::abs(x0), std::abs(x1), std::abs(y0), std::abs(y1)});
    CHECK(std::abs((x0 - min_x) - margin) <= slack);
    CHECK(std::abs((min_x + width - x1) - margin) <= slack);
    CHECK(std::abs((y0 - min_y) - margin) <= slack);
    CHECK(std::abs((min_y + height - y1) - margin) <= slack);
    CHECK(frame.stroke_width < margin);
  }
  REQUIRE(frame.width >= 1.0);
  REQUIRE(frame.height >= 1.0);
  const double pixels_per_unit = std::max(frame.width, frame.height) / std::max(width, height);
  CHECK(std::abs(frame.width - width * pixels_per_unit) <= 0.5 + 1e-9);  // the viewBox's aspect, to the pixel
  CHECK(std::abs(frame.height - height * pixels_per_unit) <= 0.5 + 1e-9);
}

/// xmllint finds the file well-formed; without xmllint the test case is skipped (the rest of it still runs).
void check_well_formed(const std::vector<std::string>& paths) {
  if (std::system("xmllint --version > /dev/null 2>&1") != 0) {
    morphcl_test::skip("xmllint not found (Debian: libxml2-utils): the SVG files are not checked with an XML parser");
    return;
  }
  for (const std::string& path : paths) {
    INFO("xmllint --noout " << path);
    CHECK(std::system(("xmllint --noout '" + path + "' > /dev/null 2>&1").c_str()) == 0);
  }
}

template <typename T>
void check_svg_round_trip(const Shape& polygon) {
  TempDir dir;
  constexpr int n_frames = 5;
  const std::vector<T> values = moving_frames<T>(polygon, n_frames);
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("out"), "svg", "s", polygon, n_frames);
  REQUIRE(spec.format == FrameFormat::svg);
  std::vector<std::string> paths;
  {
    morphcl::FrameWriter writer(spec, polygon, n_frames);
    write_in_blocks(writer, values, polygon, n_frames, 2);
    paths = writer.finish();
  }
  REQUIRE(paths.size() == static_cast<std::size_t>(n_frames));
  REQUIRE(no_part_files(dir));
  REQUIRE(dir.list().size() == static_cast<std::size_t>(n_frames));
  for (int f = 0; f < n_frames; ++f) {
    const std::string& path = paths[static_cast<std::size_t>(f)];
    INFO("frame " << f << " in " << path);
    REQUIRE(path == (dir.path() / "out" / ("s.000" + std::to_string(f + 1) + ".svg")).string());
    const SvgFrame<T> frame = read_svg<T>(path);
    REQUIRE(frame.points.size() == static_cast<std::size_t>(polygon.n_vertices()));
    for (int i = 0; i < polygon.n_vertices(); ++i) {
      for (int c = 0; c < 2; ++c) {
        const T expected = values[(static_cast<std::size_t>(f) * polygon.n_vertices() + i) * 2 + c];
        REQUIRE(frame.points[static_cast<std::size_t>(i)][static_cast<std::size_t>(c)] == expected);
      }
    }
    require_fitted_view_box(frame);
  }
  check_well_formed(paths);
}

/// The one frame of `points` (x, y pairs), written as SVG and read back.
template <typename T>
SvgFrame<T> svg_of(const std::vector<T>& points) {
  TempDir dir;
  Shape polygon;
  polygon.V.resize(static_cast<Eigen::Index>(points.size() / 2), 2);
  for (std::size_t k = 0; k < points.size(); ++k) {
    polygon.V(static_cast<Eigen::Index>(k / 2), static_cast<Eigen::Index>(k % 2)) = static_cast<double>(points[k]);
  }
  polygon.F.resize(0, 3);
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("one.svg"), "", "", polygon, 1);
  morphcl::FrameWriter writer(spec, polygon, 1);
  write_in_blocks(writer, points, polygon, 1, 1);
  const std::vector<std::string> paths = writer.finish();
  REQUIRE(paths == std::vector<std::string>{dir.file("one.0001.svg")});
  SvgFrame<T> frame = read_svg<T>(paths[0]);
  REQUIRE(frame.points.size() * 2 == points.size());
  for (std::size_t k = 0; k < points.size(); ++k) REQUIRE(frame.points[k / 2][k % 2] == points[k]);
  check_well_formed(paths);
  return frame;
}

template <typename T>
void check_awkward_view_boxes() {
  const std::vector<std::vector<double>> cases{
      {1e6, -1e6, 1e6 + 1e-3, -1e6, 1e6 + 1e-3, -1e6 + 2e-3},  // far from the origin, small
      {1e-30, 0, 3e-30, 1e-30, -2e-30, 2e-30},                  // tiny
      {-3e30, 1e30, 2e30, -1e30, 0, 4e30},                      // huge
      {0, 0, 1, 0, 2.5, 0},                                     // no height
      {5, 0, 5, 1, 5, -3},                                      // no width
      {3, 4, 3, 4, 3, 4},                                       // one point
      {0, 0, 0, 0, 0, 0},                                       // the origin only
      {-0.1, 0.7, 0.2, 0.3, 1.0 / 3, -2.0 / 3, 0.1, 0.1},       // digits that do not end
      {-1.51, 0, 4.49, 0, 0, 1},                                // min + (max - min) rounds below max
  };
  for (const std::vector<double>& points : cases) {
    std::vector<T> typed;
    for (const double value : points) typed.push_back(static_cast<T>(value));
    INFO("points " << Catch::Detail::stringify(points));
    require_fitted_view_box(svg_of(typed));
  }
}

}  // namespace

TEST_CASE("svg: frames round-trip their points exactly, in float and double", "[io]") {
  check_svg_round_trip<float>(test_polygon());
  check_svg_round_trip<double>(test_polygon());
}

TEST_CASE("svg: the viewBox holds every point with a 5% margin, even for degenerate frames", "[io]") {
  check_awkward_view_boxes<float>();
  check_awkward_view_boxes<double>();
}

TEST_CASE("svg: the stroke width follows the frame's size", "[io]") {
  const std::vector<double> small{0, 0, 2, 0, 2.5, 1, 1, 2, -0.5, 1};
  std::vector<double> large;
  for (const double value : small) large.push_back(value * 1000.0 + 7.0);
  const SvgFrame<double> a = svg_of(small);
  const SvgFrame<double> b = svg_of(large);
  CHECK(b.stroke_width == Approx(a.stroke_width * 1000.0).epsilon(1e-12));
  CHECK(b.view_box[2] == Approx(a.view_box[2] * 1000.0).epsilon(1e-12));
  CHECK(b.view_box[3] == Approx(a.view_box[3] * 1000.0).epsilon(1e-12));
}

TEST_CASE("svg: output names follow the other sequence formats", "[io]") {
  TempDir dir;
  const Shape polygon = test_polygon();
  const auto spec = [&](const std::string& output, const std::string& format, int n_frames = 3) {
    return morphcl::make_output_spec(output, format, "shape", polygon, n_frames);
  };
  CHECK(spec("name.svg", "").format == FrameFormat::svg);
  CHECK(morphcl::frame_path(spec("name.svg", ""), 0) == "name.0001.svg");
  CHECK(morphcl::frame_path(spec("name.svg", "svg"), 2) == "name.0003.svg");
  CHECK(morphcl::frame_path(spec("a/NAME.SVG", "Svg"), 0) == "a/NAME.0001.SVG");
  CHECK(morphcl::frame_path(spec("m.svg", "", 10000), 9999) == "m.10000.svg");
  CHECK(spec("f.%02d.svg", "").format == FrameFormat::svg);
  CHECK(morphcl::frame_path(spec("f.%02d.svg", ""), 0) == "f.01.svg");
  CHECK(morphcl::frame_path(spec("f_%d.svg", "svg"), 11) == "f_12.svg");
  const morphcl::OutputSpec in_dir = spec(dir.file("frames"), "svg");
  CHECK(in_dir.format == FrameFormat::svg);
  CHECK(fs::is_directory(dir.file("frames")));
  CHECK(morphcl::frame_path(in_dir, 0) == (dir.path() / "frames" / "shape.0001.svg").string());
  CHECK(spec(dir.file("frames"), "").format == FrameFormat::polygon);  // txt stays the polygons' default

  CHECK(morphcl::parse_frame_format("svg") == FrameFormat::svg);
  CHECK(morphcl::parse_frame_format("SVG") == FrameFormat::svg);
  CHECK(std::string(morphcl::extension_of(FrameFormat::svg)) == "svg");
  CHECK(morphcl::frame_format_from_path("a/b.npy/frame.Svg", FrameFormat::obj) == FrameFormat::svg);
  CHECK(morphcl::frame_format_from_path("a/b.svg/frame", FrameFormat::polygon) == FrameFormat::polygon);

  REQUIRE_ERROR(spec("x.svg", "txt"), Exit::usage, "x.svg", "svg", "txt");
  REQUIRE_ERROR(spec("x.txt", "svg"), Exit::usage, "x.txt", "svg", "txt");
  REQUIRE_ERROR(spec("f.%d.svg", "npy"), Exit::usage, "svg", "npy");
  REQUIRE_ERROR(spec("f.%d.%d.svg", ""), Exit::usage, "bad output pattern");
}

TEST_CASE("svg: a mesh cannot be written as SVG", "[io]") {
  TempDir dir;
  const Shape mesh = Mesh().shape("pyramid.obj");
  REQUIRE_ERROR(morphcl::make_output_spec("x.svg", "", "s", mesh, 2), Exit::usage, "pyramid.obj", "mesh", "svg");
  REQUIRE_ERROR(morphcl::make_output_spec("x.%d.svg", "", "s", mesh, 2), Exit::usage, "mesh", "svg");
  REQUIRE_ERROR(morphcl::make_output_spec(dir.file("d"), "svg", "s", mesh, 2), Exit::usage, "mesh", "svg");
  CHECK_FALSE(fs::exists(dir.file("d")));
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("p.svg"), "", "s", test_polygon(), 2);
  REQUIRE_ERROR(morphcl::FrameWriter(spec, mesh, 2), Exit::usage, "pyramid.obj", "mesh", "svg");
  REQUIRE_ERROR(morphcl::make_output_spec("x.obj", "", "s", test_polygon(), 2), Exit::usage, "polygon", "svg");
  REQUIRE(dir.list().empty());
}

TEST_CASE("svg: frame files are final as soon as they are written", "[io]") {
  TempDir dir;
  const Shape polygon = test_polygon();
  const std::vector<float> values = moving_frames<float>(polygon, 3);
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("f.svg"), "", "", polygon, 3);
  REQUIRE(spec.format == FrameFormat::svg);
  SECTION("finish returns the complete files") {
    morphcl::FrameWriter writer(spec, polygon, 3);
    write_in_blocks(writer, values, polygon, 3, 1);
    REQUIRE(dir.list() == std::vector<std::string>{".f.%04d.svg.lock", "f.0001.svg", "f.0002.svg", "f.0003.svg"});
    const std::vector<std::string> paths = writer.finish();
    REQUIRE(paths == std::vector<std::string>{dir.file("f.0001.svg"), dir.file("f.0002.svg"), dir.file("f.0003.svg")});
    REQUIRE(dir.list() == std::vector<std::string>{"f.0001.svg", "f.0002.svg", "f.0003.svg"});
    REQUIRE(writer.finish() == paths);
  }
  SECTION("a writer destroyed without finish keeps the complete frames and its claim goes") {
    {
      morphcl::FrameWriter writer(spec, polygon, 3);
      write_in_blocks(writer, values, polygon, 3, 2, 2);
      REQUIRE(dir.list().size() == 3);  // two frames and the claim
    }
    REQUIRE(dir.list() == std::vector<std::string>{"f.0001.svg", "f.0002.svg"});
  }
  SECTION("missing frames: the complete frames are kept, no .part is left") {
    morphcl::FrameWriter writer(spec, polygon, 3);
    write_in_blocks(writer, values, polygon, 3, 1, 2);
    REQUIRE_ERROR(writer.finish(), Exit::io, "2 of 3 frames");
    REQUIRE(dir.list() == std::vector<std::string>{"f.0001.svg", "f.0002.svg"});
    CHECK(read_svg<float>(dir.file("f.0002.svg")).points.size() == static_cast<std::size_t>(polygon.n_vertices()));
  }
  SECTION("a missing folder is a cant_create error for the claim") {
    const std::string missing = dir.file("missing");
    const morphcl::OutputSpec in_missing = morphcl::make_output_spec(missing + "/f.%02d.svg", "", "", polygon, 3);
    REQUIRE_ERROR(morphcl::FrameWriter(in_missing, polygon, 3), Exit::cant_create,
                  "cannot create the lock file " + missing + "/.f.%02d.svg.lock");
    REQUIRE(dir.list().empty());
  }
}

TEST_CASE("obj: vertex weight lines are ignored, even with a joint id beyond int's range", "[io]") {
  TempDir dir;
  // tinyobjloader converts the joint id to int unchecked (undefined behaviour past int's range); read_obj never
  // hands it vw lines, and the error lines after them keep their numbers.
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
