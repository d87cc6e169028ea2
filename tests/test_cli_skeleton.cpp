// Skeletons (OBJ files of 'l' segments) through the command line: linear, affine and differential on the device
// against expectations and the reference, OBJ sequences that keep the segments, info, and clear refusals of what
// needs faces.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "morphcl/io/preview.hpp"
#include "morphcl/check.hpp"
#include "morphcl/io/io.hpp"
#include "test_cli_util.hpp"
#include "test_skeleton_shapes.hpp"

using namespace morphcl_test;

namespace {

void write_skeleton(const fs::path& path, const morphcl::Shape& shape) {
  std::ofstream out(path);
  out.precision(17);
  for (int i = 0; i < shape.n_vertices(); ++i)
    out << "v " << shape.V(i, 0) << ' ' << shape.V(i, 1) << ' ' << shape.V(i, 2) << '\n';
  for (int e = 0; e < shape.n_segments(); ++e) out << "l " << shape.E(e, 0) + 1 << ' ' << shape.E(e, 1) + 1 << '\n';
}

unsigned seed_of(unsigned salt) { return Catch::rngSeed() * 2654435761u + salt; }

// A rotation by `angle` about a fixed unit axis, then a shift.
morphcl::Shape turned(const morphcl::Shape& shape, double angle) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 2) / 3;
  Eigen::Matrix3d K;
  K << 0, -axis(2), axis(1), axis(2), 0, -axis(0), -axis(1), axis(0), 0;
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() + std::sin(angle) * K + (1 - std::cos(angle)) * K * K;
  morphcl::Shape out = shape;
  out.V = (shape.V * R.transpose()).rowwise() + Eigen::RowVector3d(0.5, -1, 2);
  return out;
}

}  // namespace

TEST_CASE("cli skeleton: linear and affine frames of a skeleton, on the device, as expected", "[cli][skeleton]") {
  const fs::path dir = fresh_dir("skeleton-methods");
  for (const int n : {2, 7, 93}) {
    const unsigned seed = seed_of(static_cast<unsigned>(n));
    INFO("seed " << seed << ", " << n << " vertices");
    const morphcl::Shape a = random_tree(n, seed), b = bent_tree(a, 0.4, seed + 1);
    write_skeleton(dir / "a.obj", a);
    write_skeleton(dir / "b.obj", b);
    write_skeleton(dir / "r.obj", turned(a, 2.0));
    const std::string pair = q(dir / "a.obj") + " " + q(dir / "b.obj");
    for (const int n_frames : {1, 3, 17}) {
      INFO(n_frames << " frames");
      // Linear: (1 - t) A + t B, in float on the device.
      const Run linear = run("linear " + pair + " -n " + std::to_string(n_frames) + " -q -o " + q(dir / "l.npy"));
      INFO(linear.output);
      REQUIRE(linear.code == 0);
      const morphcl::FrameData frames = morphcl::read_frames((dir / "l.npy").string());
      REQUIRE(frames.n_frames == n_frames);
      REQUIRE(frames.n_vertices == n);
      double worst = 0;
      for (int f = 0; f < n_frames; ++f) {
        const double t = morphcl::frame_time(f, n_frames);
        for (int i = 0; i < n; ++i)
          for (int c = 0; c < 3; ++c)
            worst = std::max(worst, std::abs(frames.positions[(static_cast<std::size_t>(f) * n + i) * 3 + c] -
                                             ((1 - t) * a.V(i, c) + t * b.V(i, c))));
      }
      const double size = std::max(a.V.cwiseAbs().maxCoeff(), b.V.cwiseAbs().maxCoeff());
      CHECK(worst <= morphcl::kFloatTolerance * size);

      // Affine onto a rotated copy: every frame is a rigid motion of the source, segments keep their lengths.
      const Run affine = run("affine " + q(dir / "a.obj") + " " + q(dir / "r.obj") + " -n " + std::to_string(n_frames) +
                             " -q --precision double -o " + q(dir / "r.npy"));
      INFO(affine.output);
      REQUIRE(affine.code == 0);
      const morphcl::FrameData rigid = morphcl::read_frames((dir / "r.npy").string());
      for (int f = 0; f < n_frames; ++f)
        for (int e = 0; e < a.n_segments(); ++e) {
          const auto at = [&](int i) {
            const std::size_t k = (static_cast<std::size_t>(f) * n + i) * 3;
            return Eigen::Vector3d(rigid.positions[k], rigid.positions[k + 1], rigid.positions[k + 2]);
          };
          const double length = (a.V.row(a.E(e, 0)) - a.V.row(a.E(e, 1))).norm();
          CHECK(std::abs((at(a.E(e, 0)) - at(a.E(e, 1))).norm() - length) <= 1e-9 * size);
        }
    }
  }
  fs::remove_all(dir);
}

