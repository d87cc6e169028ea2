// PLY shapes, ASCII and binary: every property type, skipped elements, header and data errors by line or byte.
#include "test_io_support.hpp"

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
