// Shards: the ranges cover a run exactly once, a shard file records its run, and merging the shards of a run gives
// the bytes one writer gives for the whole run, in every single-file format and precision; bad sets of shards are
// refused by name, before anything is written.
#include "test_io_support.hpp"

#include "morphcl/io/shard.hpp"

using namespace morphcl_io_test;
using morphcl::OutputSpec;
using morphcl::Precision;

namespace {

/// The bytes a file holds, or "" when it does not exist.
std::string bytes_of(const std::string& path) { return fs::exists(path) ? read_bytes(path) : std::string(); }

/// A run of a random shape: its frames (in T), optional normals, and the selection (global frames) they are.
template <typename T>
struct Run {
  Shape shape;
  std::vector<int> selection;
  int n_total = 0;
  std::vector<T> values, normals;
};

template <typename T>
Run<T> random_run(std::mt19937& rng, int n_vertices, int dim, int n_total, bool sparse, bool with_normals) {
  Run<T> run;
  run.shape = random_shape(rng, n_vertices, dim);
  run.n_total = n_total;
  for (int k = 0; k < n_total; ++k)
    if (!sparse || k % 3 != 1 || k == n_total - 1) run.selection.push_back(k);
  const int n = static_cast<int>(run.selection.size());
  run.values = random_frames<T>(rng, run.shape, n);
  if (with_normals) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (std::size_t k = 0; k < static_cast<std::size_t>(n) * n_vertices * 3; ++k)
      run.normals.push_back(static_cast<T>(u(rng)));
  }
  return run;
}

template <typename T>
OutputSpec whole_spec(const std::string& path, const std::string& format, const Run<T>& run) {
  OutputSpec spec = morphcl::make_output_spec(path, format, "s", run.shape, run.n_total);
  spec.frames = run.selection;
  spec.normals = !run.normals.empty();
  spec.fps = 30;
  spec.resume_precision = std::is_same_v<T, double> ? Precision::f64 : Precision::f32;
  return spec;
}

/// Writes frames [first, first + count) of the run's selection through `writer` (whose frame 0 is `first`) in
/// blocks of random sizes.
template <typename T>
void write_part(morphcl::FrameWriter& writer, const Run<T>& run, int first, int count, std::mt19937& rng) {
  std::uniform_int_distribution<int> size(1, 4);
  for (int done = 0; done < count;) {
    const int n = std::min(size(rng), count - done);
    writer.write(block_of(run.values, run.shape, done, n, first + done, run.normals.empty() ? nullptr : &run.normals));
    done += n;
  }
}

/// One writer's bytes for the whole run.
template <typename T>
std::string one_writer(const TempDir& dir, const std::string& format, const Run<T>& run, std::mt19937& rng) {
  const OutputSpec spec = whole_spec(dir.file("one." + format), format, run);
  morphcl::FrameWriter writer(spec, run.shape, static_cast<int>(run.selection.size()));
  write_part(writer, run, 0, static_cast<int>(run.selection.size()), rng);
  writer.finish();
  return bytes_of(spec.pattern);
}

/// Writes the `count` shards of the run to `output`'s shard files; returns their paths (in index order).
template <typename T>
std::vector<std::string> write_shards(const std::string& output, const std::string& format, const Run<T>& run,
                                      int count, std::mt19937& rng, const std::string& key = "key-of-the-run") {
  std::vector<std::string> paths;
  for (int i = 1; i <= count; ++i) {
    const OutputSpec spec = morphcl::shard_spec(whole_spec(output, format, run), run.n_total, i, count, key);
    const morphcl::ShardRange range = morphcl::shard_range(static_cast<int>(run.selection.size()), i, count);
    REQUIRE(spec.pattern == morphcl::shard_path(output, i, count));
    REQUIRE(spec.frames == std::vector<int>(run.selection.begin() + range.first,
                                            run.selection.begin() + range.first + range.n_frames));
    morphcl::FrameWriter writer(spec, run.shape, range.n_frames);
    write_part(writer, run, range.first, range.n_frames, rng);
    REQUIRE(writer.finish() == std::vector<std::string>{spec.pattern});
    paths.push_back(spec.pattern);
  }
  return paths;
}

}  // namespace

