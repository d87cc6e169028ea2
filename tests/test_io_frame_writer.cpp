// FrameWriter: every format round-trips, frame files final once written, failures that leave nothing behind,
// blocks in order, global frame numbers, normals.
#include "test_io_support.hpp"

#include <sys/resource.h>

#include <csignal>

TEST_CASE("writer: every format round-trips through our readers", "[io]") {
  const Shape mesh = Mesh().shape("pyramid.obj");
  for (const char* format : {"obj", "off", "ply"}) {
    INFO("format " << format);
    check_round_trip<float>(format, mesh);
    check_round_trip<double>(format, mesh);
  }
  check_round_trip<float>("txt", test_polygon());
  check_round_trip<double>("txt", test_polygon());
}

TEST_CASE("writer: each frame file is final as soon as it is written, under the run's claim", "[io]") {
  TempDir dir;
  const Shape mesh = Mesh().shape("pyramid.obj");
  const std::vector<double> values = moving_frames<double>(mesh, 3);
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("f.obj"), "", "", mesh, 3);
  morphcl::FrameWriter writer(spec, mesh, 3);
  REQUIRE(dir.list() == std::vector<std::string>{".f.%04d.obj.lock"});
  write_in_blocks(writer, values, mesh, 3, 1, 2);
  REQUIRE(dir.list() == std::vector<std::string>{".f.%04d.obj.lock", "f.0001.obj", "f.0002.obj"});
  // A second writer of the same output (another run) is refused while this one holds it.
  REQUIRE_ERROR(morphcl::FrameWriter(spec, mesh, 3), Exit::cant_create, "being written by another morphcl run");
  morphcl::FrameBlock last;
  last.first_frame = 2;
  last.n_frames = 1;
  last.n_vertices = mesh.n_vertices();
  last.dim = 3;
  last.f64 = values.data() + 2 * static_cast<std::size_t>(mesh.n_vertices()) * 3;
  writer.write(last);
  const std::vector<std::string> paths = writer.finish();
  REQUIRE(paths == std::vector<std::string>{dir.file("f.0001.obj"), dir.file("f.0002.obj"), dir.file("f.0003.obj")});
  REQUIRE(dir.list() == std::vector<std::string>{"f.0001.obj", "f.0002.obj", "f.0003.obj"});
  const std::string obj = read_bytes(paths[0]);
  CHECK(obj.compare(0, 2, "v ") == 0);
  CHECK(obj.find("\nf 1 4 3\n") != std::string::npos);
}

namespace {

/// While alive, the process may write files of at most `bytes`: past that, write(2) fails with EFBIG, as it fails
/// with ENOSPC on a full disk (SIGXFSZ ignored, so the call returns the error instead of the signal ending us).
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    REQUIRE(getrlimit(RLIMIT_FSIZE, &saved_) == 0);
    previous_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit limit = saved_;
    limit.rlim_cur = std::min(bytes, saved_.rlim_max);
    REQUIRE(setrlimit(RLIMIT_FSIZE, &limit) == 0);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, previous_);
  }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

 private:
  rlimit saved_{};
  void (*previous_)(int) = SIG_DFL;
};

}  // namespace

TEST_CASE("writer: a write that fails mid-file names the file and the reason, and leaves nothing behind", "[io]") {
  const Shape sphere = morphcl::icosphere(4);  // 2562 vertices: 30 KiB a float frame, about 90 KiB as OBJ text
  constexpr int n_frames = 8;
  const std::vector<float> values = moving_frames<float>(sphere, n_frames);
  for (const char* name : {"f.npy", "f.pc2", "f.mdd", "f.%04d.obj", "f.%04d.ply"}) {
    INFO(name);
    TempDir dir;
    const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file(name), "", "f", sphere, n_frames);
    const bool single = morphcl::is_single_file(spec.format);
    {
      morphcl::FrameWriter writer(spec, sphere, n_frames);
      const FileSizeLimit limit(64 * 1024);
      // A single file passes 64 KiB in its third frame, a sequence within its first frame file (OBJ text and
      // PLY's faces make a frame file of about 90 KiB).
      const std::string temporary = single ? dir.file(name) : dir.file("f.0001.");
      const auto write_all = [&] {
        write_in_blocks(writer, values, sphere, n_frames, 2);
        writer.finish();
      };
      REQUIRE_ERROR(write_all(), Exit::io, "cannot write " + temporary, ".part-", std::strerror(EFBIG));
    }
    // A single file is whole or absent; a sequence keeps the frames it finished, and no temporary stays.
    CHECK(no_part_files(dir));
    for (const std::string& left : dir.list()) {
      INFO("left: " << left);
      CHECK(!single);
      CHECK(left.find(".lock") == std::string::npos);
      CHECK(fs::file_size(dir.file(left)) <= 64 * 1024);
    }
  }
}

