// OFF shapes: header variants, comments, face colours, and errors that name the line.
#include "test_io_support.hpp"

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
