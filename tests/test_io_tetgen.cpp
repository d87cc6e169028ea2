// TetGen's .node and .ele: either file names the pair, points numbered from 0 or 1, attributes, markers and
// second-order nodes left out, and errors that name the file and the line.
#include "test_io_support.hpp"

TEST_CASE("tetgen: a .node and .ele pair, numbered from 0 or 1", "[io]") {
  TempDir dir;
  const Shape expected = two_tets("");
  SECTION("from 1, attributes and markers") {
    dir.write("a.node", "# points\n5 3 1 1\n1 0 0 0 0.5 1\n2 1 0 0 0.5 1\n3 0 1 0 0.5 0\n4 0 0 1 0.5 0\n"
                        "5 1 1 1 0.5 1 # last\n");
    dir.write("a.ele", "2 4 1\n1 1 2 3 4 -1\n2 2 3 4 5 -2\n");
    for (const char* name : {"a.node", "a.ele"}) {
      INFO(name);
      const Shape shape = morphcl::read_shape(dir.file(name));
      REQUIRE(shape.is_tet_mesh());
      REQUIRE(shape.V == expected.V);
      REQUIRE(shape.T == expected.T);
      REQUIRE(shape.source == dir.file(name));
    }
  }
  SECTION("from 0, second order, a short header") {
    dir.write("b.NODE", "5\n0 0 0 0\n1 1 0 0\n2 0 1 0\n3 0 0 1\n4 1 1 1\n");
    dir.write("b.ELE", "2 10\n0 0 1 2 3 0 0 0 0 0 0\n1 1 2 3 4 1 1 1 1 1 1\n");
    const Shape shape = morphcl::read_shape(dir.file("b.NODE"));
    REQUIRE(shape.V == expected.V);
    REQUIRE(shape.T == expected.T);
  }
}

TEST_CASE("tetgen: errors name the file and the line", "[io]") {
  TempDir dir;
  const std::string node = dir.file("bad.node");
  const std::string ele = dir.file("bad.ele");
  const std::string points = "5 3 0 0\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n5 1 1 1\n";
  const auto pair = [&](const std::string& node_text, const std::string& ele_text) {
    dir.write("bad.node", node_text);
    dir.write("bad.ele", ele_text);
    return node;
  };
  SECTION("no partner") {
    dir.write("alone.node", points);
    REQUIRE_ERROR(morphcl::read_shape(dir.file("alone.node")), Exit::no_input, dir.file("alone.ele"), "is missing");
  }
  SECTION("empty") { REQUIRE_ERROR(morphcl::read_tetgen(pair("", "")), Exit::data, node, "empty"); }
  SECTION("2-D") {
    REQUIRE_ERROR(morphcl::read_tetgen(pair("3 2 0 0\n", "")), Exit::data, at(node, 1), "dimension 2");
  }
  SECTION("no points") {
    REQUIRE_ERROR(morphcl::read_tetgen(pair("0 3 0 0\n", "")), Exit::data, at(node, 1), "no points");
  }
  SECTION("a bad first number") {
    REQUIRE_ERROR(morphcl::read_tetgen(pair("1 3 0 0\n2 0 0 0\n", "")), Exit::data, at(node, 2), "0 or 1");
  }
  SECTION("points out of order") {
    REQUIRE_ERROR(morphcl::read_tetgen(pair("2 3 0 0\n0 0 0 0\n2 0 0 0\n", "")), Exit::data, at(node, 3),
                  "point 1 is numbered 2, expected 1");
  }
  SECTION("a point of too many values") {
    REQUIRE_ERROR(morphcl::read_tetgen(pair("1 3 0 1\n0 0 0 0 1 1\n", "")), Exit::data, at(node, 2),
                  "expected 5 values", "found 6");
  }
  SECTION("a huge point count") {
    REQUIRE_ERROR(morphcl::read_tetgen(pair("2147483647 3 0 0\n1 0 0 0\n", "")), Exit::data, at(node, 2),
                  "after 1 of 2147483647 points");
  }
  SECTION("a node out of range") {
    REQUIRE_ERROR(morphcl::read_tetgen(pair(points, "2 4 0\n1 1 2 3 4\n2 2 3 4 6\n")), Exit::data, at(ele, 3),
                  "node '6' of tetrahedron 1 is not a point of " + node + " (1..5)");
  }
  SECTION("node 0 of a mesh numbered from 1") {
    REQUIRE_ERROR(morphcl::read_tetgen(pair(points, "1 4 0\n1 0 2 3 4\n")), Exit::data, at(ele, 2), "node '0'");
  }
  SECTION("a node twice") {
    REQUIRE_ERROR(morphcl::read_tetgen(pair(points, "1 4 0\n1 1 2 3 3\n")), Exit::data, at(ele, 2),
                  "tetrahedron 0 names point 3 twice");
  }
  SECTION("three nodes per tetrahedron") {
    REQUIRE_ERROR(morphcl::read_tetgen(pair(points, "1 3 0\n1 1 2 3\n")), Exit::data, at(ele, 1),
                  "3 nodes per tetrahedron");
  }
  SECTION("a short tetrahedron line") {
    REQUIRE_ERROR(morphcl::read_tetgen(pair(points, "1 4 1\n1 1 2 3 4\n")), Exit::data, at(ele, 2),
                  "expected 6 values", "found 5");
  }
  SECTION("too few tetrahedra") {
    REQUIRE_ERROR(morphcl::read_tetgen(pair(points, "3 4 0\n1 1 2 3 4\n")), Exit::data, at(ele, 2),
                  "after 1 of 3 tetrahedra");
  }
  SECTION("more lines than the header says") {
    REQUIRE_ERROR(morphcl::read_tetgen(pair(points, "1 4 0\n1 1 2 3 4\n2 2 3 4 5\n")), Exit::data, at(ele, 3),
                  "after the last tetrahedron");
  }
}
