// VTK XML UnstructuredGrid: ASCII and base64 binary DataArrays read (tetrahedra, else triangles), the reader's
// errors, and frames written as .vtu read back.
#include "test_io_support.hpp"

namespace {

std::string base64(const std::string& bytes) {
  static const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    unsigned word = 0;
    for (std::size_t k = 0; k < 3; ++k)
      word = word << 8 | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    for (std::size_t k = 0; k < 4; ++k) out += k <= n ? digits[(word >> (18 - 6 * k)) & 63] : '=';
  }
  return out;
}

template <typename T>
std::string raw(const std::vector<T>& values) {
  std::string out(values.size() * sizeof(T), '\0');
  std::memcpy(&out[0], values.data(), out.size());
  return out;
}

/// A DataArray element; `body` its content.
std::string array(const std::string& attributes, const std::string& body) {
  return "<DataArray " + attributes + ">" + body + "</DataArray>\n";
}

/// two_tets() with a vertex cell and a triangle cell among the tetrahedra, ASCII, with point and cell data.
std::string vtu_file(const std::string& points_array = "", const std::string& cells = "",
                     const std::string& root_attributes = "byte_order=\"LittleEndian\"",
                     const std::string& piece_attributes = "NumberOfPoints=\"5\" NumberOfCells=\"4\"") {
  const std::string points =
      points_array.empty()
          ? array("type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\"",
                  "\n0 0 0 1 0 0\n 0 1 0\t0 0 1\n1 1 1\n")
          : points_array;
  const std::string cell_arrays =
      cells.empty() ? array("type=\"Int32\" Name=\"connectivity\" format=\"ascii\"", "4 0 1 2 3 1 2 3 1 2 3 4") +
                          array("type=\"Int32\" Name=\"offsets\" format=\"ascii\"", "1 5 8 12") +
                          array("type=\"UInt8\" Name=\"types\" format=\"ascii\"", "1 10 5 10")
                    : cells;
  return "<?xml version=\"1.0\"?>\n<!-- a comment <Piece> -->\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" " +
         root_attributes + ">\n<UnstructuredGrid>\n<Piece " + piece_attributes +
         ">\n<PointData Scalars=\"s\">\n" +
         array("type=\"Float32\" Name=\"s\" format=\"ascii\"", "1 2 3 4 5") + "</PointData>\n<CellData/>\n<Points>\n" +
         points + "</Points>\n<Cells>\n" + cell_arrays + "</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
}

void require_two_tets(const Shape& shape) {
  const Shape expected = two_tets("");
  REQUIRE(shape.is_tet_mesh());
  REQUIRE(shape.V == expected.V);
  REQUIRE(shape.T == expected.T);
  REQUIRE(shape.n_faces() == 0);
}

/// The binary DataArray of `values` (a UInt32 or UInt64 byte count, then the bytes), header and data encoded in one
/// stream or separately.
template <typename T>
std::string binary_array(const std::string& attributes, const std::vector<T>& values, bool header64, bool separate) {
  const std::string data = raw(values);
  const std::string header = header64 ? raw(std::vector<std::uint64_t>{data.size()})
                                      : raw(std::vector<std::uint32_t>{static_cast<std::uint32_t>(data.size())});
  return array(attributes + " format=\"binary\"", separate ? base64(header) + base64(data) : base64(header + data));
}

}  // namespace

