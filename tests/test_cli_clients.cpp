// Real clients: the programs users load the frames into, run on the files the command line writes. usd-core (its
// validators, and the points at every time code), pygltflib (an independent glTF reader: targets, bounds, key
// times) and Debian's Blender headless (Mesh Cache on PC2 and MDD, the glTF importer): each must show frame number k
// at time code or scene frame k, equal to frame k of the NPY output. The scripts are tests/clients/*.py; usd-core
// and pygltflib come from PyPI into build/clients-venv (scripts/setup.sh), Blender from Debian.
#include <cstdlib>
#include <string>

#include "morphcl/frames.hpp"
#include "morphcl/io/builtin_shapes.hpp"
#include "test_cli_util.hpp"
#include "test_skip.hpp"

using namespace morphcl_test;

namespace {

constexpr int kFrames = 7;
constexpr double kFps = 24;

/// One run's frames in every format a client reads, and the NPY frames they are checked against: an affine morph
/// of a 162-vertex sphere into a bumpy copy turned by 150 degrees (every vertex moves, and not along a line).
struct ClientFiles {
  fs::path dir;
  std::string first_obj, first_ply, npy, usda, glb, pc2, mdd;
};

const ClientFiles& client_files() {
  static const ClientFiles files = [] {
    ClientFiles f;
    f.dir = fresh_dir("clients");
    const morphcl::Shape sphere = morphcl::icosphere(2);
    write_obj(f.dir / "a.obj", sphere);
    write_obj(f.dir / "b.obj", morphcl::bumpy_copy(sphere, 150.0 * morphcl::kPi / 180.0));
    const std::string inputs = q(f.dir / "a.obj") + " " + q(f.dir / "b.obj");
    for (const std::string format : {"npy", "usda", "glb", "pc2", "mdd"}) {
      const Run r = run("affine " + inputs + " -n " + std::to_string(kFrames) + " --fps 24 -q -o " +
                        q(f.dir / ("frames." + format)));
      INFO(r.output);
      REQUIRE(r.code == 0);
    }
    const Run first = run("affine " + inputs + " -n " + std::to_string(kFrames) + " --frames 1 -q -o " +
                          q(f.dir / "first.obj"));
    INFO(first.output);
    REQUIRE(first.code == 0);
    const Run first_ply = run("affine " + inputs + " -n " + std::to_string(kFrames) + " --frames 1 -q -o " +
                              q(f.dir / "first.ply"));
    INFO(first_ply.output);
    REQUIRE(first_ply.code == 0);
    f.first_obj = (f.dir / "first.0001.obj").string();
    f.first_ply = (f.dir / "first.0001.ply").string();
    f.npy = (f.dir / "frames.npy").string();
    f.usda = (f.dir / "frames.usda").string();
    f.glb = (f.dir / "frames.glb").string();
    f.pc2 = (f.dir / "frames.pc2").string();
    f.mdd = (f.dir / "frames.mdd").string();
    return f;
  }();
  return files;
}

std::string script(const std::string& name) { return q(fs::path(MORPHCL_CLIENT_SCRIPTS) / name); }

/// The Python that has usd-core and pygltflib: $MORPHCL_CLIENTS_PYTHON, else the build's virtual environment.
std::string clients_python() {
  const char* env = std::getenv("MORPHCL_CLIENTS_PYTHON");
  return env && *env ? env : MORPHCL_CLIENTS_VENV "/bin/python3";
}

bool python_has(const std::string& module) {
  return run_command(q(clients_python()) + " -c 'import numpy, " + module + "' > /dev/null").code == 0;
}

}  // namespace

TEST_CASE("clients: usd-core's validators report nothing on the USDA, whose points equal the frames at codes 1..N",
          "[cli][clients]") {
  if (!python_has("pxr")) {
    skip("usd-core not found in " + clients_python() + " (scripts/setup.sh installs it from PyPI into "
         "build/clients-venv): the USDA is not checked by usd-core");
    return;
  }
  const ClientFiles& f = client_files();
  const Run r = run_command(q(clients_python()) + " " + script("check_usda.py") + " " + q(f.usda) + " " + q(f.npy));
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK(r.output.find("no validator reports") != std::string::npos);
}

TEST_CASE("clients: pygltflib reads the GLB's targets, bounds, one-hot weights and keys at k / fps",
          "[cli][clients]") {
  if (!python_has("pygltflib")) {
    skip("pygltflib not found in " + clients_python() + " (scripts/setup.sh installs it from PyPI into "
         "build/clients-venv): the GLB is not checked by an independent reader");
    return;
  }
  const ClientFiles& f = client_files();
  const Run r = run_command(q(clients_python()) + " " + script("check_glb.py") + " " + q(f.glb) + " " + q(f.npy) +
                            " " + std::to_string(kFps));
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK(r.output.find("pygltflib: 7 targets") != std::string::npos);
}

TEST_CASE("clients: Blender shows frame k at scene frame k through Mesh Cache (PC2, MDD) and the glTF importer",
          "[cli][clients]") {
  if (run_command("command -v blender > /dev/null").code != 0) {
    skip("blender not found (Debian: apt-get install blender): the files are not checked in Blender");
    return;
  }
  const ClientFiles& f = client_files();
  // --python-exit-code: an exception in the script fails the run too (Blender exits 0 after one otherwise).
  const Run r = run_command("blender -b --factory-startup --python-exit-code 2 --python " +
                            script("blender_check.py") + " -- " + q(f.first_obj) + " " + q(f.first_ply) + " " +
                            q(f.pc2) + " " + q(f.mdd) + " " + q(f.glb) + " " + q(f.npy));
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK(r.output.find("blender Mesh Cache PC2: scene frames [1, 2, 4, 7] checked") != std::string::npos);
  CHECK(r.output.find("blender Mesh Cache MDD: scene frames [1, 2, 4, 7] checked") != std::string::npos);
  CHECK(r.output.find("blender PLY importer: scene frames [1] checked") != std::string::npos);
  CHECK(r.output.find("blender glTF importer: scene frames [1, 2, 4, 7] checked") != std::string::npos);
  CHECK(r.output.find("FAILED") == std::string::npos);
}
