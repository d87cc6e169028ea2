// PC2: Blender's header and frame offsets, and counts whose bytes pass 2^64.
#include "test_io_support.hpp"

TEST_CASE("pc2: the header is Blender's and frame k starts at byte 32 + 12 V k", "[io]") {
  TempDir dir;
  const unsigned seed = test_seed(103);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const int n_vertices : {1, 7, 93}) {
    const Shape mesh = random_shape(rng, n_vertices, 3);
    constexpr int n_frames = 17;
    const std::vector<double> values = random_frames<double>(rng, mesh, n_frames);
    const std::string path = dir.file("p.pc2");
    write_all(morphcl::make_output_spec(path, "", "s", mesh, n_frames), mesh, values, n_frames, 5);
    const std::string bytes = read_bytes(path);
    REQUIRE(bytes.size() == 32 + static_cast<std::size_t>(12) * n_vertices * n_frames);
    CHECK(bytes.compare(0, 12, std::string("POINTCACHE2\0", 12)) == 0);
    std::int32_t version = 0, points = 0, samples = 0;
    float start = 0, rate = 0;
    std::memcpy(&version, bytes.data() + 12, 4);
    std::memcpy(&points, bytes.data() + 16, 4);
    std::memcpy(&start, bytes.data() + 20, 4);
    std::memcpy(&rate, bytes.data() + 24, 4);
    std::memcpy(&samples, bytes.data() + 28, 4);
    CHECK(version == 1);
    CHECK(points == n_vertices);
    CHECK(start == 1.0f);
    CHECK(rate == 1.0f);
    CHECK(samples == n_frames);
    for (const int k : {0, 1, 8, 16}) {
      for (int i = 0; i < n_vertices; ++i)
        for (int c = 0; c < 3; ++c) {
          float v = 0;
          std::memcpy(&v, bytes.data() + 32 + 12 * (static_cast<std::size_t>(n_vertices) * k + i) + 4 * c, 4);
          REQUIRE(v == static_cast<float>(stored(values, mesh, k, i, c)));
        }
    }
  }
}

namespace {

/// A PC2 header with the given counts, followed by `frame_bytes` bytes of float zeros.
std::string pc2_bytes(std::int32_t points, std::int32_t samples, std::size_t frame_bytes) {
  std::string bytes("POINTCACHE2\0", 12);
  const auto word = [&](auto value) {
    char raw[4];
    std::memcpy(raw, &value, 4);
    bytes.append(raw, 4);
  };
  word(std::int32_t{1});
  word(points);
  word(1.0f);
  word(24.0f);
  word(samples);
  return bytes + std::string(frame_bytes, '\0');
}

}  // namespace

TEST_CASE("pc2: counts whose bytes pass 2^64, and samples of no points, are errors without the memory", "[io]") {
  TempDir dir;
  // 718524582 samples of 2139423913 points are 2^64 + 776 bytes: a product that wraps would expect 776.
  require_error([&] { morphcl::read_pc2(dir.write("wrap.pc2", pc2_bytes(2139423913, 718524582, 776))); }, Exit::data,
                {"wrap.pc2", "byte 32", "expected frame 0 of 718524582"});
  // A 32-byte file of a billion samples of no points would need 8 GB of times.
  require_error([&] { morphcl::read_pc2(dir.write("empty.pc2", pc2_bytes(0, 1000000000, 0))); }, Exit::data,
                {"empty.pc2", "byte 28", "1000000000 samples of 0 points"});
  const morphcl::FrameData none = morphcl::read_pc2(dir.write("none.pc2", pc2_bytes(0, 0, 0)));
  CHECK(none.n_frames == 0);
  const morphcl::FrameData one = morphcl::read_pc2(dir.write("one.pc2", pc2_bytes(1, 2, 24)));
  CHECK(one.n_frames == 2);
  CHECK(one.positions == std::vector<double>(6, 0.0));
}