TEST_CASE("vtu: ASCII and binary DataArrays, tetrahedra among other cells", "[io]") {
  REQUIRE(little_endian_host());
  TempDir dir;
  SECTION("ascii") { require_two_tets(morphcl::read_shape(dir.write("a.vtu", vtu_file()))); }
  for (const bool header64 : {false, true}) {
    for (const bool separate : {false, true}) {
      DYNAMIC_SECTION("binary, " << (header64 ? "UInt64" : "UInt32") << " header"
                                 << (separate ? ", encoded apart" : "")) {
        const std::string points = binary_array("type=\"Float32\" NumberOfComponents=\"3\"",
                                                std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1},
                                                header64, separate);
        const std::string cells =
            binary_array("type=\"Int64\" Name=\"connectivity\"", std::vector<std::int64_t>{4, 0, 1, 2, 3, 1, 2, 3, 1, 2, 3, 4},
                         header64, separate) +
            binary_array("type=\"Int16\" Name=\"offsets\"", std::vector<std::int16_t>{1, 5, 8, 12}, header64, separate) +
            binary_array("type=\"UInt8\" Name=\"types\"", std::vector<std::uint8_t>{1, 10, 5, 10}, header64, separate);
        const std::string root =
            std::string("byte_order=\"LittleEndian\"") + (header64 ? " header_type=\"UInt64\"" : "");
        require_two_tets(morphcl::read_vtu(dir.write("b.vtu", vtu_file(points, cells, root))));
      }
    }
  }
  SECTION("big-endian binary") {
    std::vector<float> xyz{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
    std::string data = raw(xyz);
    for (std::size_t k = 0; k < data.size(); k += 4) std::reverse(data.begin() + k, data.begin() + k + 4);
    const std::string header("\0\0\0\x3c", 4);  // 60 bytes
    const std::string points =
        array("type=\"Float32\" NumberOfComponents=\"3\" format=\"binary\"", base64(header + data));
    require_two_tets(morphcl::read_vtu(dir.write("c.vtu", vtu_file(points, "", "byte_order=\"BigEndian\""))));
  }
  SECTION("triangles when there are no tetrahedra") {
    const std::string cells = array("type=\"Int32\" Name=\"connectivity\" format=\"ascii\"", "0 1 2 3 2 1 4") +
                              array("type=\"Int32\" Name=\"offsets\" format=\"ascii\"", "3 6 7") +
                              array("type=\"UInt8\" Name=\"types\" format=\"ascii\"", "5 5 1");
    const Shape shape = morphcl::read_vtu(
        dir.write("d.vtu", vtu_file("", cells, "", "NumberOfPoints=\"5\" NumberOfCells=\"3\"")));
    REQUIRE_FALSE(shape.is_tet_mesh());
    REQUIRE(shape.F == (Eigen::MatrixXi(2, 3) << 0, 1, 2, 3, 2, 1).finished());
  }
}