TEST_CASE("shards: the ranges are contiguous, in order, cover every frame once and differ by at most one",
          "[io][shard]") {
  for (const int n : {1, 3, 7, 17, 93, 100003}) {
    for (const int count : {1, 2, 3, 7, 16, 93, n}) {
      if (count > n) continue;
      INFO(n << " frames in " << count << " shards");
      int next = 0, shortest = n, longest = 0;
      for (int i = 1; i <= count; ++i) {
        const morphcl::ShardRange r = morphcl::shard_range(n, i, count);
        REQUIRE(r.first == next);
        REQUIRE(r.n_frames >= 1);
        next += r.n_frames;
        shortest = std::min(shortest, r.n_frames);
        longest = std::max(longest, r.n_frames);
      }
      REQUIRE(next == n);
      REQUIRE(longest - shortest <= 1);
    }
  }
  REQUIRE_ERROR(morphcl::shard_range(5, 0, 3), Exit::usage, "1 <= I <= N");
  REQUIRE_ERROR(morphcl::shard_range(5, 4, 3), Exit::usage, "1 <= I <= N");
  REQUIRE_ERROR(morphcl::shard_range(2, 1, 3), Exit::usage, "the run has 2 frames, so at most 2 shards");
}

TEST_CASE("shards: I/N parses in decimal with 1 <= I <= N, and shard files sort by their padded index",
          "[io][shard]") {
  int index = 0, count = 0;
  morphcl::parse_shard("3/16", index, count);
  CHECK(index == 3);
  CHECK(count == 16);
  morphcl::parse_shard("1/1", index, count);
  CHECK((index == 1 && count == 1));
  for (const std::string bad : {"", "3", "3/", "/3", "0/3", "4/3", "a/b", "-1/3", "1/3/4", "0x1/3", " 1/3", "1e1/20"}) {
    INFO("'" << bad << "'");
    REQUIRE_ERROR(morphcl::parse_shard(bad, index, count), Exit::usage, "--shard '" + bad + "'", "I/N");
  }
  CHECK(morphcl::shard_path("out/frames.pc2", 3, 16) == "out/frames.pc2.shard-03-of-16");
  CHECK(morphcl::shard_path("f.npy", 7, 7) == "f.npy.shard-7-of-7");
  CHECK(morphcl::shard_path("f.npy", 1, 100) == "f.npy.shard-001-of-100");
}

TEST_CASE("shards: merged shards are the bytes of one writer, in every single-file format and precision",
          "[io][shard]") {
  const unsigned seed = test_seed(1401);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  struct Case {
    std::string format;
    int dim;
    bool normals;
  };
  const std::vector<Case> cases = {{"pc2", 3, false}, {"npy", 3, false}, {"npy", 2, false}, {"mdd", 3, false},
                                   {"usda", 3, false}, {"usda", 2, false}, {"glb", 3, false}, {"glb", 3, true},
                                   {"pc2", 2, false}};
  for (const Case& c : cases) {
    for (const bool sparse : {false, true}) {
      for (const int n_total : {1, 3, 17}) {
        for (const int count : {1, 2, 3, 17}) {
          if (count > n_total) continue;
          INFO(c.format << " " << c.dim << "-D" << (c.normals ? " with normals" : "") << ", " << n_total
                        << " frames" << (sparse ? " (a sparse selection)" : "") << " in " << count << " shards");
          TempDir dir;
          const int n_vertices = c.dim == 3 ? 49 : 7;
          const auto check = [&](auto run) {
            if (static_cast<std::size_t>(count) > run.selection.size()) return;
            const std::string expected = one_writer(dir, c.format, run, rng);
            const std::string output = dir.file("merged." + c.format);
            std::vector<std::string> shards = write_shards(output, c.format, run, count, rng);
            std::shuffle(shards.begin(), shards.end(), rng);
            const std::uint64_t read = morphcl::merge_shards(output, shards);
            CHECK(read > 0);
            REQUIRE(bytes_of(output) == expected);
            REQUIRE(no_part_files(dir));
            for (const auto& shard : shards) CHECK(fs::exists(shard));  // merge keeps them
            CHECK(morphcl::find_shards(output).size() == static_cast<std::size_t>(count));
          };
          check(random_run<float>(rng, n_vertices, c.dim, n_total, sparse, c.normals));
          check(random_run<double>(rng, n_vertices, c.dim, n_total, sparse, c.normals));
        }
      }
    }
  }
}

