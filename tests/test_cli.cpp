// The command line end to end: what a user types, what it prints, what it exits with, what it leaves on disk.
#include <sys/wait.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/io/io.hpp"
#include "morphcl/methods/normals.hpp"
#include "morphcl/io/preview.hpp"
#include "test_cli_util.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace morphcl;
using morphcl_test::file_bytes;
using morphcl_test::fresh_dir;
using morphcl_test::names_in;
using morphcl_test::q;
using morphcl_test::Run;
using morphcl_test::run;
using morphcl_test::write_obj;

TEST_CASE("cli: devices lists the device index and name", "[cli]") {
  const Run r = run("devices");
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK(r.output.find("0:0") != std::string::npos);
  CHECK(r.output.find("fp64") != std::string::npos);
}

TEST_CASE("cli: demo writes frames and says where, on what, how long", "[cli]") {
  const fs::path dir = fresh_dir("demo");
  const Run r = run("demo -o " + q(dir));
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK(r.output.find("frames in") != std::string::npos);
  CHECK(fs::exists(dir / "linear" / "frame.0001.obj"));
  CHECK(fs::exists(dir / "linear" / "frame.0024.obj"));
  CHECK(fs::exists(dir / "local" / "frame.0024.obj"));
  CHECK(fs::exists(dir / "local" / "mask.txt"));
  CHECK(fs::exists(dir / "three-way.npy"));
  for (const char* job : {"linear", "local", "three-way", "affine", "differential", "differential-wave", "intrinsic"})
    CHECK(fs::exists(dir / (std::string("preview-") + job + ".png")));
  // The skeleton jobs: OBJ frames of the hand's segments, the first the open hand and the last the fist.
  for (const char* job : {"skeleton", "skeleton-wave"}) {
    INFO(job);
    const Shape first = read_shape((dir / job / "frame.0001.obj").string());
    const Shape last = read_shape((dir / job / "frame.0024.obj").string());
    const Shape open_hand = curling_hand(0.0, 8), fist = curling_hand(2.4, 8);
    CHECK(first.E == open_hand.E);
    CHECK(last.E == open_hand.E);
    CHECK((first.V - open_hand.V).cwiseAbs().maxCoeff() <= 1e-5);
    CHECK((last.V - fist.V).cwiseAbs().maxCoeff() <= 1e-3);
    // Its preview: the hand's segments drawn, ink on the white sheet.
    const Image preview = read_png((dir / (std::string("preview-") + job + ".png")).string());
    std::size_t ink = 0;
    for (const std::uint8_t v : preview.rgb) ink += v < 128;
    CHECK(ink > 1000);
  }
  for (const auto& entry : fs::recursive_directory_iterator(dir)) CHECK(entry.path().extension() != ".part");
  fs::remove_all(dir);
}

TEST_CASE("cli: linear blends OBJ, OFF and PLY inputs and --check agrees with the reference", "[cli]") {
  const fs::path dir = fresh_dir("linear");
  const Shape sphere = icosphere(2);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 0.7));
  write_obj(dir / "c.obj", squashed_copy(sphere));
  {
    const Run r = run("linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 17 --check -o " + q(dir / "out"));
    INFO(r.output);
    CHECK(r.code == 0);
    CHECK(r.output.find("check against the reference") != std::string::npos);
    CHECK(r.output.find(": ok") != std::string::npos);
    CHECK(fs::exists(dir / "out" / "frame.0017.obj"));
    CHECK_FALSE(fs::exists(dir / "out" / "frame.0018.obj"));
  }
  {
    // Frames written as OFF and PLY read back as inputs of another blend.
    const Run off = run("linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 3 -o " + q(dir / "f.%04d.off"));
    INFO(off.output);
    REQUIRE(off.code == 0);
    const Run ply = run("linear " + q(dir / "a.obj") + " " + q(dir / "c.obj") + " -n 3 --format ply -o " + q(dir / "ply"));
    INFO(ply.output);
    REQUIRE(ply.code == 0);
    const Run mixed = run("linear " + q(dir / "f.0002.off") + " " + q(dir / "ply" / "frame.0003.ply") +
                          " -n 5 --check -o " + q(dir / "mixed.npy"));
    INFO(mixed.output);
    CHECK(mixed.code == 0);
    CHECK(fs::exists(dir / "mixed.npy"));
  }
  {
    std::ofstream(dir / "w.txt") << "# a b c\n1 0 0\n0.5 0.25 0.25\n0 0 1\n";
    const Run r = run("linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " " + q(dir / "c.obj") +
                      " --weights " + q(dir / "w.txt") + " --check -o " + q(dir / "three.npy"));
    INFO(r.output);
    CHECK(r.code == 0);
    CHECK(r.output.find(": ok") != std::string::npos);
  }
  {
    std::ofstream mask(dir / "mask.txt");
    for (int i = 0; i < sphere.n_vertices(); ++i) mask << (i % 2 ? "0\n" : "1\n");
  }
  const Run masked = run("linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 3 --mask " + q(dir / "mask.txt") +
                         " --check -o " + q(dir / "masked"));
  INFO(masked.output);
  CHECK(masked.code == 0);
  fs::remove_all(dir);
}

