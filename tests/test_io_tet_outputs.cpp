// Tetrahedral meshes as outputs: the formats that take them and those that refuse them, the point formats and USDA's
// boundary surface read back, tetrahedra compared across shapes, and meshio reading the .vtu and .msh frames.
#include "morphcl/tet.hpp"
#include "test_io_support.hpp"

TEST_CASE("tet outputs: vtu, msh, npy, pc2, mdd and usda take a tetrahedral mesh, the others say which do", "[io]") {
  TempDir dir;
  const Shape tets = two_tets("two.mesh");
  for (const char* format : {"obj", "ply", "off", "txt", "svg", "glb"}) {
    INFO(format);
    REQUIRE_ERROR(morphcl::make_output_spec(dir.file("out"), format, "s", tets, 2), Exit::usage,
                  "two.mesh is a tetrahedral mesh (2 tetrahedra, no faces)",
                  std::string("cannot be written as ") + format, "(use vtu, msh, npy, pc2, mdd or usda)");
    morphcl::OutputSpec spec;
    spec.format = morphcl::parse_frame_format(format);
    spec.pattern = dir.file("x.%d");
    REQUIRE_ERROR(morphcl::FrameWriter(spec, tets, 1), Exit::usage, "tetrahedral mesh");
  }
  for (const char* format : {"vtu", "msh", "npy", "pc2", "mdd", "usda"}) {
    INFO(format);
    REQUIRE_NOTHROW(morphcl::make_output_spec(dir.file("out"), format, "s", tets, 2));
  }
  // A folder with no format: vtu, the sequence of tetrahedra.
  const morphcl::OutputSpec folder = morphcl::make_output_spec(dir.file("frames"), "", "s", tets, 2);
  CHECK(folder.format == FrameFormat::vtu);
  CHECK(morphcl::frame_path(folder, 1) == (fs::path(dir.file("frames")) / "s.0002.vtu").string());
  CHECK(morphcl::make_output_spec("x.MSH", "", "s", tets, 12).pattern == "x.%04d.MSH");
  CHECK(morphcl::parse_frame_format("VTU") == FrameFormat::vtu);
  CHECK(morphcl::parse_frame_format("msh") == FrameFormat::msh);
  CHECK(morphcl::frame_format_from_path("a/b.vtu", FrameFormat::obj) == FrameFormat::vtu);
  CHECK(morphcl::frame_format_from_path("b.Msh", FrameFormat::obj) == FrameFormat::msh);
  CHECK(std::string(morphcl::extension_of(FrameFormat::vtu)) == "vtu");
  CHECK(std::string(morphcl::extension_of(FrameFormat::msh)) == "msh");
  CHECK_FALSE(morphcl::is_single_file(FrameFormat::vtu));
  CHECK_FALSE(morphcl::is_single_file(FrameFormat::msh));
  CHECK_FALSE(morphcl::carries_normals(FrameFormat::vtu));
  REQUIRE_ERROR(morphcl::make_output_spec("x.vtu", "msh", "s", tets, 2), Exit::usage, "x.vtu", "msh");

  // msh holds tetrahedra only; vtu triangle meshes too, but neither polygons nor skeletons.
  const Shape mesh = Mesh().shape("pyramid.obj");
  REQUIRE_ERROR(morphcl::make_output_spec("x.msh", "", "s", mesh, 2), Exit::usage,
                "pyramid.obj is a triangle mesh: msh frames hold tetrahedral meshes only", "vtu");
  REQUIRE_NOTHROW(morphcl::make_output_spec("x.vtu", "", "s", mesh, 2));
  REQUIRE_ERROR(morphcl::make_output_spec("x.msh", "", "s", test_polygon(), 2), Exit::usage, "2-D polygon",
                "use txt, svg");
  REQUIRE_ERROR(morphcl::make_output_spec("x.vtu", "", "s", test_polygon(), 2), Exit::usage, "2-D polygon",
                "cannot be written as vtu");
  Shape skeleton;
  skeleton.V = mesh.V;
  skeleton.E.resize(2, 2);
  skeleton.E << 0, 1, 1, 2;
  skeleton.source = "bones.obj";
  REQUIRE_ERROR(morphcl::make_output_spec("x.vtu", "", "s", skeleton, 2), Exit::usage, "skeleton",
                "use obj, npy, pc2 or mdd");
  REQUIRE_ERROR(morphcl::make_output_spec("x.msh", "", "s", skeleton, 2), Exit::usage, "skeleton",
                "use obj, npy, pc2 or mdd");
}

TEST_CASE("tet outputs: npy, pc2, mdd and usda frames of a tetrahedral mesh read back", "[io]") {
  const unsigned seed = test_seed(313);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const int n_vertices : {4, 93}) {
    const Shape shape = random_tet_mesh(rng, n_vertices);
    for (const char* format : {"npy", "pc2", "mdd"}) {
      INFO(format << ", " << n_vertices << " vertices");
      check_read_back<float>(format, shape, 3, rng);
    }
    TempDir dir;
    const std::vector<float> values = random_frames<float>(rng, shape, 2);
    const std::string path = dir.file("anim.usda");
    write_all(morphcl::make_output_spec(path, "", "s", shape, 2), shape, values, 2, 1);
    const morphcl::FrameData back = morphcl::read_frames(path);
    REQUIRE(back.n_vertices == n_vertices);
    REQUIRE(back.n_frames == 2);
    // The Mesh prim is the boundary surface, its points every vertex.
    REQUIRE(back.faces == morphcl::boundary_faces(shape.T));
    for (std::size_t k = 0; k < values.size(); ++k) REQUIRE(back.positions[k] == static_cast<double>(values[k]));
  }
}