TEST_CASE("writer: a writer destroyed without finish keeps complete frames and no temporary", "[io]") {
  const Shape mesh = Mesh().shape("pyramid.obj");
  const std::vector<float> values = moving_frames<float>(mesh, 4);
  for (const char* format : {"obj", "ply", "off", "npy"}) {
    INFO("format " << format);
    TempDir dir;
    {
      const morphcl::OutputSpec spec =
          morphcl::make_output_spec(dir.file(std::string("out.") + format), "", "", mesh, 4);
      morphcl::FrameWriter writer(spec, mesh, 4);
      write_in_blocks(writer, values, mesh, 4, 2, 2);
      REQUIRE_FALSE(dir.list().empty());
    }
    if (std::string(format) == "npy") {
      REQUIRE(dir.list().empty());  // a single file is whole or absent
    } else {
      REQUIRE(dir.list() == std::vector<std::string>{std::string("out.0001.") + format, std::string("out.0002.") + format});
    }
  }
}

TEST_CASE("writer: missing frames are an io error", "[io]") {
  TempDir dir;
  const Shape mesh = Mesh().shape("pyramid.obj");
  const std::vector<float> values = moving_frames<float>(mesh, 4);
  SECTION("npy: nothing is kept") {
    const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("out.npy"), "", "", mesh, 4);
    morphcl::FrameWriter writer(spec, mesh, 4);
    write_in_blocks(writer, values, mesh, 4, 2, 2);
    REQUIRE_ERROR(writer.finish(), Exit::io, "out.npy", "2 of 4 frames");
    REQUIRE(dir.list().empty());
  }
  SECTION("a sequence: the complete frames are kept, no .part is left") {
    const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("out.off"), "", "", mesh, 4);
    morphcl::FrameWriter writer(spec, mesh, 4);
    write_in_blocks(writer, values, mesh, 4, 1, 3);
    REQUIRE_ERROR(writer.finish(), Exit::io, "3 of 4 frames");
    REQUIRE(dir.list() == std::vector<std::string>{"out.0001.off", "out.0002.off", "out.0003.off"});
  }
}

TEST_CASE("writer: outputs that cannot be created are cant_create errors", "[io]") {
  TempDir dir;
  const Shape mesh = Mesh().shape("pyramid.obj");
  const std::vector<double> values = moving_frames<double>(mesh, 2);
  const std::string missing = dir.file("missing");
  // The claim (a lock file beside the output) is the first file a writer creates.
  const morphcl::OutputSpec spec = morphcl::make_output_spec(missing + "/f.%02d.ply", "", "", mesh, 2);
  REQUIRE_ERROR(morphcl::FrameWriter(spec, mesh, 2), Exit::cant_create,
                "cannot create the lock file " + missing + "/.f.%02d.ply.lock", "No such file or directory");
  const morphcl::OutputSpec npy = morphcl::make_output_spec(missing + "/f.npy", "", "", mesh, 2);
  REQUIRE_ERROR(morphcl::FrameWriter(npy, mesh, 2), Exit::cant_create, "cannot create the lock file",
                missing + "/f.npy");
  REQUIRE(dir.list().empty());
  (void)values;
}