TEST_CASE("cli: the reference backend needs no OpenCL at all", "[cli]") {
  const fs::path dir = fresh_dir("reference");
  const Run r = run("demo --device reference -o " + q(dir), "OCL_ICD_VENDORS=" + q(dir / "no-vendors"));
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK(r.output.find("reference") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("cli: no OpenCL platform says how to install a driver and exits 69", "[cli]") {
  const fs::path dir = fresh_dir("noplatform");
  const Run r = run("devices", "OCL_ICD_VENDORS=" + q(dir / "no-vendors"));
  INFO(r.output);
  CHECK(r.code == 69);
  CHECK(r.output.find("pocl-opencl-icd") != std::string::npos);
  const Run demo = run("demo -o " + q(dir / "out"), "OCL_ICD_VENDORS=" + q(dir / "no-vendors"));
  CHECK(demo.code == 69);
  fs::remove_all(dir);
}

TEST_CASE("cli: bad input gets the file, the line and a sysexits code", "[cli]") {
  const fs::path dir = fresh_dir("bad");
  const Shape sphere = icosphere(1);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "small.obj", icosphere(0));
  std::ofstream(dir / "bad.obj") << "v 0 0 0\nv 1 0 0\nv 0 1.5x 0\nf 1 2 3\n";
  std::ofstream(dir / "badmask.txt") << "0.5\n2\n";
  const std::string a = q(dir / "a.obj"), out = " -o " + q(dir / "out");
  struct Case {
    std::string arguments;
    int code;
    std::vector<std::string> parts;
  };
  const std::vector<Case> cases = {
      {"linear " + a + " " + q(dir / "missing.obj") + " -n 3" + out, 66, {"missing.obj"}},
      {"linear " + a + " " + q(dir / "bad.obj") + " -n 3" + out, 65, {"bad.obj:3"}},
      {"linear " + a + " " + q(dir / "small.obj") + " -n 3" + out, 65, {"small.obj", "vertices"}},
      {"linear " + a + " " + a + " -n 3 --mask " + q(dir / "badmask.txt") + out, 65, {"badmask.txt:2"}},
      {"linear " + a + " " + a + out, 64, {"--count"}},
      {"linear " + a + " " + a + " " + a + " -n 3" + out, 64, {"--weights"}},
      {"linear " + a + " -n 3" + out, 64, {}},
      {"linear " + a + " " + a + " -n 3 --device no-such-device" + out, 69, {"no-such-device"}},
      {"linear " + a + " " + a + " -n 3 --precision quad" + out, 64, {"quad"}},
      {"frobnicate", 64, {}},
      {"linear " + a + " " + a + " -n 3 -o /proc/morphcl-cannot-write-here", 73, {"/proc/morphcl-cannot-write-here"}},
  };
  for (const auto& c : cases) {
    const Run r = run(c.arguments);
    INFO(c.arguments << "\n" << r.output);
    CHECK(r.code == c.code);
    for (const auto& part : c.parts) CHECK(r.output.find(part) != std::string::npos);
  }
  CHECK_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST_CASE("cli: affine turns two squares rotated by 180 degrees without collapsing them", "[cli][affine]") {
  const fs::path dir = fresh_dir("affine");
  std::ofstream(dir / "a.txt") << "# a square\n0 0\n1 0\n1 1\n0 1\n";
  std::ofstream(dir / "b.txt") << "3 2\n2 2\n2 1\n3 1\n";  // the same square turned by 180 degrees and moved
  const Run r = run("affine " + q(dir / "a.txt") + " " + q(dir / "b.txt") + " -n 17 --check -o " + q(dir / "out"));
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK(r.output.find(": ok") != std::string::npos);
  CHECK(r.output.find("rotation 180 degrees") != std::string::npos);
  // The middle frame keeps the square's area (1), where a linear blend has area 0.
  std::ifstream middle(dir / "out" / "frame.0009.txt");
  std::vector<double> xy;
  for (double v; middle >> v;) xy.push_back(v);
  REQUIRE(xy.size() == 8);
  double area = 0;
  for (int i = 0; i < 4; ++i) area += xy[2 * i] * xy[2 * ((i + 1) % 4) + 1] - xy[2 * ((i + 1) % 4)] * xy[2 * i + 1];
  CHECK(std::abs(area / 2) == Approx(1.0).epsilon(1e-5));
  {
    const Run linear = run("affine " + q(dir / "a.txt") + " " + q(dir / "b.txt") + " -n 3 --decomposition linear -o " +
                           q(dir / "lin.npy"));
    CHECK(linear.code == 0);
  }
  // Mirror images are refused unless asked for.
  std::ofstream(dir / "mirror.txt") << "0 0\n-1 0\n-1 1\n0 1\n";
  const Run mirrored = run("affine " + q(dir / "a.txt") + " " + q(dir / "mirror.txt") + " -n 3 -o " + q(dir / "m"));
  INFO(mirrored.output);
  CHECK(mirrored.code == 65);
  CHECK(mirrored.output.find("mirror") != std::string::npos);
  CHECK(run("affine " + q(dir / "a.txt") + " " + q(dir / "mirror.txt") + " -n 3 --reflections flip -o " + q(dir / "m"))
            .code == 0);
  CHECK(run("affine " + q(dir / "a.txt") + " -n 3 -o " + q(dir / "x")).code == 64);
  CHECK(run("affine " + q(dir / "a.txt") + " " + q(dir / "b.txt") + " -n 3 --decomposition qr -o " + q(dir / "x")).code == 64);
  fs::remove_all(dir);
}

TEST_CASE("cli: affine meshes with every decomposition pass --check", "[cli][affine]") {
  const fs::path dir = fresh_dir("affine-mesh");
  const Shape sphere = icosphere(2);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 2.5));
  for (const std::string d : {"polar", "svd", "linear"}) {
    const Run r = run("affine " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 17 --check --decomposition " + d +
                      " -o " + q(dir / d));
    INFO(d << "\n" << r.output);
    CHECK(r.code == 0);
    CHECK(fs::exists(dir / d / "frame.0017.obj"));
  }
  fs::remove_all(dir);
}

TEST_CASE("cli: figure triangle writes an SVG and a PNG", "[cli][affine]") {
  const fs::path dir = fresh_dir("figure");
  const Run r = run("figure triangle -o " + q(dir / "fig"));
  INFO(r.output);
  REQUIRE(r.code == 0);
  std::ifstream png(dir / "fig.png", std::ios::binary);
  char magic[8] = {};
  png.read(magic, 8);
  CHECK(std::string(magic + 1, 3) == "PNG");
  std::ifstream svg(dir / "fig.svg");
  std::stringstream text;
  text << svg.rdbuf();
  CHECK(text.str().find("<svg") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "fig.png.part"));
  CHECK(run("figure square -o " + q(dir / "x")).code == 64);
  fs::remove_all(dir);
}

