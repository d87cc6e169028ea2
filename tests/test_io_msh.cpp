// Gmsh MSH: ASCII 2.2 and 4.1 read (tags, other elements and sections left out), their errors, and frames written
// as MSH 2.2 read back.
#include "test_io_support.hpp"

namespace {

/// two_tets() as MSH 2.2, node tags 10..50, with a physical name, a point and a triangle element to leave out.
std::string msh22(const std::string& elements_body = "") {
  return "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n"
         "$PhysicalNames\n1\n3 1 \"volume $Nodes\"\n$EndPhysicalNames\n"
         "$Nodes\n5\n10 0 0 0\n20 1 0 0\n30 0 1 0\n40 0 0 1\n50 1 1 1\n$EndNodes\n"
         "$Elements\n" +
         (elements_body.empty() ? "4\n1 15 2 0 10 10\n2 2 2 0 1 20 30 40\n3 4 2 1 1 10 20 30 40\n"
                                  "7 4 3 1 1 0 20 30 40 50\n"
                                : elements_body) +
         "$EndElements\n";
}

/// two_tets() as MSH 4.1: an entities section, a point node block and a block of four, node tags 10..50.
std::string msh41(const std::string& nodes_header = "2 5 10 50") {
  return "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
         "$Entities\n1 0 0 1\n1 0 0 0 0\n1 0 0 0 1 1 1 0 0\n$EndEntities\n"
         "$Nodes\n" +
         nodes_header +
         "\n0 1 0 1\n10\n0 0 0\n3 1 0 4\n20\n30\n40\n50\n1 0 0\n0 1 0\n0 0 1\n1 1 1\n$EndNodes\n"
         "$Elements\n2 3 1 3\n0 1 15 1\n1 10\n3 1 4 2\n2 10 20 30 40\n3 20 30 40 50\n$EndElements\n";
}

void require_two_tets(const Shape& shape) {
  const Shape expected = two_tets("");
  REQUIRE(shape.is_tet_mesh());
  REQUIRE(shape.V == expected.V);
  REQUIRE(shape.T == expected.T);
  REQUIRE(shape.n_faces() == 0);
  REQUIRE(shape.n_segments() == 0);
}

}  // namespace