TEST_CASE("shards: shards of a tetrahedral mesh merge into one writer's bytes (usda's surface included)",
          "[io][shard]") {
  const unsigned seed = test_seed(1402);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const char* format : {"usda", "pc2", "npy", "mdd"}) {
    INFO(format);
    TempDir dir;
    Run<float> run;
    run.shape = random_tet_mesh(rng, 23);
    run.n_total = 5;
    run.selection = {0, 1, 2, 3, 4};
    run.values = random_frames<float>(rng, run.shape, 5);
    const std::string expected = one_writer(dir, format, run, rng);
    const std::string output = dir.file(std::string("merged.") + format);
    morphcl::merge_shards(output, write_shards(output, format, run, 2, rng));
    REQUIRE(bytes_of(output) == expected);
  }
}

TEST_CASE("shards: a shard file says which run and frames it holds", "[io][shard]") {
  const unsigned seed = test_seed(1402);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  TempDir dir;
  const Run<float> run = random_run<float>(rng, 93, 3, 17, true, false);
  const auto shards = write_shards(dir.file("f.pc2"), "pc2", run, 3, rng, "0123456789abcdef");
  const morphcl::ShardInfo info = morphcl::read_shard_info(shards[1]);
  CHECK(info.index == 2);
  CHECK(info.count == 3);
  CHECK(info.key == "0123456789abcdef");
  CHECK(info.format == FrameFormat::pc2);
  CHECK(info.precision == Precision::f32);
  CHECK(info.n_vertices == 93);
  CHECK(info.dim == 3);
  CHECK_FALSE(info.normals);
  CHECK(info.fps == 30);
  CHECK(info.n_total == 17);
  CHECK(info.run_frames == run.selection);
  const morphcl::ShardRange range = morphcl::shard_range(static_cast<int>(run.selection.size()), 2, 3);
  CHECK(info.first == range.first);
  CHECK(info.n_frames == range.n_frames);
  CHECK(info.faces == run.shape.F);
  CHECK(info.frame_bytes == 93u * 3 * 4);
  CHECK(fs::file_size(shards[1]) == info.data_offset + info.frame_bytes * static_cast<std::uint64_t>(info.n_frames));
}