TEST_CASE("cli: intrinsic morphs polygons into closed frames and refuses what it cannot morph", "[cli][intrinsic]") {
  const fs::path dir = fresh_dir("intrinsic");
  std::ofstream(dir / "a.txt") << "0 0\n2 0\n2 1\n0 1\n";
  std::ofstream(dir / "b.txt") << "3 3\n1 3\n1 2\n3 2\n";  // the rectangle turned by 180 degrees and moved
  const Run r = run("intrinsic " + q(dir / "a.txt") + " " + q(dir / "b.txt") + " -n 17 --check -o " + q(dir / "out"));
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK(r.output.find(": ok") != std::string::npos);
  // The middle frame is the same rectangle (edge lengths 2 and 1), turned halfway.
  std::ifstream middle(dir / "out" / "frame.0009.txt");
  std::vector<double> xy;
  for (double v; middle >> v;) xy.push_back(v);
  REQUIRE(xy.size() == 8);
  for (int i = 0; i < 4; ++i) {
    const double length = std::hypot(xy[2 * ((i + 1) % 4)] - xy[2 * i], xy[2 * ((i + 1) % 4) + 1] - xy[2 * i + 1]);
    CHECK(length == Approx(i % 2 ? 1.0 : 2.0).epsilon(1e-5));
  }
  CHECK(run("intrinsic " + q(dir / "a.txt") + " " + q(dir / "b.txt") + " -n 5 --anchor vertex:2 --check -o " +
            q(dir / "v.npy")).code == 0);
  CHECK(run("intrinsic " + q(dir / "a.txt") + " " + q(dir / "b.txt") + " -n 5 --anchor vertex:9 -o " + q(dir / "x"))
            .code == 64);
  std::ofstream(dir / "bowtie.txt") << "0 0\n2 0\n0 1\n2 1\n";
  const Run crossing = run("intrinsic " + q(dir / "a.txt") + " " + q(dir / "bowtie.txt") + " -n 5 -o " + q(dir / "x"));
  INFO(crossing.output);
  CHECK(crossing.code == 65);
  CHECK(crossing.output.find("intersect") != std::string::npos);
  std::ofstream(dir / "clockwise.txt") << "0 1\n2 1\n2 0\n0 0\n";
  const Run reversed = run("intrinsic " + q(dir / "a.txt") + " " + q(dir / "clockwise.txt") + " -n 5 -o " + q(dir / "x"));
  INFO(reversed.output);
  CHECK(reversed.code == 65);
  CHECK(reversed.output.find("clockwise") != std::string::npos);
  const Shape sphere = icosphere(1);
  write_obj(dir / "s.obj", sphere);
  CHECK(run("intrinsic " + q(dir / "s.obj") + " " + q(dir / "s.obj") + " -n 5 -o " + q(dir / "x")).code == 64);
  CHECK_FALSE(fs::exists(dir / "x"));
  fs::remove_all(dir);
}

TEST_CASE("cli: differential keeps unmasked vertices put and reports bad transition states", "[cli][differential]") {
  const fs::path dir = fresh_dir("differential");
  const Shape sphere = icosphere(2);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 0.4));
  {
    std::ofstream mask(dir / "mask.txt");
    for (int i = 0; i < sphere.n_vertices(); ++i) mask << (sphere.V(i, 2) > 0.3 ? "1\n" : "0\n");
  }
  const Run r = run("differential " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 3 --mask " + q(dir / "mask.txt") +
                    " -o " + q(dir / "out.npy") + " --device reference");
  INFO(r.output);
  REQUIRE(r.code == 0);
  CHECK(r.output.find("anchors") != std::string::npos);
  {
    // Vertices outside the mask are anchors: in every frame exactly where the source has them, to the rounding of
    // the file's precision (half a float32 ulp at most), while the masked cap moves towards the target.
    const FrameData out = read_frames((dir / "out.npy").string());
    REQUIRE(out.n_frames == 3);
    REQUIRE(out.n_vertices == sphere.n_vertices());
    const Shape target = bumpy_copy(sphere, 0.4);
    int put = 0, unmoved_in_cap = 0;
    double cap_motion = 0;
    for (int f = 0; f < out.n_frames; ++f)
      for (int i = 0; i < sphere.n_vertices(); ++i) {
        const bool masked = sphere.V(i, 2) > 0.3;
        double moved = 0;
        bool within_rounding = true;
        for (int c = 0; c < 3; ++c) {
          const double value = out.positions[(static_cast<std::size_t>(f) * out.n_vertices + i) * 3 + c];
          const double off = std::abs(value - sphere.V(i, c));
          moved = std::max(moved, off);
          within_rounding = within_rounding && off <= std::ldexp(std::abs(sphere.V(i, c)), -24);
        }
        if (!masked) {
          INFO("frame " << f + 1 << ", unmasked vertex " << i << " moved by " << moved);
          CHECK(within_rounding);
          ++put;
        } else if (f == out.n_frames - 1) {
          cap_motion = std::max(cap_motion, moved);
          const double to_target = (target.V.row(i) - sphere.V.row(i)).norm();
          if (to_target > 1e-3 && moved < 1e-6) ++unmoved_in_cap;
        }
      }
    CHECK(put > 0);
    CHECK(cap_motion > 1e-2);
    CHECK(unmoved_in_cap == 0);
  }
  const Run onset = run("differential " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 3 --onset " +
                        q(dir / "mask.txt") + " --duration 0.5 -o " + q(dir / "wave"));
  INFO(onset.output);
  CHECK(onset.code == 0);
  CHECK(fs::exists(dir / "wave" / "frame.0003.obj"));
  CHECK(run("differential " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 3 -o " + q(dir / "x")).code == 64);
  const Run checked = run("differential " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 17 --mask " +
                          q(dir / "mask.txt") + " --check -o " + q(dir / "checked"));
  INFO(checked.output);
  CHECK(checked.code == 0);
  // A mask is separable: one solve, then the blend kernel; --check compares with the per-frame LDLT solves.
  CHECK(checked.output.find("separable mask: 1 solve") != std::string::npos);
  CHECK(checked.output.find(": ok") != std::string::npos);
  const Run per_frame = run("differential " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 17 --mask " +
                            q(dir / "mask.txt") + " --per-frame --check -o " + q(dir / "per-frame"));
  INFO(per_frame.output);
  CHECK(per_frame.code == 0);
  CHECK(per_frame.output.find("batched PCG") != std::string::npos);
  CHECK(per_frame.output.find(": ok") != std::string::npos);
  for (const char* warm : {"zero", "linear", "neighbours", "bisection", "projection"}) {
    const Run wave = run("differential " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 17 --onset " +
                         q(dir / "mask.txt") + " --duration 0.5 --check --warm-start " + warm + " -o " +
                         q(dir / (std::string("wave-") + warm)));
    INFO(wave.output);
    CHECK(wave.code == 0);
    CHECK(wave.output.find(std::string("warm start ") + warm) != std::string::npos);
    CHECK(wave.output.find(": ok") != std::string::npos);
    CHECK(wave.output.find("AMG: ") != std::string::npos);  // the default preconditioner, its hierarchy reported
  }
  const Run jacobi = run("differential " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 17 --onset " +
                         q(dir / "mask.txt") + " --duration 0.5 --check --preconditioner jacobi -o " +
                         q(dir / "wave-jacobi"));
  INFO(jacobi.output);
  CHECK(jacobi.code == 0);
  CHECK(jacobi.output.find(", Jacobi: ") != std::string::npos);
  CHECK(jacobi.output.find(": ok") != std::string::npos);
  // A solve cut short: exit 70 naming the frame and no file; kept with --allow-unconverged, the frames named.
  const std::string short_run = "differential " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 5 --onset " +
                                q(dir / "mask.txt") + " --duration 0.5 --max-iterations 2 --preconditioner jacobi "
                                "-o ";  // with AMG this small mesh is one exact level: two iterations are plenty
  const Run cut = run(short_run + q(dir / "cut.npy"));
  INFO(cut.output);
  CHECK(cut.code == 70);
  CHECK(cut.output.find("the differential solve of frame") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "cut.npy"));
  const Run kept = run(short_run + q(dir / "kept.npy") + " --allow-unconverged");
  INFO(kept.output);
  CHECK(kept.code == 0);
  CHECK(kept.output.find("kept short of the tolerance") != std::string::npos);
  CHECK(fs::exists(dir / "kept.npy"));
  std::ofstream(dir / "anchors.txt") << "0\n7.5\n";
  const Run bad = run("differential " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 3 --mask " + q(dir / "mask.txt") +
                      " --anchors " + q(dir / "anchors.txt") + " -o " + q(dir / "x"));
  INFO(bad.output);
  CHECK(bad.code == 65);
  CHECK(bad.output.find("anchors.txt:2") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("cli: differential says whether float's rounding or its check sends the frames to double and names double "
          "in the solve line", "[cli][differential]") {
  // One anchor on a 40 962-vertex sphere: float's true residual stops near 2.5e-4 (see the library's test of the
  // check), so on a device with fp64 every frame is solved in double, and stderr says so; without fp64 it warns.
  // Rounding alone leaves 5.2e-5 there: past 10 times a tolerance of 1e-6, where no float solve is tried.
  const fs::path dir = fresh_dir("differential-double");
  const Shape sphere = icosphere(6);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 0.3));
  {
    std::ofstream onset(dir / "onset.txt");
    for (int i = 0; i < sphere.n_vertices(); ++i) onset << 0.35 * (sphere.V(i, 0) + 1) << "\n";
  }
  const Run r = run("differential " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 17 --onset " +
                    q(dir / "onset.txt") + " --duration 0.3 -o " + q(dir / "out.pc2"));
  INFO(r.output);
  REQUIRE(r.code == 0);
  if (morphcl_test::test_device().info().fp64) {
    CHECK(r.output.find("every frame solved in double") != std::string::npos);
    CHECK(r.output.find("in float the first frames' true relative residual") != std::string::npos);
    CHECK(r.output.find("rounding the frames to float alone") == std::string::npos);
    const Run tight = run("differential " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 17 --onset " +
                          q(dir / "onset.txt") + " --duration 0.3 --tolerance 1e-6 -o " + q(dir / "tight.pc2"));
    INFO(tight.output);
    REQUIRE(tight.code == 0);
    CHECK(tight.output.find("rounding the frames to float alone") != std::string::npos);
    CHECK(tight.output.find("in float the first frames' true relative residual") == std::string::npos);
    const std::size_t line = r.output.find("batched PCG on ");
    REQUIRE(line != std::string::npos);
    const std::string solve = r.output.substr(line, r.output.find('\n', line) - line);
    CHECK(solve.find(", double)") != std::string::npos);
    CHECK(solve.find(", float)") == std::string::npos);
  } else {
    CHECK(r.output.find("the device has no fp64") != std::string::npos);
  }
  fs::remove_all(dir);
}