TEST_CASE("writer: blocks must come in order and fit the topology", "[io]") {
  TempDir dir;
  const Shape mesh = Mesh().shape("pyramid.obj");
  const std::vector<double> values = moving_frames<double>(mesh, 4);
  const morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("o.obj"), "", "", mesh, 4);
  morphcl::FrameWriter writer(spec, mesh, 4);
  morphcl::FrameBlock block;
  block.n_frames = 1;
  block.n_vertices = mesh.n_vertices();
  block.f64 = values.data();
  block.first_frame = 1;
  REQUIRE_ERROR(writer.write(block), Exit::software, "start at frame 0");
  block.first_frame = 0;
  block.n_vertices = 4;
  REQUIRE_ERROR(writer.write(block), Exit::software, "expected 5");
  block.n_vertices = mesh.n_vertices();
  block.n_frames = 5;
  REQUIRE_ERROR(writer.write(block), Exit::software, "of 4");
  Shape polygon = test_polygon();
  REQUIRE_ERROR(morphcl::FrameWriter(spec, polygon, 4), Exit::usage, "polygon");
}

TEST_CASE("anim: every single-file format reads back the frames written, in float and double", "[io]") {
  const unsigned seed = test_seed(101);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const int n_vertices : {1, 7, 93}) {
    for (const int n_frames : {1, 3, 17}) {
      const Shape mesh = random_shape(rng, n_vertices, 3);
      const Shape polygon = random_shape(rng, std::max(3, n_vertices), 2);
      for (const char* format : {"pc2", "mdd", "glb", "usda", "npy"}) {
        INFO("format " << format << ", " << n_vertices << " vertices, " << n_frames << " frames");
        check_read_back<float>(format, mesh, n_frames, rng);
        check_read_back<double>(format, mesh, n_frames, rng);
        if (std::string(format) != "glb") {
          check_read_back<float>(format, polygon, n_frames, rng);
          check_read_back<double>(format, polygon, n_frames, rng);
        }
      }
    }
  }
}

TEST_CASE("frames: sequence files are named by their global frame, single files record it", "[io]") {
  TempDir dir;
  const unsigned seed = test_seed(106);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape mesh = random_shape(rng, 7, 3);
  const std::vector<int> selection = {2, 5, 9};
  const std::vector<double> values = random_frames<double>(rng, mesh, 3);
  morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("seq"), "obj", "frame", mesh, 10);
  spec.frames = selection;
  const auto paths = write_all(spec, mesh, values, 3, 2);
  const fs::path seq = dir.file("seq");
  CHECK(paths == std::vector<std::string>{(seq / "frame.0003.obj").string(), (seq / "frame.0006.obj").string(),
                                          (seq / "frame.0010.obj").string()});
  // Frame 2 of the selection is global frame 9: the file holds the third block of values.
  const Shape third = morphcl::read_shape(paths[2]);
  CHECK(third.V(0, 0) == values[2 * 7 * 3]);

  // A complete file is never rewritten: frames_not_written skips it.
  CHECK(morphcl::frames_not_written(spec, {0, 2, 3, 5, 9}) == std::vector<int>{0, 3});

  morphcl::OutputSpec pc2 = morphcl::make_output_spec(dir.file("a.pc2"), "", "s", mesh, 10);
  pc2.frames = {2, 4, 6};
  write_all(pc2, mesh, values, 3, 3);
  const morphcl::FrameData back = morphcl::read_pc2(dir.file("a.pc2"));
  CHECK(back.times == std::vector<double>{3, 5, 7});  // start = frame number 3, sample rate 2
  CHECK(morphcl::frames_not_written(pc2, {1, 2}).empty());

  morphcl::OutputSpec mdd = morphcl::make_output_spec(dir.file("a.mdd"), "", "s", mesh, 10);
  mdd.frames = selection;
  mdd.fps = 10.0;
  write_all(mdd, mesh, values, 3, 1);
  const morphcl::FrameData times = morphcl::read_mdd(dir.file("a.mdd"));
  REQUIRE(times.times.size() == 3);
  // Frame numbers 3, 6 and 10 at 10 frames per second.
  CHECK(times.times[0] == Approx(0.3));
  CHECK(times.times[1] == Approx(0.6));
  CHECK(times.times[2] == Approx(1.0));

  morphcl::OutputSpec usda = morphcl::make_output_spec(dir.file("a.usda"), "", "s", mesh, 10);
  usda.frames = selection;
  write_all(usda, mesh, values, 3, 2);
  const std::string text = read_bytes(dir.file("a.usda"));
  CHECK(text.find("startTimeCode = 3\n") != std::string::npos);
  CHECK(text.find("endTimeCode = 10\n") != std::string::npos);
  CHECK(morphcl::read_usda(dir.file("a.usda")).times == std::vector<double>{3, 6, 10});

  morphcl::OutputSpec wrong = spec;
  wrong.frames = {3, 2, 5};
  require_error([&] { morphcl::FrameWriter(wrong, mesh, 3); }, Exit::software, {"increase"});
  wrong.frames = {1, 2};
  require_error([&] { morphcl::FrameWriter(wrong, mesh, 3); }, Exit::software, {"2 frames"});
}

