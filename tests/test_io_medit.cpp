// MEDIT .mesh: keywords in any case, comments, references and other sections left out, and errors that name the
// line.
#include "test_io_support.hpp"

namespace {

/// two_tets() as MEDIT writes it, with triangles, edges and corners to leave out.
const char* const kMesh =
    "MeshVersionFormatted 2\n"
    "# a comment\n"
    "Dimension\n3\n"
    "Vertices\n5\n"
    "0 0 0 1\n1 0 0 1\n0 1 0 2\n0 0 1 0\n1 1 1 7\n"
    "Triangles\n2\n1 2 3 1\n2 3 5 1\n"
    "Edges 1\n1 2 0\n"
    "Corners\n1\n1\n"
    "Tetrahedra\n2\n1 2 3 4 1\n2 3 4 5 2\n"
    "End\n";

}  // namespace

TEST_CASE("medit: vertices and tetrahedra, the rest left out", "[io]") {
  TempDir dir;
  const Shape expected = two_tets("");
  SECTION("as written") {
    const Shape shape = morphcl::read_shape(dir.write("a.mesh", kMesh));
    REQUIRE(shape.is_tet_mesh());
    REQUIRE(shape.V == expected.V);
    REQUIRE(shape.T == expected.T);
  }
  SECTION("keywords in other cases, entries across lines, an unknown section, no End") {
    const std::string text =
        "meshversionformatted 1\nDIMENSION 3\nvertices 5 0 0 0 1 1 0 0 1\n0 1 0 2 0 0 1 0 1 1 1 7\n"
        "SubDomainFromMesh\n2\n3 1 1 1\n3 2 2 1\n"
        "TETRAHEDRA 2\n1 2 3 4 1 2 3 4 5 2\n";
    const Shape shape = morphcl::read_medit(dir.write("b.MESH", text));
    REQUIRE(shape.V == expected.V);
    REQUIRE(shape.T == expected.T);
  }
  SECTION("vertices after the tetrahedra") {
    const std::string text = "MeshVersionFormatted 2\nDimension 3\nTetrahedra\n2\n1 2 3 4 1\n2 3 4 5 2\n"
                             "Vertices\n5\n0 0 0 1\n1 0 0 1\n0 1 0 2\n0 0 1 0\n1 1 1 7\nEnd\nthis is not read\n";
    REQUIRE(morphcl::read_medit(dir.write("c.mesh", text)).T == expected.T);
  }
}

TEST_CASE("medit: errors name the line and what was expected", "[io]") {
  TempDir dir;
  const std::string path = dir.file("bad.mesh");
  const auto mesh = [&](const std::string& text) { return dir.write("bad.mesh", text); };
  const std::string head = "MeshVersionFormatted 2\nDimension 3\nVertices\n5\n0 0 0 1\n1 0 0 1\n0 1 0 2\n0 0 1 0\n"
                           "1 1 1 7\n";  // lines 1-9
  SECTION("missing") { REQUIRE_ERROR(morphcl::read_shape(dir.file("no.mesh")), Exit::no_input, "cannot open"); }
  SECTION("empty") { REQUIRE_ERROR(morphcl::read_medit(mesh("\n \n")), Exit::data, path, "empty"); }
  SECTION("not MEDIT") {
    REQUIRE_ERROR(morphcl::read_medit(mesh("OFF\n")), Exit::data, at(path, 1), "expected MeshVersionFormatted");
  }
  SECTION("2-D") {
    REQUIRE_ERROR(morphcl::read_medit(mesh("MeshVersionFormatted 2\nDimension 2\n")), Exit::data, at(path, 2),
                  "Dimension 2", "3-D");
  }
  SECTION("vertices before the dimension") {
    REQUIRE_ERROR(morphcl::read_medit(mesh("MeshVersionFormatted 2\nVertices\n0\n")), Exit::data, at(path, 2),
                  "before Dimension");
  }
  SECTION("no tetrahedra") {
    REQUIRE_ERROR(morphcl::read_medit(mesh(head + "Triangles\n1\n1 2 3 0\nEnd\n")), Exit::data, path,
                  "no tetrahedra");
  }
  SECTION("no vertices") {
    REQUIRE_ERROR(morphcl::read_medit(mesh("MeshVersionFormatted 2\nDimension 3\nTetrahedra 0\nEnd\n")),
                  Exit::data, path, "no Vertices");
  }
  SECTION("an index out of range") {
    REQUIRE_ERROR(morphcl::read_medit(mesh(head + "Tetrahedra\n2\n1 2 3 4 0\n2 3 4 6 0\n")), Exit::data,
                  at(path, 13), "vertex 6 of tetrahedron 1 is out of range 1..5");
  }
  SECTION("index 0") {
    REQUIRE_ERROR(morphcl::read_medit(mesh(head + "Tetrahedra\n1\n0 2 3 4 0\n")), Exit::data, at(path, 12),
                  "vertex 0 of tetrahedron 0", "counts vertices from 1");
  }
  SECTION("a vertex twice") {
    REQUIRE_ERROR(morphcl::read_medit(mesh(head + "Tetrahedra\n1\n1 2 2 4 0\n")), Exit::data, at(path, 12),
                  "tetrahedron 0 names vertex 2 twice");
  }
  SECTION("a malformed coordinate") {
    REQUIRE_ERROR(morphcl::read_medit(mesh("MeshVersionFormatted 2\nDimension 3\nVertices\n1\n0 0 zero 1\n")),
                  Exit::data, at(path, 5), "'zero'", "vertex 1");
  }
  SECTION("a reference that is not an integer") {
    REQUIRE_ERROR(morphcl::read_medit(mesh("MeshVersionFormatted 2\nDimension 3\nVertices\n1\n0 0 0 0.5\n")),
                  Exit::data, at(path, 5), "reference of vertex 1");
  }
  SECTION("a huge count") {
    REQUIRE_ERROR(morphcl::read_medit(mesh("MeshVersionFormatted 2\nDimension 3\nVertices\n2147483647\n0 0 0 1\n")),
                  Exit::data, at(path, 5), "the file ends before the coordinates of vertex 2 of 2147483647");
  }
  SECTION("a count beyond int") {
    REQUIRE_ERROR(morphcl::read_medit(mesh(head + "Tetrahedra\n4294967296\n")), Exit::data, at(path, 11),
                  "tetrahedron count", "out of range");
  }
  SECTION("a section that ends early") {
    REQUIRE_ERROR(morphcl::read_medit(mesh(head + "Triangles\n3\n1 2 3 0\n")), Exit::data, "the file ends before",
                  "of Triangles");
  }
  SECTION("an unknown section that ends early") {
    REQUIRE_ERROR(morphcl::read_medit(mesh(head + "Solutions\n3\n1\n")), Exit::data, at(path, 12),
                  "inside the section 'Solutions' of 3 lines (line 10)");
  }
}