namespace {

// Runs the command line with stdout and stderr apart.
struct SplitRun {
  int code = -1;
  std::string out, err;
};

SplitRun run_split(const std::string& arguments, const fs::path& dir) {
  const fs::path err = dir / "stderr.txt";
  const std::string command = "\"" MORPHCL_EXE "\" " + arguments + " 2>" + q(err);
  SplitRun r;
  FILE* pipe = popen(command.c_str(), "r");
  REQUIRE(pipe != nullptr);
  char buffer[4096];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) r.out.append(buffer, n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::ifstream in(err);
  std::stringstream text;
  text << in.rdbuf();
  r.err = text.str();
  return r;
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

}  // namespace

TEST_CASE("cli: --progress plain and json report on stderr while paths stay on stdout", "[cli][progress]") {
  const fs::path dir = fresh_dir("progress");
  const Shape sphere = icosphere(2);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 0.4));
  const std::string inputs = q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 17 -o " + q(dir / "out");

  const SplitRun plain = run_split("linear " + inputs + " --progress plain", dir);
  INFO(plain.out << plain.err);
  REQUIRE(plain.code == 0);
  const auto paths = split_lines(plain.out);
  CHECK(paths.size() == 17);
  for (const auto& p : paths) CHECK(fs::exists(p));
  CHECK(plain.err.find("morphcl: 17/17 frames (100%)") != std::string::npos);

  const SplitRun json = run_split("linear " + inputs + " --progress json", dir);
  INFO(json.err);
  REQUIRE(json.code == 0);
  CHECK(split_lines(json.out).size() == 17);
  nlohmann::json last;
  int objects = 0;
  for (const auto& line : split_lines(json.err))
    if (!line.empty() && line[0] == '{') {
      last = nlohmann::json::parse(line);
      ++objects;
    }
  REQUIRE(objects >= 1);
  CHECK(last.at("frames_done") == 17);
  CHECK(last.at("frames_total") == 17);
  CHECK(last.at("eta_s") == 0);
  CHECK(last.at("fps").get<double>() > 0);

  for (const std::string quiet : {" --progress none", " --progress json -q"}) {
    const SplitRun none = run_split("linear " + inputs + quiet, dir);
    CHECK(none.code == 0);
    CHECK(none.err.find("17/17") == std::string::npos);
    CHECK(none.err.find("frames_done") == std::string::npos);
  }
  const Run bad = run("linear " + inputs + " --progress loud");
  CHECK(bad.code == 64);
  fs::remove_all(dir);
}

TEST_CASE("cli: --preview writes a contact sheet of the chosen frames, the same on every run", "[cli][preview]") {
  const fs::path dir = fresh_dir("preview");
  const Shape sphere = icosphere(2);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 0.4));
  const std::string inputs = q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 17 -o " + q(dir / "out") + " -q";
  for (const std::string method : {"linear", "affine"}) {
    INFO(method);
    const SplitRun r = run_split(method + " " + inputs + " --preview " + q(dir / "p.png"), dir);
    INFO(r.err);
    REQUIRE(r.code == 0);
    CHECK(r.out.find((dir / "p.png").string()) != std::string::npos);
    const Image sheet = read_png((dir / "p.png").string());
    CHECK(sheet.width == 4 * 192);  // 8 frames by default, 4 to a row
    CHECK(sheet.height == 2 * 192);
    REQUIRE(run_split(method + " " + inputs + " --preview " + q(dir / "again.png"), dir).code == 0);
    CHECK(read_png((dir / "again.png").string()).rgb == sheet.rgb);
    CHECK(!fs::exists(dir / "p.png.part"));
  }
  const SplitRun three = run_split("linear " + inputs + " --preview " + q(dir / "three.png") + " --preview-frames 3", dir);
  REQUIRE(three.code == 0);
  const Image sheet = read_png((dir / "three.png").string());
  CHECK(sheet.width == 3 * 192);
  CHECK(sheet.height == 192);
  // With --frames, the preview shows the selected frames.
  const SplitRun some = run_split("linear " + inputs + " --frames 2-4 --preview " + q(dir / "some.png"), dir);
  INFO(some.err);
  REQUIRE(some.code == 0);
  CHECK(read_png((dir / "some.png").string()).width == 3 * 192);

  // 2-D polygons are drawn with cairo.
  std::ofstream(dir / "a.txt") << "0 0\n2 0\n2 1\n0 1\n";
  std::ofstream(dir / "b.txt") << "3 3\n1 3\n1 2\n3 2\n";
  const SplitRun polygon = run_split("intrinsic " + q(dir / "a.txt") + " " + q(dir / "b.txt") + " -n 5 -q -o " +
                                         q(dir / "poly") + " --preview " + q(dir / "poly.png"),
                                     dir);
  INFO(polygon.err);
  REQUIRE(polygon.code == 0);
  const Image flat = read_png((dir / "poly.png").string());
  CHECK(flat.width == 4 * 192);
  CHECK(flat.height == 2 * 192);
  const Run bad = run("linear " + inputs + " --preview " + q(dir / "x.png") + " --preview-frames 0");
  CHECK(bad.code == 64);
  fs::remove_all(dir);
}