TEST_CASE("shards: merge refuses a missing, duplicated, foreign, truncated or damaged shard, writing nothing",
          "[io][shard]") {
  const unsigned seed = test_seed(1403);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  TempDir dir;
  const Run<float> run = random_run<float>(rng, 49, 3, 17, false, false);
  const std::string out = dir.file("f.npy");
  const auto shards = write_shards(out, "npy", run, 3, rng);
  const auto merged_nothing = [&] {
    CHECK_FALSE(fs::exists(out));
    CHECK(no_part_files(dir));
  };

  REQUIRE_ERROR(morphcl::merge_shards(out, {shards[0], shards[2]}), Exit::no_input, "1 of 3 shards missing",
                "f.npy.shard-2-of-3");
  merged_nothing();
  REQUIRE_ERROR(morphcl::merge_shards(out, {}), Exit::no_input, "no shards");
  REQUIRE_ERROR(morphcl::merge_shards(out, {shards[0], shards[1], shards[2], shards[1]}), Exit::data,
                "shard 2 of 3 is given twice");
  merged_nothing();

  // A shard of another run: the same frames under another key, and a run with another frame count.
  const std::string other = dir.file("other.npy");
  const auto foreign = write_shards(other, "npy", run, 3, rng, "another-key");
  REQUIRE_ERROR(morphcl::merge_shards(out, {shards[0], foreign[1], shards[2]}), Exit::data, foreign[1],
                "a shard of another run than " + shards[0]);
  merged_nothing();
  const auto four = write_shards(dir.file("four.npy"), "npy", run, 4, rng);
  REQUIRE_ERROR(morphcl::merge_shards(out, {shards[0], four[1], shards[2]}), Exit::data, four[1],
                "the shard count (4, not 3)");
  merged_nothing();

  // Truncated, longer, not a shard at all, a damaged header.
  const std::string whole = read_bytes(shards[1]);
  const auto rewrite = [&](const std::string& bytes) {
    std::ofstream(shards[1], std::ios::binary | std::ios::trunc) << bytes;
  };
  rewrite(whole.substr(0, whole.size() - 5));
  REQUIRE_ERROR(morphcl::merge_shards(out, shards), Exit::data, shards[1], "the shard is truncated");
  merged_nothing();
  rewrite(whole + "x");
  REQUIRE_ERROR(morphcl::merge_shards(out, shards), Exit::data, shards[1], "longer than its frames");
  rewrite(whole.substr(0, 30));
  REQUIRE_ERROR(morphcl::merge_shards(out, shards), Exit::data, shards[1], "damaged or truncated");
  rewrite("NUMPY and something else entirely");
  REQUIRE_ERROR(morphcl::merge_shards(out, shards), Exit::data, shards[1], "byte 0", "not a morphcl shard");
  std::string damaged = whole;
  damaged[24] = 9;  // the index (byte 24), now 9, more than the count (byte 28)
  rewrite(damaged);
  REQUIRE_ERROR(morphcl::merge_shards(out, shards), Exit::data, shards[1] + ": byte 28", "the shard count is 3",
                "expected 9 to");
  merged_nothing();
  rewrite(whole);
  fs::remove(shards[1]);
  REQUIRE_ERROR(morphcl::merge_shards(out, shards), Exit::no_input, shards[1]);

  // The output must be a file of the shards' format, and none of them.
  rewrite(whole);
  REQUIRE_ERROR(morphcl::merge_shards(dir.file("f.pc2"), shards), Exit::usage, "not a .npy file");
  REQUIRE_ERROR(morphcl::merge_shards(shards[0], shards), Exit::usage, "is one of the shards");
  REQUIRE_ERROR(morphcl::merge_shards(dir.path().string(), shards), Exit::usage, "is a folder");
  merged_nothing();
  REQUIRE_NOTHROW(morphcl::merge_shards(out, shards));
  CHECK(fs::exists(out));
}

TEST_CASE("shards: a merge asked to stop ends with nothing written", "[io][shard]") {
  const unsigned seed = test_seed(1404);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  TempDir dir;
  const Run<double> run = random_run<double>(rng, 49, 3, 7, false, false);
  const std::string out = dir.file("f.mdd");
  const auto shards = write_shards(out, "mdd", run, 2, rng);
  int asked = 0;
  CHECK_THROWS_AS(morphcl::merge_shards(out, shards, [&] { return ++asked > 1; }), morphcl::StopRequested);
  CHECK(asked >= 2);
  CHECK_FALSE(fs::exists(out));
  CHECK(no_part_files(dir));
}

TEST_CASE("shards: a sequence format has no shard files", "[io][shard]") {
  TempDir dir;
  const Shape shape = Mesh{}.shape("pyramid.obj");
  const OutputSpec spec = morphcl::make_output_spec(dir.file("f.obj"), "", "s", shape, 5);
  REQUIRE_ERROR(morphcl::shard_spec(spec, 5, 1, 2, "k"), Exit::usage, "obj sequence needs no shard files");
}
