// Text polygons (.txt, .xy): one x y per line, and errors that name the line.
#include "test_io_support.hpp"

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