TEST_CASE("cli: --help lists the commands, --help-all their options, --version names the release, all exit 0", "[cli]") {
  const Run help = run("--help");
  INFO(help.output);
  CHECK(help.code == 0);
  CHECK(help.output.find("Usage:") != std::string::npos);
  for (const char* command : {"demo", "devices", "linear", "affine", "intrinsic", "differential", "arap", "info"})
    CHECK(help.output.find(std::string("\n  ") + command + " ") != std::string::npos);
  const Run version = run("--version");
  INFO(version.output);
  CHECK(version.code == 0);
  // A command line built with MPI says so.
  const std::string mpi = std::string(MORPHCL_MPIEXEC).empty() ? "" : " (MPI)";
  CHECK(version.output == std::string("morphcl ") + MORPHCL_PROJECT_VERSION + mpi + "\n");
  // --help-all: every command with its own options.
  const Run all = run("--help-all");
  INFO(all.output);
  CHECK(all.code == 0);
  for (const char* option : {"--mask", "--decomposition", "--anchor", "--onset", "--seed-face", "--preview"})
    CHECK(all.output.find(option) != std::string::npos);
  const Run linear_help = run("linear --help");
  INFO(linear_help.output);
  CHECK(linear_help.code == 0);
  CHECK(linear_help.output.find("--mask") != std::string::npos);
  // No command at all is a usage error that points to --help.
  const Run none = run("");
  INFO(none.output);
  CHECK(none.code == 64);
  CHECK(none.output.find("--help") != std::string::npos);
}

TEST_CASE("cli: info lists degenerate, duplicate and non-manifold faces, the first five of each", "[cli][info]") {
  const fs::path dir = fresh_dir("info-defects");
  {
    // Faces 0 and 1 are one triangle twice (1 repeats 0); edge 0-1 is in faces 0 to 4, edge 1-2 in 0, 1 and 5;
    // face 4 is flat (vertices 0, 1, 4 on a line) and face 5 repeats vertex 1.
    std::ofstream out(dir / "defects.obj");
    out << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 2 0 0\nv 0 -1 0\n"
        << "f 1 2 3\nf 3 2 1\nf 1 2 4\nf 1 2 6\nf 1 2 5\nf 2 2 3\n";
  }
  const Run r = run("info " + q(dir / "defects.obj"));
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK(r.output.find("\n  degenerate faces: 2 (4, 5)\n") != std::string::npos);
  CHECK(r.output.find("\n  duplicate faces: 1 (1 repeats 0)\n") != std::string::npos);
  CHECK(r.output.find("\n  non-manifold edges: 2 (0-1, 1-2)\n") != std::string::npos);
  const Run j = run("info " + q(dir / "defects.obj") + " --json");
  INFO(j.output);
  REQUIRE(j.code == 0);
  const nlohmann::json doc = nlohmann::json::parse(j.output);
  const auto& shape = doc.at("shapes").at(0);
  CHECK(shape.at("degenerate_faces") == nlohmann::json({4, 5}));
  CHECK(shape.at("duplicate_faces") == nlohmann::json({{0, 1}}));
  CHECK(shape.at("non_manifold_edges") == nlohmann::json({{0, 1}, {1, 2}}));
  {
    // Seven degenerate faces: the listing stops at five.
    std::ofstream out(dir / "flat.obj");
    out << "v 0 0 0\nv 1 0 0\nv 2 0 0\n";
    for (int k = 0; k < 7; ++k) out << "f 1 2 3\n";
  }
  const Run flat = run("info " + q(dir / "flat.obj"));
  INFO(flat.output);
  CHECK(flat.code == 0);
  CHECK(flat.output.find("\n  degenerate faces: 7 (0, 1, 2, 3, 4, ...)\n") != std::string::npos);
  CHECK(flat.output.find("\n  duplicate faces: 6 (1 repeats 0, 2 repeats 0, 3 repeats 0, 4 repeats 0, 5 repeats 0, "
                         "...)\n") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("cli: info reports counts, topology, correspondence and the memory of a run", "[cli][info]") {
  const fs::path dir = fresh_dir("info");
  const Shape sphere = icosphere(1);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 0.4));
  write_obj(dir / "c.obj", icosphere(2));
  const Run text = run("info " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 50");
  INFO(text.output);
  REQUIRE(text.code == 0);
  CHECK(text.output.find("42 vertices, 80 faces, 120 edges") != std::string::npos);
  CHECK(text.output.find("connected components: 1") != std::string::npos);
  CHECK(text.output.find("boundary loops: 0") != std::string::npos);
  CHECK(text.output.find("the 2 shapes correspond") != std::string::npos);
  CHECK(text.output.find("a run of 50 frames") != std::string::npos);

  const Run json = run("info " + q(dir / "a.obj") + " " + q(dir / "c.obj") + " --json");
  INFO(json.output);
  REQUIRE(json.code == 0);
  const auto j = nlohmann::json::parse(json.output);
  CHECK(j.at("shapes").size() == 2);
  CHECK(j.at("shapes")[0].at("vertices") == 42);
  CHECK(j.at("shapes")[1].at("faces") == 320);
  CHECK(j.at("correspond") == false);
  CHECK(j.at("differences").size() == 2);
  CHECK(j.at("run").at("frames") == 100);
  // NPY: a 128-byte header for this shape, then 100 frames of 42 float xyz.
  CHECK(j.at("run").at("output_bytes").at("npy") == 128 + 100 * 42 * 12);

  const Run missing = run("info " + q(dir / "none.obj"));
  CHECK(missing.code == 66);
  fs::remove_all(dir);
}

// ============================================================== animation formats, normals, frame selection

namespace {

/// GLB frames come back within one float32 rounding of the frames' largest coordinate (frame 0 + a float difference).
constexpr double kGlbReadTolerance = 2.5e-7;

}  // namespace

TEST_CASE("cli: a write refused mid-file exits 74 naming the file and the reason, and leaves no temporary",
          "[cli][io]") {
  const fs::path dir = fresh_dir("write-fails");
  const Shape sphere = icosphere(4);  // 2562 vertices: 30 KiB a float frame, about 150 KiB as OBJ text
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 0.7));
  // A file size limit (at most 128 KiB: ulimit counts 512- or 1024-byte blocks) refuses bytes past it with EFBIG,
  // as a full disk refuses them with ENOSPC; SIGXFSZ is ignored so that the write returns the error. The reference
  // backend: an OpenCL driver's own cache files would meet the limit first.
  const std::string limit = "trap '' XFSZ; ulimit -f 128;";
  const std::string inputs = q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 10 --device reference -o ";
  {
    // A resumable single file is kept as .partial with its key, for --resume; no temporary, no out.npy.
    const Run r = run("linear " + inputs + q(dir / "out.npy"), limit);
    INFO(r.output);
    CHECK(r.code == 74);
    CHECK(r.output.find("cannot write " + (dir / "out.npy.partial").string() + ": " + std::strerror(EFBIG)) !=
          std::string::npos);
    CHECK(names_in(dir) == std::vector<std::string>{"a.obj", "b.obj", "out.npy.partial", "out.npy.partial.key"});
  }
  {
    // A sequence: the frame being written is named by its temporary, which is removed.
    const Run r = run("linear " + inputs + q(dir / "seq") + "/ --format obj", limit);
    INFO(r.output);
    CHECK(r.code == 74);
    CHECK(r.output.find("cannot write " + (dir / "seq" / "frame.0001.obj.part-").string()) != std::string::npos);
    CHECK(r.output.find(std::strerror(EFBIG)) != std::string::npos);
    CHECK(names_in(dir / "seq").empty());
  }
  fs::remove_all(dir);
}

