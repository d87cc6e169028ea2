// The command line end to end: what a user types, what it prints, what it exits with, what it leaves on disk.
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "morphcl/builtin_shapes.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace morphcl;

namespace {

struct Run {
  int code = -1;
  std::string output;  // stdout and stderr together
};

Run run(const std::string& arguments, const std::string& environment = "") {
  const std::string command = environment + " \"" MORPHCL_EXE "\" " + arguments + " 2>&1";
  Run r;
  FILE* pipe = popen(command.c_str(), "r");
  REQUIRE(pipe != nullptr);
  char buffer[4096];
  std::size_t n;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) r.output.append(buffer, n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("morphcl-cli-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_obj(const fs::path& path, const Shape& shape) {
  std::ofstream out(path);
  out.precision(17);
  for (int i = 0; i < shape.n_vertices(); ++i) out << "v " << shape.V(i, 0) << ' ' << shape.V(i, 1) << ' ' << shape.V(i, 2) << '\n';
  for (int f = 0; f < shape.n_faces(); ++f)
    out << "f " << shape.F(f, 0) + 1 << ' ' << shape.F(f, 1) + 1 << ' ' << shape.F(f, 2) + 1 << '\n';
}

std::string q(const fs::path& p) { return "\"" + p.string() + "\""; }

}  // namespace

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
      {"linear " + a + " " + a + out, 64, {"--frames"}},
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
  CHECK(fs::exists(dir / "out.npy"));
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
  CHECK(checked.output.find("batched PCG") != std::string::npos);
  CHECK(checked.output.find(": ok") != std::string::npos);
  std::ofstream(dir / "anchors.txt") << "0\n7.5\n";
  const Run bad = run("differential " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 3 --mask " + q(dir / "mask.txt") +
                      " --anchors " + q(dir / "anchors.txt") + " -o " + q(dir / "x"));
  INFO(bad.output);
  CHECK(bad.code == 65);
  CHECK(bad.output.find("anchors.txt:2") != std::string::npos);
  fs::remove_all(dir);
}