TEST_CASE("check_correspondence: tetrahedron counts and tetrahedra are compared", "[io]") {
  const Shape a = two_tets("a.msh");
  Shape b = two_tets("b.vtu");
  b.V *= 3.0;
  REQUIRE_NOTHROW(morphcl::check_correspondence({a, b}));
  SECTION("count") {
    b.T.conservativeResize(1, 4);
    REQUIRE_ERROR(morphcl::check_correspondence({a, b}), Exit::data, "b.vtu: has 1 tetrahedra, a.msh has 2");
  }
  SECTION("a tetrahedron") {
    b.T(1, 3) = 0;
    REQUIRE_ERROR(morphcl::check_correspondence({a, a, b}), Exit::data,
                  "b.vtu: tetrahedron 1 is (1 2 3 0), a.msh's tetrahedron 1 is (1 2 3 4)", "counted from 0");
  }
  SECTION("a triangle mesh against a tetrahedral one") {
    Shape surface = a;
    surface.T.resize(0, 4);
    surface.F = morphcl::boundary_faces(a.T);
    surface.source = "s.obj";
    REQUIRE_ERROR(morphcl::check_correspondence({a, surface}), Exit::data, "s.obj: has 6 faces, a.msh has 0");
  }
}

namespace {

/// python3 with meshio, if there is one: $MORPHCL_PYTHON first, then python3 on the PATH.
std::string python_with_meshio() {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("MORPHCL_PYTHON")) candidates.emplace_back(env);
  candidates.emplace_back("python3");
  for (const std::string& python : candidates) {
    if (std::system((python + " -c \"import meshio\" > /dev/null 2>&1").c_str()) == 0) return python;
  }
  return "";
}

}  // namespace

TEST_CASE("tet outputs: meshio reads the vtu and msh frames", "[io]") {
  const std::string python = python_with_meshio();
  if (python.empty()) {
    skip("python3 with meshio not found (apt-get install python3-meshio, or set MORPHCL_PYTHON): .vtu and .msh "
         "frames are not checked with meshio");
    return;
  }
  const unsigned seed = test_seed(314);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  TempDir dir;
  // For each file: the point count, the points, the tetrahedron count and the tetrahedra, one value per line.
  const std::string script = dir.write("read.py",
                                       "import sys, meshio\n"
                                       "with open(sys.argv[1], 'w') as out:\n"
                                       "    for path in sys.argv[2:]:\n"
                                       "        m = meshio.read(path)\n"
                                       "        out.write('%d\\n' % len(m.points))\n"
                                       "        for x in m.points.ravel(): out.write(repr(float(x)) + '\\n')\n"
                                       "        tets = [c.data for c in m.cells if c.type == 'tetra']\n"
                                       "        out.write('%d\\n' % sum(len(t) for t in tets))\n"
                                       "        for t in tets:\n"
                                       "            for i in t.ravel(): out.write('%d\\n' % i)\n");
  for (const char* format : {"vtu", "msh"}) {
    for (const int n_vertices : {7, 93}) {
      INFO(format << ", " << n_vertices << " vertices");
      const Shape shape = random_tet_mesh(rng, n_vertices);
      constexpr int n_frames = 3;
      const std::vector<float> values = random_frames<float>(rng, shape, n_frames);
      const morphcl::OutputSpec spec =
          morphcl::make_output_spec(dir.file(std::string(format) + std::to_string(n_vertices)), format, "m", shape,
                                    n_frames);
      const std::vector<std::string> paths = write_all(spec, shape, values, n_frames, 2);
      std::string command = python + " " + script + " " + dir.file("result.txt");
      for (const std::string& p : paths) command += " " + p;
      REQUIRE(std::system(command.c_str()) == 0);
      std::istringstream in(read_bytes(dir.file("result.txt")));
      for (int f = 0; f < n_frames; ++f) {
        INFO("frame " << f);
        int points = 0;
        REQUIRE(in >> points);
        REQUIRE(points == n_vertices);
        for (int k = 0; k < n_vertices * 3; ++k) {
          double x = 0;
          REQUIRE(in >> x);
          REQUIRE(static_cast<float>(x) == values[static_cast<std::size_t>(f * n_vertices * 3 + k)]);
        }
        int n_tets = 0;
        REQUIRE(in >> n_tets);
        REQUIRE(n_tets == shape.n_tets());
        for (int t = 0; t < n_tets; ++t)
          for (int c = 0; c < 4; ++c) {
            int index = -1;
            REQUIRE(in >> index);
            REQUIRE(index == shape.T(t, c));
          }
      }
    }
  }
}