TEST_CASE("normals: OBJ writes vn and f a//a, PLY nx ny nz, and formats without normals refuse them", "[io]") {
  TempDir dir;
  const unsigned seed = test_seed(107);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Shape mesh = random_shape(rng, 16, 3);
  const std::vector<float> values = random_frames<float>(rng, mesh, 2);
  std::vector<float> normals;
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (std::size_t k = 0; k < values.size(); ++k) normals.push_back(u(rng));
  for (const char* format : {"obj", "ply"}) {
    INFO(format);
    morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file(format), format, "f", mesh, 2);
    spec.normals = true;
    const auto paths = write_all(spec, mesh, values, 2, 1, &normals);
    REQUIRE(paths.size() == 2);
    for (int f = 0; f < 2; ++f) {
      const Shape back = morphcl::read_shape(paths[static_cast<std::size_t>(f)]);
      REQUIRE(back.F == mesh.F);
      for (int i = 0; i < mesh.n_vertices(); ++i)
        for (int c = 0; c < 3; ++c) REQUIRE(static_cast<float>(back.V(i, c)) == values[(f * 16 + i) * 3 + c]);
      const std::string bytes = read_bytes(paths[static_cast<std::size_t>(f)]);
      std::vector<float> written;
      if (std::string(format) == "obj") {
        std::istringstream lines(bytes);
        std::string line;
        int faces = 0;
        while (std::getline(lines, line)) {
          if (line.rfind("vn ", 0) == 0) {
            std::istringstream in(line.substr(3));
            float x = 0;
            while (in >> x) written.push_back(x);
          }
          if (line.rfind("f ", 0) == 0) {
            ++faces;
            std::istringstream in(line.substr(2));
            std::string corner;
            while (in >> corner) {
              const std::size_t slashes = corner.find("//");
              REQUIRE(slashes != std::string::npos);
              CHECK(corner.substr(0, slashes) == corner.substr(slashes + 2));
            }
          }
        }
        CHECK(faces == mesh.n_faces());
      } else {
        REQUIRE(bytes.find("property float nx\nproperty float ny\nproperty float nz\n") != std::string::npos);
        const std::size_t data = bytes.find("end_header\n") + 11;
        for (int i = 0; i < mesh.n_vertices(); ++i)
          for (int c = 0; c < 3; ++c) {
            float v;
            std::memcpy(&v, bytes.data() + data + 24 * static_cast<std::size_t>(i) + 12 + 4 * c, 4);
            written.push_back(v);
          }
      }
      REQUIRE(written.size() == 16 * 3);
      for (std::size_t k = 0; k < written.size(); ++k) REQUIRE(written[k] == normals[f * 48 + k]);
    }
  }
  for (const char* format : {"off", "npy", "pc2", "mdd", "usda"}) {
    morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file(std::string("n.") + format), "", "f", mesh, 2);
    spec.normals = true;
    require_error([&] { morphcl::FrameWriter(spec, mesh, 2); }, Exit::usage, {format, "no normals"});
  }
  morphcl::OutputSpec spec = morphcl::make_output_spec(dir.file("m.obj"), "", "f", mesh, 2);
  spec.normals = true;
  morphcl::FrameWriter writer(spec, mesh, 2);
  require_error([&] { writer.write(block_of(values, mesh, 0, 1)); }, Exit::software, {"normals"});
}