TEST_CASE("cli skeleton: differential frames on the device match the reference, and OBJ frames keep the segments",
          "[cli][skeleton][differential]") {
  const fs::path dir = fresh_dir("skeleton-differential");
  const unsigned seed = seed_of(100);
  INFO("seed " << seed);
  const int n = 93;
  const morphcl::Shape a = random_tree(n, seed), b = bent_tree(a, 0.4, seed + 1);
  write_skeleton(dir / "a.obj", a);
  write_skeleton(dir / "b.obj", b);
  std::mt19937 rng(seed);
  {
    std::ofstream onset(dir / "onset.txt");
    for (int i = 0; i < n; ++i) onset << static_cast<double>(rng() % 1000) / 2000.0 << '\n';
    std::ofstream anchors(dir / "anchors.txt");
    anchors << "0\n" << n - 1 << '\n';
  }
  const std::string common = "differential " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " --onset " +
                             q(dir / "onset.txt") + " --duration 0.4 --anchors " + q(dir / "anchors.txt") +
                             " -n 17 -q";
  const Run reference = run(common + " --device reference -o " + q(dir / "ref.npy"));
  INFO(reference.output);
  REQUIRE(reference.code == 0);
  for (const char* precision : {"float", "double"}) {
    INFO(precision);
    const Run device = run(common + " --precision " + precision + " -o " + q(dir / "dev.npy"));
    INFO(device.output);
    REQUIRE(device.code == 0);
    CHECK(frames_difference(dir / "ref.npy", dir / "dev.npy") <=
          morphcl::solved_frame_tolerance(std::string(precision) == "float" ? morphcl::Precision::f32
                                                                           : morphcl::Precision::f64));
  }
  // The first frame is the source, the last the target (every onset plus the duration is below 1).
  const morphcl::FrameData ref = morphcl::read_frames((dir / "ref.npy").string());
  double first = 0, last = 0;
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      first = std::max(first, std::abs(ref.positions[static_cast<std::size_t>(i) * 3 + c] - a.V(i, c)));
      last = std::max(last, std::abs(ref.positions[(16 * static_cast<std::size_t>(n) + i) * 3 + c] - b.V(i, c)));
    }
  CHECK(first <= 1e-9);
  CHECK(last <= 1e-9);

  // An OBJ sequence: each frame a skeleton with the source's segments and the NPY's vertices.
  const Run seq = run(common + " --device reference -o " + q(dir / "seq") + " --format obj");
  INFO(seq.output);
  REQUIRE(seq.code == 0);
  const std::vector<std::string> files = names_in(dir / "seq");
  REQUIRE(files.size() == 17);
  for (const int f : {0, 8, 16}) {
    const morphcl::Shape frame = morphcl::read_shape((dir / "seq" / files[static_cast<std::size_t>(f)]).string());
    CHECK(frame.E == a.E);
    CHECK(frame.n_faces() == 0);
    double worst = 0;
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c)
        worst = std::max(worst, std::abs(frame.V(i, c) - ref.positions[(static_cast<std::size_t>(f) * n + i) * 3 + c]));
    CHECK(worst <= 1e-15 * 100);
  }
  fs::remove_all(dir);
}

TEST_CASE("cli skeleton: info describes a skeleton, and what needs faces is refused with 64 or 65", "[cli][skeleton]") {
  const fs::path dir = fresh_dir("skeleton-refusals");
  const morphcl::Shape a = random_tree(7, seed_of(200)), b = bent_tree(a, 0.3, seed_of(201));
  write_skeleton(dir / "a.obj", a);
  write_skeleton(dir / "b.obj", b);
  const std::string pair = q(dir / "a.obj") + " " + q(dir / "b.obj");
  std::ofstream(dir / "mask.txt") << "0\n1\n1\n1\n1\n1\n1\n";
  const Run info = run("info " + pair);
  INFO(info.output);
  CHECK(info.code == 0);
  CHECK(info.output.find("3-D skeleton, 7 vertices, 6 segments (6 distinct)") != std::string::npos);
  CHECK(info.output.find("the 2 shapes correspond") != std::string::npos);
  const Run json = run("info --json " + q(dir / "a.obj"));
  INFO(json.output);
  CHECK(json.code == 0);
  CHECK(json.output.find("\"kind\": \"skeleton\"") != std::string::npos);
  CHECK(json.output.find("\"segments\": 6") != std::string::npos);

  struct Refusal {
    std::string arguments;
    int code;
    std::string message;
  };
  const std::vector<Refusal> refusals = {
      {"linear " + pair + " -n 3 -o " + q(dir / "x.ply"), 64, "is a skeleton (6 segments, no faces): it cannot be written as ply"},
      {"linear " + pair + " -n 3 -o " + q(dir / "x.glb"), 64, "use obj, npy, pc2 or mdd"},
      {"linear " + pair + " -n 3 --normals -o " + q(dir / "x"), 64, "vertex normals need faces"},
      {"arap " + pair + " -n 3 -o " + q(dir / "x.npy"), 65, "not a polygon, a skeleton or a point set"},
      {"differential " + pair + " -n 3 --mask " + q(dir / "mask.txt") + " --laplacian cotangent -o " + q(dir / "x.npy"),
       64, "not a skeleton"},
      {"intrinsic " + pair + " -n 3 -o " + q(dir / "x.npy"), 64, "intrinsic interpolation of a skeleton needs one open chain"},
  };
  // A preview of a skeleton draws its segments (and leaves nothing else behind: removed before the folder check).
  {
    const Run previewed = run("linear " + pair + " -n 3 --preview " + q(dir / "p.png") + " -o " + q(dir / "p.npy"));
    INFO(previewed.output);
    CHECK(previewed.code == 0);
    const morphcl::Image sheet = morphcl::read_png((dir / "p.png").string());
    std::size_t ink = 0;
    for (const std::uint8_t v : sheet.rgb) ink += v < 128;
    CHECK(ink > 100);
    fs::remove(dir / "p.png");
    fs::remove(dir / "p.npy");
  }
  for (const Refusal& r : refusals) {
    const Run refused = run(r.arguments);
    INFO(r.arguments << "\n" << refused.output);
    CHECK(refused.code == r.code);
    CHECK(refused.output.find(r.message) != std::string::npos);
  }
  CHECK(names_in(dir) == std::vector<std::string>{"a.obj", "b.obj", "mask.txt"});
  fs::remove_all(dir);
}