TEST_CASE("cli: running out of memory exits 70 saying so, and leaves no output", "[cli][io]") {
  const fs::path dir = fresh_dir("out-of-memory");
  const Shape sphere = icosphere(1);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 0.7));
  // 10^8 frames need gigabytes before the first is made (the frame list, the weights); an address-space limit of
  // 1 GiB makes the first such allocation fail. The reference backend: no OpenCL driver is loaded under the limit.
  const Run r = run("linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 100000000 --device reference -o " +
                        q(dir / "out.npy"),
                    "ulimit -v 1048576;");
  INFO(r.output);
  CHECK(r.code == 70);
  CHECK(r.output.find("morphcl: error: out of memory") != std::string::npos);
  CHECK(names_in(dir) == std::vector<std::string>{"a.obj", "b.obj"});
  fs::remove_all(dir);
}

TEST_CASE("cli: pc2, mdd, glb and usda, by extension or --format, hold the frames of the npy output", "[cli][formats]") {
  const fs::path dir = fresh_dir("formats");
  const Shape sphere = icosphere(1);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 0.7));
  const std::string inputs = q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 5 -q";
  REQUIRE(run("linear " + inputs + " -o " + q(dir / "x.npy")).code == 0);
  const FrameData npy = read_frames((dir / "x.npy").string());
  REQUIRE(npy.n_frames == 5);
  double scale = 0;
  for (const double v : npy.positions) scale = std::max(scale, std::abs(v));
  for (const std::string ext : {"pc2", "mdd", "glb", "usda"}) {
    INFO(ext);
    for (const bool by_option : {false, true}) {
      const fs::path out = by_option ? dir / ("dir-" + ext) : dir / ("x." + ext);
      const Run r = run("linear " + inputs + " -o " + q(out) + (by_option ? " --format " + ext : ""));
      INFO(r.output);
      REQUIRE(r.code == 0);
      const fs::path file = by_option ? out / ("frame." + ext) : out;
      CHECK(r.output.find(file.string()) != std::string::npos);
      const FrameData back = read_frames(file.string());
      REQUIRE(back.n_frames == 5);
      REQUIRE(back.positions.size() == npy.positions.size());
      double worst = 0;
      for (std::size_t k = 0; k < back.positions.size(); ++k)
        worst = std::max(worst, std::abs(back.positions[k] - npy.positions[k]));
      CHECK(worst <= (ext == "glb" ? kGlbReadTolerance * scale : 0.0));
    }
  }
  std::ofstream(dir / "p.txt") << "0 0\n1 0\n1 1\n";
  std::ofstream(dir / "r.txt") << "0 0\n2 0\n2 1\n";
  const Run polygon = run("affine " + q(dir / "p.txt") + " " + q(dir / "r.txt") + " -n 3 -o " + q(dir / "p.glb"));
  INFO(polygon.output);
  CHECK(polygon.code == 64);
  CHECK(polygon.output.find("polygon") != std::string::npos);
  CHECK(run("affine " + q(dir / "p.txt") + " " + q(dir / "r.txt") + " -n 3 -q -o " + q(dir / "p.pc2")).code == 0);
  CHECK(read_frames((dir / "p.pc2").string()).n_vertices == 3);
  // Past 200 frames GLB warns (many viewers cap morph targets), and still writes the file.
  const Run many = run("linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 201 -o " + q(dir / "many.glb"));
  INFO(many.output);
  CHECK(many.code == 0);
  CHECK(many.output.find("warning") != std::string::npos);
  CHECK(many.output.find("PC2") != std::string::npos);
  CHECK(read_frames((dir / "many.glb").string()).n_frames == 201);
  fs::remove_all(dir);
}

