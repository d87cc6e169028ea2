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
