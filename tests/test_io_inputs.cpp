// Inputs: read_shape's dispatch by extension, corresponding shapes, masks and weights, mutated shape files, and
// the frame readers on truncated and malformed files.
#include "test_io_support.hpp"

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
                ".obj, .off, .ply, .txt, .xy, .msh, .mesh, .node/.ele or .vtu");
  REQUIRE_ERROR(morphcl::read_shape(dir.write("noext", "")), Exit::usage, "noext", "no extension");
  const std::string missing = dir.file("missing.obj");
  REQUIRE_ERROR(morphcl::read_shape(missing), Exit::no_input, "cannot open " + missing + ": No such file or directory");
  REQUIRE_ERROR(morphcl::read_mask(missing, 3), Exit::no_input, "cannot open " + missing);
  REQUIRE_ERROR(morphcl::read_weights(missing, 3), Exit::no_input, "cannot open " + missing);
  fs::create_directory(dir.file("folder.obj"));
  REQUIRE_ERROR(morphcl::read_shape(dir.file("folder.obj")), Exit::no_input, "folder.obj");
}

TEST_CASE("read_shapes: every path in order, several at once, and the first failing path's error", "[io]") {
  TempDir dir;
  const Mesh mesh;
  std::vector<std::string> paths;
  for (int k = 0; k < 7; ++k) {
    Shape shape = mesh.shape("s.obj");
    shape.V *= 1.0 + k;  // each file its own coordinates, so that an order mix-up shows
    std::string text;
    for (int i = 0; i < shape.n_vertices(); ++i)
      text += "v " + std::to_string(shape.V(i, 0)) + " " + std::to_string(shape.V(i, 1)) + " " +
              std::to_string(shape.V(i, 2)) + "\n";
    for (int f = 0; f < shape.n_faces(); ++f)
      text += "f " + std::to_string(shape.F(f, 0) + 1) + " " + std::to_string(shape.F(f, 1) + 1) + " " +
              std::to_string(shape.F(f, 2) + 1) + "\n";
    paths.push_back(dir.write("s" + std::to_string(k) + (k % 2 ? ".obj" : ".OBJ"), text));
  }
  for (int at_once : {1, 2, 8}) {
    for (std::size_t n : {std::size_t(0), std::size_t(1), std::size_t(3), std::size_t(7)}) {
      INFO(n << " paths, " << at_once << " at once");
      const std::vector<std::string> some(paths.begin(), paths.begin() + static_cast<std::ptrdiff_t>(n));
      const std::vector<Shape> shapes = morphcl::read_shapes(some, at_once);
      REQUIRE(shapes.size() == n);
      for (std::size_t k = 0; k < n; ++k) {
        const Shape one = morphcl::read_shape(some[k]);
        CHECK(shapes[k].source == one.source);
        CHECK(shapes[k].V == one.V);
        CHECK(shapes[k].F == one.F);
      }
    }
  }
  // Two bad paths: the first one's error, whichever read finishes first.
  std::vector<std::string> bad = paths;
  bad[2] = dir.write("broken.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  bad[5] = dir.file("missing.obj");
  for (int at_once : {1, 2, 8}) {
    INFO(at_once << " at once");
    std::vector<std::string> worse = bad;
    REQUIRE_ERROR(morphcl::read_shapes(worse, at_once), Exit::data, "broken.obj");
    worse[1] = dir.file("gone.obj");
    REQUIRE_ERROR(morphcl::read_shapes(worse, at_once), Exit::no_input, "gone.obj");
  }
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

TEST_CASE("anim readers: truncated and malformed files name the byte or line and what was expected", "[io]") {
  TempDir dir;
  const unsigned seed = test_seed(108);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape mesh = random_shape(rng, 4, 3);
  const std::vector<float> values = random_frames<float>(rng, mesh, 3);
  for (const char* format : {"pc2", "mdd", "npy"}) {
    INFO(format);
    const std::string path = dir.file(std::string("whole.") + format);
    write_all(morphcl::make_output_spec(path, "", "s", mesh, 3), mesh, values, 3, 3);
    const std::string bytes = read_bytes(path);
    // Every strict prefix is an error that names a byte.
    for (std::size_t n = 0; n < bytes.size(); ++n) {
      const std::string cut = dir.write(std::string("cut.") + format, bytes.substr(0, n));
      INFO("cut to " << n << " bytes");
      require_error([&] { morphcl::read_frames(cut); }, Exit::data, {cut, "byte", "expected"});
    }
    const std::string longer = dir.write(std::string("long.") + format, bytes + "xxxx");
    require_error([&] { morphcl::read_frames(longer); }, Exit::data, {longer, "byte"});
  }
  {
    std::string bytes = read_bytes(dir.file("whole.pc2"));
    bytes[12] = 2;
    require_error([&] { morphcl::read_pc2(dir.write("v.pc2", bytes)); }, Exit::data, {"byte 12", "version 2"});
    bytes = read_bytes(dir.file("whole.pc2"));
    bytes[3] = 'X';
    require_error([&] { morphcl::read_pc2(dir.write("s.pc2", bytes)); }, Exit::data, {"byte 0", "POINTCACHE2"});
    bytes = read_bytes(dir.file("whole.pc2"));
    const float nan = std::nanf("");
    std::memcpy(&bytes[32 + 12 + 4], &nan, 4);
    require_error([&] { morphcl::read_pc2(dir.write("n.pc2", bytes)); }, Exit::data, {"byte 48", "not a finite"});
    bytes = read_bytes(dir.file("whole.pc2"));
    const std::int32_t negative = -1;
    std::memcpy(&bytes[16], &negative, 4);
    require_error([&] { morphcl::read_pc2(dir.write("c.pc2", bytes)); }, Exit::data, {"byte 16", "point count"});
  }
  const std::string usda = dir.file("whole.usda");
  write_all(morphcl::make_output_spec(usda, "", "s", mesh, 3), mesh, values, 3, 3);
  const std::string text = read_bytes(usda);
  const auto mutate = [&](const std::string& from, const std::string& to) {
    std::string changed = text;
    const std::size_t at = changed.find(from);
    REQUIRE(at != std::string::npos);
    changed.replace(at, from.size(), to);
    return dir.write("bad.usda", changed);
  };
  const auto line_of = [&](const std::string& what) {
    return ":" + std::to_string(1 + std::count(text.begin(), text.begin() + static_cast<long>(text.find(what)), '\n')) +
           ":";
  };
  require_error([&] { morphcl::read_usda(mutate("#usda 1.0", "#usda 2.0")); }, Exit::data, {":1:", "#usda 1.0"});
  require_error([&] { morphcl::read_usda(mutate("timeSamples = {", "timeSamples = [")); }, Exit::data,
                {line_of("timeSamples = {"), "expected '{'"});
  require_error([&] { morphcl::read_usda(mutate("), (", "), ")); }, Exit::data, {line_of("), ("), "expected '('"});
  require_error([&] { morphcl::read_usda(mutate("2: [(", "2: [(1, 2, 3), (")); }, Exit::data,
                {line_of("2: [("), "5 points, expected 4"});
  require_error([&] { morphcl::read_usda(mutate("faceVertexCounts = [3", "faceVertexCounts = [4")); }, Exit::data,
                {"adds up to"});
  require_error([&] { morphcl::read_usda(mutate("2: [(", "2: [(x")); }, Exit::data, {line_of("2: [("), "'x"});
  require_error([&] { morphcl::read_usda(dir.write("cut.usda", text.substr(0, text.size() / 2))); }, Exit::data,
                {"cut.usda:", "expected"});
  require_error([&] { morphcl::read_usda(dir.file("missing.usda")); }, Exit::no_input, {"missing.usda"});

  const std::string glb = dir.file("whole.glb");
  write_all(morphcl::make_output_spec(glb, "", "s", mesh, 3), mesh, values, 3, 3);
  const std::string glb_bytes = read_bytes(glb);
  for (const std::size_t n :
       {std::size_t{0}, std::size_t{11}, std::size_t{20}, glb_bytes.size() / 2, glb_bytes.size() - 4}) {
    INFO("GLB cut to " << n);
    require_error([&] { morphcl::read_glb(dir.write("cut.glb", glb_bytes.substr(0, n))); }, Exit::data, {"cut.glb"});
  }
  require_error([&] { morphcl::read_frames(dir.write("x.stl", "solid")); }, Exit::usage, {"x.stl", ".pc2"});
}
