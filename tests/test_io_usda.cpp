// USDA: a coordinate beyond float and face counts whose sum overflows.
#include "test_io_support.hpp"

TEST_CASE("usda: a coordinate beyond float and face counts whose sum overflows are errors", "[io]") {
  TempDir dir;
  const auto usda = [](const std::string& counts, const std::string& point) {
    return "#usda 1.0\n(\n    timeCodesPerSecond = 24\n)\ndef Mesh \"m\"\n{\n    int[] faceVertexCounts = [" + counts +
           "]\n    int[] faceVertexIndices = [0, 1, 2]\n    point3f[] points.timeSamples = {\n        1: [(0, 0, 0), "
           "(1, 0, 0), " +
           point + "],\n    }\n}\n";
  };
  const morphcl::FrameData good = morphcl::read_usda(dir.write("good.usda", usda("3", "(0, 1, 3.4028234e38)")));
  CHECK(good.positions.back() == static_cast<double>(std::numeric_limits<float>::max()));
  require_error([&] { morphcl::read_usda(dir.write("big.usda", usda("3", "(0, 1, 3.5e38)"))); }, Exit::data,
                {"big.usda:10:", "coordinate z of point 2", "float range"});
  require_error([&] { morphcl::read_usda(dir.write("small.usda", usda("3", "(-1e39, 1, 0)"))); }, Exit::data,
                {"small.usda:10:", "coordinate x of point 2", "float range"});
  require_error(
      [&] { morphcl::read_usda(dir.write("sum.usda", usda("9223372036854775807, 9223372036854775807", "(0, 1, 0)"))); },
      Exit::data, {"sum.usda", "adds up to more than the 3 corners"});
}

TEST_CASE("usda: the layer names its linear unit and every time sample has its extent", "[io]") {
  // UsdGeom's validators ask for metersPerUnit in the layer and an extent on a Mesh, animated with its points: each
  // time code's extent must be the bounds of that time code's points as point3f holds them.
  for (const int dim : {3, 2}) {
    for (const int n_frames : {1, 3, 17}) {
      const unsigned seed = morphcl_test::test_seed(700 + static_cast<unsigned>(dim * 100 + n_frames));
      INFO("seed " << seed << ", dim " << dim << ", " << n_frames << " frames");
      std::mt19937 rng(seed);
      const Shape shape = dim == 3 ? random_shape(rng, 93, 3) : test_polygon();
      TempDir dir;
      const std::vector<double> values = random_frames<double>(rng, shape, n_frames);
      const std::string path = dir.file("anim.usda");
      morphcl::OutputSpec spec = morphcl::make_output_spec(path, "", "s", shape, 40);
      for (int f = 0; f < n_frames; ++f) spec.frames.push_back(2 * f + 1);  // frame numbers 2, 4, ...
      write_all(spec, shape, values, n_frames, 2);
      const std::string text = read_bytes(path);
      const std::size_t layer_end = text.find("\n)\n");
      REQUIRE(layer_end != std::string::npos);
      CHECK(text.find("    metersPerUnit = 1\n") < layer_end);
      CHECK(text.find("    upAxis = \"Y\"\n") < layer_end);
      const morphcl::FrameData back = morphcl::read_usda(path);
      REQUIRE(back.n_frames == n_frames);
      const std::size_t extents = text.find("float3[] extent.timeSamples = {\n");
      REQUIRE(extents != std::string::npos);
      REQUIRE(extents > text.find("point3f[] points.timeSamples"));
      std::istringstream lines(text.substr(extents));
      std::string line;
      std::getline(lines, line);  // the opening line
      for (int f = 0; f < n_frames; ++f) {
        INFO("frame " << f);
        REQUIRE(std::getline(lines, line));
        double code = 0, lo[3], hi[3];
        REQUIRE(std::sscanf(line.c_str(), " %lf: [(%lf, %lf, %lf), (%lf, %lf, %lf)],", &code, &lo[0], &lo[1], &lo[2],
                            &hi[0], &hi[1], &hi[2]) == 7);
        CHECK(code == back.times[static_cast<std::size_t>(f)]);
        CHECK(code == 2 * f + 2);
        for (int c = 0; c < 3; ++c) {
          double want_lo = 0, want_hi = 0;
          for (int i = 0; i < back.n_vertices; ++i) {
            const double v = back.positions[(static_cast<std::size_t>(f) * back.n_vertices + i) * 3 + c];
            want_lo = i ? std::min(want_lo, v) : v;
            want_hi = i ? std::max(want_hi, v) : v;
          }
          // The text is the shortest that reads back as the float; point3f's are read the same way.
          CHECK(static_cast<double>(static_cast<float>(lo[c])) == want_lo);
          CHECK(static_cast<double>(static_cast<float>(hi[c])) == want_hi);
        }
      }
      REQUIRE(std::getline(lines, line));
      CHECK(line == "    }");
    }
  }
}