TEST_CASE("cli: --normals writes per-frame normals in obj, ply and glb, and is a usage error elsewhere", "[cli][formats]") {
  const fs::path dir = fresh_dir("normals");
  const Shape sphere = icosphere(2);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 0.7));
  const std::string inputs = q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 3 -q --normals";
  for (const std::string method : {"linear", "affine"}) {
    INFO(method);
    const Run r = run(method + " " + inputs + " -o " + q(dir / method));
    INFO(r.output);
    REQUIRE(r.code == 0);
    // The normals of frame 2 are those of the frame's own (written) positions.
    const fs::path frame = dir / method / "frame.0002.obj";
    const Shape shape = read_shape(frame.string());
    const Eigen::MatrixXd expected = vertex_normals_reference(shape.V, shape.F);
    std::istringstream lines(file_bytes(frame));
    std::string line;
    int n = 0;
    double worst = 0;
    bool corners_name_normals = true;
    while (std::getline(lines, line)) {
      if (line.rfind("vn ", 0) == 0) {
        std::istringstream in(line.substr(3));
        for (int c = 0; c < 3; ++c) {
          double x = 0;
          in >> x;
          worst = std::max(worst, std::abs(x - expected(n, c)));
        }
        ++n;
      }
      if (line.rfind("f ", 0) == 0 && line.find("//") == std::string::npos) corners_name_normals = false;
    }
    CHECK(n == sphere.n_vertices());
    CHECK(worst <= 1e-5);
    CHECK(corners_name_normals);
  }
  REQUIRE(run("linear " + inputs + " --format ply -o " + q(dir / "ply")).code == 0);
  CHECK(file_bytes(dir / "ply" / "frame.0001.ply").find("property float nx") != std::string::npos);
  REQUIRE(run("linear " + inputs + " -o " + q(dir / "n.glb")).code == 0);
  const FrameData glb = read_frames((dir / "n.glb").string());
  REQUIRE(glb.normals.size() == glb.positions.size());
  std::ofstream(dir / "p.txt") << "0 0\n1 0\n1 1\n";
  for (const std::string out : {"x.txt", "x.npy", "x.pc2", "x.off"}) {
    const std::string shapes = out == "x.txt" ? q(dir / "p.txt") + " " + q(dir / "p.txt") : q(dir / "a.obj") + " " + q(dir / "b.obj");
    const Run bad = run("linear " + shapes + " -n 3 --normals -o " + q(dir / out));
    INFO(out << "\n" << bad.output);
    CHECK(bad.code == 64);
    CHECK(bad.output.find("normals") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / out));
  }
  fs::remove_all(dir);
}

TEST_CASE("cli: --frames writes the selected frames, the same as in a whole run", "[cli][frames]") {
  const fs::path dir = fresh_dir("frames");
  const Shape sphere = icosphere(1);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 2.0));
  const std::string inputs = q(dir / "a.obj") + " " + q(dir / "b.obj") + " -q";
  for (const std::string method : {"linear", "affine"}) {
    INFO(method);
    REQUIRE(run(method + " " + inputs + " -n 10 -o " + q(dir / (method + "-all"))).code == 0);
    const Run some = run(method + " " + inputs + " --count 10 --frames 2-4,9 -o " + q(dir / (method + "-some")));
    INFO(some.output);
    REQUIRE(some.code == 0);
    const std::vector<std::string> expected = {"frame.0002.obj", "frame.0003.obj", "frame.0004.obj", "frame.0009.obj"};
    CHECK(names_in(dir / (method + "-some")) == expected);
    for (const std::string& name : expected)
      CHECK(file_bytes(dir / (method + "-some") / name) == file_bytes(dir / (method + "-all") / name));
    const Run stepped = run(method + " " + inputs + " -n 10 --frames 1-10:3 -o " + q(dir / (method + "-step")));
    REQUIRE(stepped.code == 0);
    CHECK(names_in(dir / (method + "-step")) ==
          std::vector<std::string>{"frame.0001.obj", "frame.0004.obj", "frame.0007.obj", "frame.0010.obj"});
    CHECK(file_bytes(dir / (method + "-step") / "frame.0007.obj") == file_bytes(dir / (method + "-all") / "frame.0007.obj"));
  }
  // Differential frames: the anchors come from the whole run, so a selected frame is the whole run's (to the
  // solver's rounding: every frame is its own LDLT back-substitution on the reference backend).
  {
    std::ofstream onset(dir / "onset.txt");
    for (int i = 0; i < sphere.n_vertices(); ++i) onset << 0.5 * (sphere.V(i, 2) + 1.0) << "\n";
  }
  const std::string wave = "differential " + inputs + " -n 6 --onset " + q(dir / "onset.txt") + " --device reference";
  REQUIRE(run(wave + " -o " + q(dir / "wave-all")).code == 0);
  REQUIRE(run(wave + " --frames 2,5 -o " + q(dir / "wave-some")).code == 0);
  CHECK(names_in(dir / "wave-some") == std::vector<std::string>{"frame.0002.obj", "frame.0005.obj"});
  for (const std::string name : {"frame.0002.obj", "frame.0005.obj"}) {
    const Shape whole = read_shape((dir / "wave-all" / name).string());
    const Shape some = read_shape((dir / "wave-some" / name).string());
    CHECK((whole.V - some.V).cwiseAbs().maxCoeff() <= 1e-12 * whole.V.cwiseAbs().maxCoeff());
  }
  // A single file holds the selected frames in order, with their global times.
  REQUIRE(run("linear " + inputs + " -n 10 -o " + q(dir / "all.npy")).code == 0);
  REQUIRE(run("linear " + inputs + " -n 10 --frames 3-5 -o " + q(dir / "some.pc2")).code == 0);
  const FrameData all = read_frames((dir / "all.npy").string());
  const FrameData some = read_frames((dir / "some.pc2").string());
  REQUIRE(some.n_frames == 3);
  CHECK(some.times == std::vector<double>{3, 4, 5});
  const std::size_t per_frame = static_cast<std::size_t>(sphere.n_vertices()) * 3;
  CHECK(std::vector<double>(some.positions.begin(), some.positions.end()) ==
        std::vector<double>(all.positions.begin() + 2 * per_frame, all.positions.begin() + 5 * per_frame));
  // Bad selections name the item and exit 64.
  for (const std::string bad : {"0", "5-3", "1-11", "x", "2,,3", "4:2"}) {
    const Run r = run("linear " + inputs + " -n 10 --frames " + bad + " -o " + q(dir / "bad"));
    INFO(bad << "\n" << r.output);
    CHECK(r.code == 64);
    if (bad != "2,,3") CHECK(r.output.find("'" + bad + "'") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "bad"));
  }
  fs::remove_all(dir);
}