TEST_CASE("vtu: errors name the line and what was expected", "[io]") {
  TempDir dir;
  const std::string path = dir.file("bad.vtu");
  const auto vtu = [&](const std::string& text) { return dir.write("bad.vtu", text); };
  const std::string ints = "type=\"Int32\" format=\"ascii\"";
  const auto cells = [&](const std::string& connectivity, const std::string& offsets, const std::string& types) {
    return array(ints + " Name=\"connectivity\"", connectivity) + array(ints + " Name=\"offsets\"", offsets) +
           array("type=\"UInt8\" Name=\"types\" format=\"ascii\"", types);
  };
  // The cells' arrays start on line 18 of vtu_file().
  SECTION("missing") { REQUIRE_ERROR(morphcl::read_shape(dir.file("no.vtu")), Exit::no_input, "cannot open"); }
  SECTION("empty") { REQUIRE_ERROR(morphcl::read_vtu(vtu(" \n")), Exit::data, path, "empty"); }
  SECTION("not XML") { REQUIRE_ERROR(morphcl::read_vtu(vtu("hello")), Exit::data, path, "no <VTKFile>"); }
  SECTION("another root") {
    REQUIRE_ERROR(morphcl::read_vtu(vtu("<?xml version=\"1.0\"?>\n<html>")), Exit::data, at(path, 2),
                  "expected <VTKFile>, found <html>");
  }
  SECTION("poly data") {
    REQUIRE_ERROR(morphcl::read_vtu(vtu("<VTKFile type=\"PolyData\">\n</VTKFile>")), Exit::data, at(path, 1),
                  "'PolyData'", "UnstructuredGrid");
  }
  SECTION("compressed") {
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file("", "", "compressor=\"vtkZLibDataCompressor\""))), Exit::data,
                  at(path, 3), "compressed", "vtkZLibDataCompressor");
  }
  SECTION("appended") {
    const std::string points = array("type=\"Float32\" NumberOfComponents=\"3\" format=\"appended\" offset=\"0\"", "");
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file(points))), Exit::data, at(path, 11), "'appended'", "ascii and binary");
  }
  SECTION("two components") {
    const std::string points = array("type=\"Float32\" NumberOfComponents=\"2\" format=\"ascii\"", "0 0 1 0");
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file(points))), Exit::data, at(path, 11), "NumberOfComponents '2'");
  }
  SECTION("too few points") {
    const std::string points = array("type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\"", "0 0 1 0");
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file(points))), Exit::data, at(path, 11), "hold 4 values",
                  "NumberOfPoints 5 needs 15");
  }
  SECTION("a malformed coordinate") {
    const std::string points =
        array("type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\"", "0 0 0\n1 0 0\n0 1 nan");
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file(points))), Exit::data, at(path, 13), "finite", "value 8");
  }
  SECTION("a point out of range") {
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file("", cells("0 1 2 5", "4", "10"), "",
                                                 "NumberOfPoints=\"5\" NumberOfCells=\"1\""))),
                  Exit::data, at(path, 18), "point 5 of tetrahedron 0 (cell 0) is out of range 0..4");
  }
  SECTION("a point twice") {
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file("", cells("4 0 1 2 3 3 1 3 0", "1 5 9", "1 10 10"), "",
                                                 "NumberOfPoints=\"5\" NumberOfCells=\"3\""))),
                  Exit::data, at(path, 18), "tetrahedron 1 (cell 2) names point 3 twice");
  }
  SECTION("a tetrahedron of five points") {
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file("", cells("0 1 2 3 4", "5", "10"), "",
                                                 "NumberOfPoints=\"5\" NumberOfCells=\"1\""))),
                  Exit::data, at(path, 19), "tetrahedron 0 (cell 0) has 5 points, expected 4");
  }
  SECTION("offsets that decrease") {
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file("", cells("0 1 2 3 4", "4 2", "10 1"), "",
                                                 "NumberOfPoints=\"5\" NumberOfCells=\"2\""))),
                  Exit::data, at(path, 19), "offset 1 is 2, expected 4..5");
  }
  SECTION("fewer types than cells") {
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file("", cells("0 1 2 3", "4", "10")))), Exit::data, at(path, 20),
                  "the types hold 1 values, NumberOfCells is 4");
  }
  SECTION("a huge cell count") {
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file("", cells("0 1 2 3", "4", "10"), "",
                                                 "NumberOfPoints=\"5\" NumberOfCells=\"2147483647\""))),
                  Exit::data, at(path, 20), "NumberOfCells is 2147483647");
  }
  SECTION("a count that is not one") {
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file("", "", "", "NumberOfPoints=\"-5\" NumberOfCells=\"4\""))),
                  Exit::data, at(path, 5), "NumberOfPoints '-5' is not a count");
  }
  SECTION("no tetrahedra or triangles") {
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file("", cells("0 1", "2", "3"), "",
                                                 "NumberOfPoints=\"5\" NumberOfCells=\"1\""))),
                  Exit::data, path, "no tetrahedra", "type 10", "1 cells");
  }
  SECTION("no cells arrays") {
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file("", "<!-- none -->\n"))), Exit::data, path,
                  "connectivity, offsets and types");
  }
  SECTION("an integer array of floats") {
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file("", array("type=\"Float32\" Name=\"connectivity\"", "0 1 2 3")))),
                  Exit::data, at(path, 18), "Float32, expected an integer type");
  }
  SECTION("an unknown type") {
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file("", array("type=\"Int128\" Name=\"offsets\"", "4")))), Exit::data,
                  at(path, 18), "'Int128'");
  }
  SECTION("bad base64") {
    const std::string points = array("type=\"Float32\" NumberOfComponents=\"3\" format=\"binary\"", "AAAA*AAA");
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file(points))), Exit::data, at(path, 11), "base64", "'*'");
  }
  SECTION("a byte count that is not the data's") {
    const std::string points = array("type=\"Float32\" NumberOfComponents=\"3\" format=\"binary\"",
                                     base64(raw(std::vector<std::uint32_t>{600, 0})));
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file(points))), Exit::data, at(path, 11), "says it holds 600 bytes",
                  "holds 4");
  }
  SECTION("base64 that ends inside a group") {
    const std::string points = array("type=\"Float32\" NumberOfComponents=\"3\" format=\"binary\"", "AAAAAA");
    REQUIRE_ERROR(morphcl::read_vtu(vtu(vtu_file(points))), Exit::data, at(path, 11), "ends inside a group");
  }
  SECTION("two pieces") {
    std::string text = vtu_file();
    text.insert(text.find("</UnstructuredGrid>"), "<Piece NumberOfPoints=\"0\" NumberOfCells=\"0\"/>\n");
    REQUIRE_ERROR(morphcl::read_vtu(vtu(text)), Exit::data, at(path, 23), "a second <Piece>");
  }
  SECTION("a tag closed by another") {
    std::string text = vtu_file();
    text.replace(text.find("</Points>"), 9, "</Cells>");
    REQUIRE_ERROR(morphcl::read_vtu(vtu(text)), Exit::data, at(path, 16), "unexpected </Cells>", "expected </Points>");
  }
  SECTION("the file ends inside an element") {
    std::string text = vtu_file();
    text.resize(text.find("</Piece>"));
    REQUIRE_ERROR(morphcl::read_vtu(vtu(text)), Exit::data, "the file ends inside <Piece>");
  }
  SECTION("an unquoted attribute") {
    REQUIRE_ERROR(morphcl::read_vtu(vtu("<VTKFile\ntype=UnstructuredGrid>")), Exit::data, at(path, 2),
                  "quoted value", "type");
  }
  SECTION("an unclosed comment") {
    REQUIRE_ERROR(morphcl::read_vtu(vtu("\n<!-- nothing")), Exit::data, at(path, 2), "inside a comment");
  }
}