TEST_CASE("msh: ASCII 2.2 and 4.1, tags mapped in file order, other elements left out", "[io]") {
  TempDir dir;
  SECTION("2.2") {
    const std::string path = dir.write("a.msh", msh22());
    const Shape shape = morphcl::read_shape(path);
    require_two_tets(shape);
    REQUIRE(shape.source == path);
  }
  SECTION("2.2 with CRLF and an unknown section") {
    std::string text = msh22() + "$NodeData\n1\n\"x\"\n$EndNodeData\n";
    std::string crlf;
    for (const char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
    require_two_tets(morphcl::read_msh(dir.write("b.msh", crlf)));
  }
  SECTION("4.1") { require_two_tets(morphcl::read_shape(dir.write("c.MSH", msh41()))); }
  SECTION("4.1 with a parametric node block") {
    std::string text = msh41();
    text.replace(text.find("0 1 0 1\n10\n0 0 0\n"), std::strlen("0 1 0 1\n10\n0 0 0\n"), "1 1 1 1\n10\n0 0 0 0.5\n");
    require_two_tets(morphcl::read_msh(dir.write("d.msh", text)));
  }
  SECTION("tags not in increasing order keep the file's order") {
    const std::string text = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n7 0 0 0\n3 1 0 0\n900 0 1 0\n"
                             "1 0 0 1\n$EndNodes\n$Elements\n1\n5 4 0 1 900 3 7\n$EndElements\n";
    const Shape shape = morphcl::read_msh(dir.write("e.msh", text));
    REQUIRE(shape.n_vertices() == 4);
    REQUIRE(shape.V(1, 0) == 1.0);
    REQUIRE(shape.T.row(0) == Eigen::RowVector4i(3, 2, 1, 0));
  }
}

TEST_CASE("msh: errors name the line and what was expected", "[io]") {
  TempDir dir;
  const std::string path = dir.file("bad.msh");
  const auto msh = [&](const std::string& text) { return dir.write("bad.msh", text); };
  const std::string head = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n";
  const std::string nodes = "$Nodes\n5\n10 0 0 0\n20 1 0 0\n30 0 1 0\n40 0 0 1\n50 1 1 1\n$EndNodes\n";  // lines 4-11
  SECTION("missing") {
    REQUIRE_ERROR(morphcl::read_shape(dir.file("none.msh")), Exit::no_input, "cannot open", "none.msh");
  }
  SECTION("empty") { REQUIRE_ERROR(morphcl::read_msh(msh("")), Exit::data, path, "empty"); }
  SECTION("not a .msh file") {
    REQUIRE_ERROR(morphcl::read_msh(msh("solid x\n")), Exit::data, at(path, 1), "expected $MeshFormat");
  }
  SECTION("binary") {
    REQUIRE_ERROR(morphcl::read_msh(msh("$MeshFormat\n4.1 1 8\n\x01\x00\x00\x00\n$EndMeshFormat\n")), Exit::data,
                  at(path, 2), "binary", "ASCII");
  }
  SECTION("version 4.0") {
    REQUIRE_ERROR(morphcl::read_msh(msh("$MeshFormat\n4 0 8\n$EndMeshFormat\n")), Exit::data, at(path, 2),
                  "4.0 is not read", "2.2 or 4.1");
  }
  SECTION("another version") {
    REQUIRE_ERROR(morphcl::read_msh(msh("$MeshFormat\n3.0 0 8\n$EndMeshFormat\n")), Exit::data, at(path, 2),
                  "'3.0'", "2.2 or 4.1");
  }
  SECTION("no tetrahedra") {
    REQUIRE_ERROR(morphcl::read_msh(msh(head + nodes + "$Elements\n1\n1 2 0 10 20 30\n$EndElements\n")), Exit::data,
                  path, "no tetrahedra", "1 elements", "type 4");
  }
  SECTION("no elements section") {
    REQUIRE_ERROR(morphcl::read_msh(msh(head + nodes)), Exit::data, path, "no $Elements");
  }
  SECTION("a node tag that $Nodes lacks") {
    REQUIRE_ERROR(morphcl::read_msh(msh(head + nodes + "$Elements\n2\n1 4 0 10 20 30 40\n2 4 0 20 30 40 99\n"
                                                      "$EndElements\n")),
                  Exit::data, at(path, 15), "node 99 of tetrahedron 1 (element 2)");
  }
  SECTION("a vertex twice") {
    REQUIRE_ERROR(morphcl::read_msh(msh(head + nodes + "$Elements\n1\n6 4 0 10 20 20 40\n$EndElements\n")),
                  Exit::data, at(path, 14), "tetrahedron 0 (element 6) names vertex 1 (node 20) twice");
  }
  SECTION("a tag given twice") {
    REQUIRE_ERROR(morphcl::read_msh(msh(head + "$Nodes\n2\n1 0 0 0\n1 1 0 0\n$EndNodes\n")), Exit::data, at(path, 7),
                  "node 1 is given twice");
  }
  SECTION("a tetrahedron of three nodes") {
    REQUIRE_ERROR(morphcl::read_msh(msh(head + nodes + "$Elements\n1\n1 4 2 0 1 10 20 30\n$EndElements\n")),
                  Exit::data, at(path, 14), "expected 4 nodes for tetrahedron 0 (element 1), found 3");
  }
  SECTION("a malformed coordinate") {
    REQUIRE_ERROR(morphcl::read_msh(msh(head + "$Nodes\n1\n1 0 x 0\n$EndNodes\n")), Exit::data, at(path, 6),
                  "'x'", "node 1");
  }
  SECTION("ends inside $Nodes") {
    REQUIRE_ERROR(morphcl::read_msh(msh(head + "$Nodes\n2147483647\n1 0 0 0\n")), Exit::data,
                  "the file ends inside $Nodes", "node 1 of 2147483647");
  }
  SECTION("a huge element count") {
    REQUIRE_ERROR(morphcl::read_msh(msh(head + nodes + "$Elements\n2147483647\n1 4 0 10 20 30 40\n$EndElements\n")),
                  Exit::data, at(path, 15), "expected element 1 of 2147483647", "found '$EndElements'");
  }
  SECTION("a count beyond int") {
    REQUIRE_ERROR(morphcl::read_msh(msh(head + "$Nodes\n99999999999\n")), Exit::data, at(path, 5), "node count",
                  "out of range");
  }
  SECTION("no $EndNodes") {
    REQUIRE_ERROR(morphcl::read_msh(msh(head + "$Nodes\n1\n1 0 0 0\n$Elements\n")), Exit::data, at(path, 7),
                  "expected $EndNodes, found '$Elements'");
  }
  SECTION("an unclosed section") {
    REQUIRE_ERROR(morphcl::read_msh(msh(head + "$Comments\nhello\n")), Exit::data, at(path, 4), "$Comments",
                  "no $EndComments");
  }
  SECTION("4.1 blocks that do not add up") {
    REQUIRE_ERROR(morphcl::read_msh(msh(msh41("2 6 10 50"))), Exit::data, at(path, 22), "hold 5 nodes", "says 6");
  }
  SECTION("4.1 a block beyond the header's count") {
    REQUIRE_ERROR(morphcl::read_msh(msh(msh41("2 4 10 50"))), Exit::data, at(path, 14), "node count of node block 1",
                  "out of range 0..3");
  }
  SECTION("4.1 a tetrahedron line of another length") {
    std::string text = msh41();
    text.replace(text.find("3 20 30 40 50"), 13, "3 20 30 40 50 60");
    REQUIRE_ERROR(morphcl::read_msh(msh(text)), Exit::data, at(path, 30), "tetrahedron 1 (element 3)", "found 6");
  }
}

TEST_CASE("msh: frames of random tetrahedral meshes read back equal", "[io]") {
  const unsigned seed = test_seed(311);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const int n_vertices : {4, 7, 93}) {
    const Shape shape = random_tet_mesh(rng, n_vertices);
    for (const int n_frames : {1, 3, 17}) {
      INFO(n_vertices << " vertices, " << n_frames << " frames");
      check_tet_round_trip<float>("msh", shape, n_frames, rng);
    }
    check_tet_round_trip<double>("msh", shape, 3, rng);
  }
}

TEST_CASE("msh: a frame is MSH 2.2 with nodes and elements numbered from 1", "[io]") {
  TempDir dir;
  const Shape shape = two_tets("two.msh");
  const std::vector<float> values = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1.5f};
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("f.msh"), "", "s", shape, 1);
  REQUIRE(spec.format == FrameFormat::msh);
  const std::vector<std::string> paths = write_all(spec, shape, values, 1, 1);
  REQUIRE(paths == std::vector<std::string>{dir.file("f.0001.msh")});
  REQUIRE(read_bytes(paths[0]) ==
          "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n5\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n5 1 1 1.5\n"
          "$EndNodes\n$Elements\n2\n1 4 2 0 1 1 2 3 4\n2 4 2 0 1 2 3 4 5\n$EndElements\n");
}