TEST_CASE("cli: --no-overwrite skips complete frames, so separate runs fill one sequence", "[cli][frames]") {
  const fs::path dir = fresh_dir("no-overwrite");
  const Shape sphere = icosphere(1);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 0.7));
  const std::string inputs = q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 6";
  REQUIRE(run("linear " + inputs + " -q -o " + q(dir / "whole")).code == 0);
  REQUIRE(run("linear " + inputs + " -q --frames 1-3 -o " + q(dir / "seq")).code == 0);
  std::ofstream(dir / "seq" / "frame.0002.obj") << "# kept\n";
  const Run rest = run("linear " + inputs + " --no-overwrite -o " + q(dir / "seq"));
  INFO(rest.output);
  REQUIRE(rest.code == 0);
  CHECK(rest.output.find("3 of 6 frames are already written") != std::string::npos);
  CHECK(file_bytes(dir / "seq" / "frame.0002.obj") == "# kept\n");
  CHECK(names_in(dir / "seq") == names_in(dir / "whole"));
  for (const std::string name : {"frame.0001.obj", "frame.0004.obj", "frame.0006.obj"})
    CHECK(file_bytes(dir / "seq" / name) == file_bytes(dir / "whole" / name));
  const Run again = run("linear " + inputs + " --no-overwrite -o " + q(dir / "seq"));
  CHECK(again.code == 0);
  CHECK(again.output.find("nothing to do") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("cli: arap bends a planar strip, passes --check, and refuses what it cannot morph", "[cli][arap]") {
  const fs::path dir = fresh_dir("arap");
  const Shape straight = bending_strip(0, 30, 3), bent = bending_strip(2.6, 30, 3);
  write_obj(dir / "a.obj", straight);
  write_obj(dir / "b.obj", bent);
  const std::string inputs = q(dir / "a.obj") + " " + q(dir / "b.obj");
  for (const std::string device : {"", " --warm-start linear", " --device reference", " --blocks host",
                                    " --blocks device"}) {
    const Run r = run("arap " + inputs + " -n 5 --check --anchor vertex:0 -o " + q(dir / "frames") + device);
    INFO(r.output);
    REQUIRE(r.code == 0);
    CHECK(r.output.find("triangles in 2-D") != std::string::npos);
    if (device.find("--blocks") != std::string::npos)
      CHECK(r.output.find(device.find("device") != std::string::npos ? "blocks on the device" : "blocks on the host") !=
            std::string::npos);
    CHECK(r.output.find(": ok") != std::string::npos);
    CHECK(fs::exists(dir / "frames" / "frame.0005.obj"));
    // The last frame is the target, the planar frames keep z = 0.
    const Shape last = read_shape((dir / "frames" / "frame.0005.obj").string());
    CHECK((last.V - bent.V).cwiseAbs().maxCoeff() <= 1e-4);
    CHECK(last.V.col(2).cwiseAbs().maxCoeff() == 0);
  }
  {
    Shape mirrored = bent;
    mirrored.V.col(1) *= -1;
    write_obj(dir / "m.obj", mirrored);
    const Run r = run("arap " + q(dir / "a.obj") + " " + q(dir / "m.obj") + " -n 3 -o " + q(dir / "x"));
    INFO(r.output);
    CHECK(r.code == 65);
    CHECK(r.output.find("mirrored") != std::string::npos);
    CHECK(r.output.find("m.obj") != std::string::npos);
  }
  {
    std::ofstream(dir / "p.txt") << "0 0\n1 0\n1 1\n0 1\n";
    const Run r = run("arap " + q(dir / "p.txt") + " " + q(dir / "p.txt") + " -n 3 -o " + q(dir / "y"));
    INFO(r.output);
    CHECK(r.code == 65);
    CHECK(r.output.find("needs a triangulation") != std::string::npos);
  }
  {
    const Run r = run("arap " + inputs + " -n 3 --seed-face 100000 -o " + q(dir / "z"));
    INFO(r.output);
    CHECK(r.code == 64);
    CHECK(r.output.find("seed face 100000") != std::string::npos);
  }
  {
    const Run r = run("arap " + inputs + " -n 3 --warm-start previous -o " + q(dir / "w"));
    INFO(r.output);
    CHECK(r.code == 64);
    CHECK(r.output.find("--warm-start") != std::string::npos);
  }
  {
    const Run r = run("arap " + inputs + " -n 3 --blocks gpu -o " + q(dir / "w"));
    INFO(r.output);
    CHECK(r.code == 64);
    CHECK(r.output.find("--blocks") != std::string::npos);
  }
  fs::remove_all(dir);
}

TEST_CASE("cli: MORPHCL_PCG_LAYOUT sets the solver's layout, and a layout it cannot be is refused before any output",
          "[cli]") {
  const fs::path dir = fresh_dir("pcg-layout");
  const Shape sphere = icosphere(3);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 0.7));
  const std::string inputs = q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 9 -o ";
  for (const char* layout : {"rows", "entries"}) {
    const std::string name = std::string(layout) + ".pc2";
    const Run r = run("arap " + inputs + q(dir / name) + " --check", std::string("MORPHCL_PCG_LAYOUT=") + layout);
    INFO(layout << ": " << r.output);
    REQUIRE(r.code == 0);
    CHECK(r.output.find(": ok") != std::string::npos);
  }
  // Two solves of the same frames to the same tolerance, in other orders of summation.
  CHECK(morphcl_test::frames_difference(dir / "rows.pc2", dir / "entries.pc2") <= 1e-4);
  for (const char* bad : {"columns", "Rows"}) {
    const Run r = run("arap " + inputs + q(dir / "bad.pc2"), std::string("MORPHCL_PCG_LAYOUT=") + bad);
    INFO(bad << ": " << r.output);
    CHECK(r.code == 64);
    CHECK(r.output.find(std::string("MORPHCL_PCG_LAYOUT=") + bad + ": expected rows or entries") != std::string::npos);
    CHECK(!fs::exists(dir / "bad.pc2"));
    CHECK(!fs::exists(dir / "bad.pc2.partial"));
  }
  fs::remove_all(dir);
}

TEST_CASE("cli: MORPHCL_VECTOR_BYTES sets the kernels' vector width, and a width it cannot be is refused", "[cli]") {
  const fs::path dir = fresh_dir("vector-bytes");
  const Shape sphere = icosphere(2);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", bumpy_copy(sphere, 0.7));
  const std::string inputs = q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 7 -q --precision double -o ";
  const Run native = run("linear " + inputs + q(dir / "native.npy"));
  INFO(native.output);
  REQUIRE(native.code == 0);
  // Linear blending is one fused multiply-add chain per coordinate whatever the vector: every width gives the
  // same bytes.
  for (const char* width : {"16", "32", "64"}) {
    const std::string name = std::string("w") + width + ".npy";
    const Run r = run("linear " + inputs + q(dir / name), std::string("MORPHCL_VECTOR_BYTES=") + width);
    INFO(width << ": " << r.output);
    REQUIRE(r.code == 0);
    CHECK(file_bytes(dir / name) == file_bytes(dir / "native.npy"));
  }
  for (const char* bad : {"48", "8", "sixteen"}) {
    const Run r = run("linear " + inputs + q(dir / "bad.npy"), std::string("MORPHCL_VECTOR_BYTES=") + bad);
    INFO(bad << ": " << r.output);
    CHECK(r.code == 64);
    CHECK(r.output.find(std::string("MORPHCL_VECTOR_BYTES=") + bad + ": expected 16, 32 or 64") != std::string::npos);
    CHECK(!fs::exists(dir / "bad.npy"));
  }
  fs::remove_all(dir);
}
