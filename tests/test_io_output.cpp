// Outputs: frame file names and patterns, folders, the format an output implies, and --frames selections.
#include "test_io_support.hpp"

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
                "obj, ply, off, txt, svg, npy, pc2, mdd, glb, usda, vtu or msh");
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

TEST_CASE("anim: the formats follow the extension and --format, and GLB refuses polygons", "[io]") {
  TempDir dir;
  const unsigned seed = test_seed(102);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape mesh = random_shape(rng, 9, 3);
  const Shape polygon = random_shape(rng, 5, 2);
  for (const char* ext : {"pc2", "mdd", "glb", "usda"}) {
    INFO(ext);
    const morphcl::OutputSpec by_name = morphcl::make_output_spec(dir.file(std::string("a.") + ext), "", "s", mesh, 3);
    CHECK(morphcl::extension_of(by_name.format) == std::string(ext));
    CHECK(morphcl::frame_path(by_name, 2) == dir.file(std::string("a.") + ext));
    const morphcl::OutputSpec in_dir = morphcl::make_output_spec(dir.file("d"), ext, "s", mesh, 3);
    CHECK(morphcl::frame_path(in_dir, 0) == (fs::path(dir.file("d")) / (std::string("s.") + ext)).string());
    CHECK(morphcl::parse_frame_format(ext) == by_name.format);
    require_error([&] { morphcl::make_output_spec(dir.file("f.%04d.") + ext, "", "s", mesh, 3); }, Exit::usage,
                  {"single file"});
  }
  require_error([&] { morphcl::make_output_spec(dir.file("p.glb"), "", "s", polygon, 3); }, Exit::usage,
                {"random.xy", "polygon", "glb"});
  require_error([&] { morphcl::make_output_spec(dir.file("p.pc2"), "glb", "s", mesh, 3); }, Exit::usage,
                {"pc2", "glb"});
  CHECK(morphcl::make_output_spec(dir.file("p.PC2"), "", "s", polygon, 3).format == FrameFormat::pc2);
}

TEST_CASE("frames: the selection grammar, and errors that name the item", "[io]") {
  using morphcl::parse_frame_selection;
  CHECK(parse_frame_selection("", 4) == std::vector<int>{0, 1, 2, 3});
  CHECK(parse_frame_selection("3", 4) == std::vector<int>{2});
  CHECK(parse_frame_selection("1-3", 10) == std::vector<int>{0, 1, 2});
  CHECK(parse_frame_selection("1-10:3", 10) == std::vector<int>{0, 3, 6, 9});
  CHECK(parse_frame_selection("2-9:4, 1 ,5-6", 10) == std::vector<int>{0, 1, 4, 5});
  CHECK(parse_frame_selection("7,1-3,2", 10) == std::vector<int>{0, 1, 2, 6});
  CHECK(parse_frame_selection("1-100,120-200:2", 200).size() == 141);
  CHECK(parse_frame_selection("5-5:1000", 10) == std::vector<int>{4});
  const std::vector<std::pair<std::string, std::string>> bad = {{"0", "outside the frames 1-10"},
                                                                {"11", "outside the frames 1-10"},
                                                                {"5-3", "ends before it starts"},
                                                                {"1-11", "outside"},
                                                                {"x", "whole number"},
                                                                {"1-", "whole number"},
                                                                {"-3", "whole number"},
                                                                {"1-5:0", "step"},
                                                                {"1-5:", "step"},
                                                                {"3:2", "a step needs a range"},
                                                                {"2.5", "whole number"},
                                                                {"1-2-3", "whole number"}};
  for (const auto& [item, why] : bad) {
    INFO(item);
    require_error([&] { parse_frame_selection("1," + item, 10); }, Exit::usage, {"'" + item + "'", why});
  }
  require_error([&] { parse_frame_selection("1,,2", 10); }, Exit::usage, {"empty item"});
  require_error([&] { parse_frame_selection("1,", 10); }, Exit::usage, {"empty item"});
}