TEST_CASE("vtu: frames of random tetrahedral meshes read back equal", "[io]") {
  const unsigned seed = test_seed(312);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const int n_vertices : {4, 7, 93}) {
    const Shape shape = random_tet_mesh(rng, n_vertices);
    for (const int n_frames : {1, 3, 17}) {
      INFO(n_vertices << " vertices, " << n_frames << " frames");
      check_tet_round_trip<float>("vtu", shape, n_frames, rng);
    }
    check_tet_round_trip<double>("vtu", shape, 3, rng);
  }
}

TEST_CASE("vtu: frames of a triangle mesh are VTK_TRIANGLE cells and read back as the mesh", "[io]") {
  TempDir dir;
  const Shape mesh = Mesh().shape("pyramid.obj");
  const std::vector<float> values = moving_frames<float>(mesh, 2);
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("p.vtu"), "", "s", mesh, 2);
  REQUIRE(spec.format == FrameFormat::vtu);
  const std::vector<std::string> paths = write_all(spec, mesh, values, 2, 1);
  REQUIRE(paths.size() == 2);
  const std::string text = read_bytes(paths[1]);
  REQUIRE(text.find("<DataArray type=\"Float32\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\">") !=
          std::string::npos);
  REQUIRE(text.find(">\n5 5 5 5 5 5\n") != std::string::npos);
  const Shape back = morphcl::read_shape(paths[1]);
  REQUIRE_FALSE(back.is_tet_mesh());
  REQUIRE(back.F == mesh.F);
  for (int i = 0; i < mesh.n_vertices(); ++i)
    for (int c = 0; c < 3; ++c)
      REQUIRE(static_cast<float>(back.V(i, c)) == values[static_cast<std::size_t>(mesh.n_vertices() + i) * 3 + c]);
}
