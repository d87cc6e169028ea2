// mpirun -n R morphcl METHOD ... end to end, on this machine's ranks (OpenMPI, --oversubscribe): the ranks together
// write what one process writes, byte for byte (linear, affine, intrinsic) or to the solver's tolerance
// (differential, ARAP); a rank that fails fails the run with its message and leaves no output. Skipped, saying so,
// when the command line was built without MPI.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "morphcl/check.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/io/io.hpp"
#include "test_cli_util.hpp"
#include "test_skip.hpp"

using namespace morphcl_test;

namespace {

bool have_mpi() {
  if (std::string(MORPHCL_MPIEXEC).empty()) {
    skip("morphcl was built without MPI (Debian: apt-get install openmpi-bin libopenmpi-dev, then configure again)");
    return false;
  }
  return true;
}

/// `mpirun -n ranks` running `program` (morphcl with its arguments, or a shell line), as root too, more ranks than
/// cores, shared memory without ptrace-based copies (which containers refuse).
Run mpirun(int ranks, const std::string& program) {
  return run_command("OMPI_MCA_btl_vader_single_copy_mechanism=none \"" MORPHCL_MPIEXEC
                     "\" --allow-run-as-root --oversubscribe -n " +
                     std::to_string(ranks) + " " + program);
}
std::string exe() { return "\"" MORPHCL_EXE "\" "; }

/// The names in `dir` that are not `keep`: what a run left beside its output.
std::vector<std::string> others_in(const fs::path& dir, const std::vector<std::string>& keep) {
  std::vector<std::string> out;
  for (const auto& name : names_in(dir))
    if (std::find(keep.begin(), keep.end(), name) == keep.end()) out.push_back(name);
  return out;
}

}  // namespace

TEST_CASE("cli mpi: 1, 2 and 3 ranks write linear, affine and intrinsic frames byte for byte as one process",
          "[cli][mpi]") {
  if (!have_mpi()) return;
  const fs::path dir = fresh_dir("mpi-bytes");
  const morphcl::Shape sphere = morphcl::icosphere(2);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", morphcl::bumpy_copy(sphere, 2.0));
  std::ofstream(dir / "p.txt") << "0 0\n2 0\n2 1\n0 1\n";
  std::ofstream(dir / "r.txt") << "3 3\n1 3\n1 2\n3 2\n";
  const std::string meshes = q(dir / "a.obj") + " " + q(dir / "b.obj");
  struct Case {
    std::string command, format;
  };
  const std::vector<Case> cases = {
      {"linear " + meshes + " -n 17", "pc2"},
      {"linear " + meshes + " -n 17 --frames 2-15:3,16", "npy"},
      {"affine " + meshes + " -n 17", "npy"},
      {"affine " + meshes + " -n 17 --fps 30", "mdd"},
      {"affine " + meshes + " -n 17 --normals", "glb"},
      {"linear " + meshes + " -n 17", "obj"},
      {"intrinsic " + q(dir / "p.txt") + " " + q(dir / "r.txt") + " -n 17", "npy"},
      {"intrinsic " + q(dir / "p.txt") + " " + q(dir / "r.txt") + " -n 3", "txt"},
  };
  int k = 0;
  for (const Case& c : cases) {
    const bool single = c.format != "obj" && c.format != "txt";
    const std::string ext = single ? "." + c.format : "";
    const std::string format = single ? "" : " --format " + c.format;
    const fs::path one = dir / ("one" + std::to_string(k) + ext);
    const Run whole = run(c.command + format + " -q -o " + q(one));
    INFO(c.command << format << "\n" << whole.output);
    REQUIRE(whole.code == 0);
    for (const int ranks : {1, 2, 3}) {
      const fs::path out = dir / ("ranks" + std::to_string(k) + "-" + std::to_string(ranks) + ext);
      const Run r = mpirun(ranks, exe() + c.command + format + " -o " + q(out));
      INFO(ranks << " ranks\n" << r.output);
      REQUIRE(r.code == 0);
      if (single) {
        CHECK(file_bytes(out) == file_bytes(one));
        // stdout names the output once; the ranks' shard files are gone.
        CHECK(r.output.find(out.string() + "\n") != std::string::npos);
        if (ranks > 1) CHECK(r.output.find(std::to_string(ranks) + " ranks made") != std::string::npos);
      } else {
        REQUIRE(names_in(out) == names_in(one));
        for (const auto& name : names_in(one)) CHECK(file_bytes(out / name) == file_bytes(one / name));
      }
    }
    ++k;
  }
  // Nothing but the inputs and the outputs: no shard, temporary or lock file is left.
  for (const auto& name : names_in(dir)) {
    INFO(name);
    CHECK(name.find(".shard-") == std::string::npos);
    CHECK(name.find(".part") == std::string::npos);
    CHECK(name.find(".lock") == std::string::npos);
  }
  fs::remove_all(dir);
}

TEST_CASE("cli mpi: differential and arap ranks agree with one process within the solver's tolerance", "[cli][mpi]") {
  if (!have_mpi()) return;
  const fs::path dir = fresh_dir("mpi-solved");
  const morphcl::Shape sphere = morphcl::icosphere(2);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", morphcl::bumpy_copy(sphere, 0.6));
  {
    std::ofstream onset(dir / "onset.txt");
    for (int i = 0; i < sphere.n_vertices(); ++i) onset << 0.5 * (sphere.V(i, 2) + 1.0) << "\n";
  }
  write_obj(dir / "straight.obj", morphcl::bending_strip(0, 30, 3));
  write_obj(dir / "bent.obj", morphcl::bending_strip(2.6, 30, 3));
  const std::string wave =
      "differential " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 17 --onset " + q(dir / "onset.txt");
  const std::string arap = "arap " + q(dir / "straight.obj") + " " + q(dir / "bent.obj") + " -n 17";
  for (const std::string& command : {wave, arap}) {
    INFO(command);
    const Run whole = run(command + " -q -o " + q(dir / "one.npy"));
    INFO(whole.output);
    REQUIRE(whole.code == 0);
    for (const int ranks : {2, 3}) {
      const Run r = mpirun(ranks, exe() + command + " -q -o " + q(dir / "ranks.npy"));
      INFO(ranks << " ranks\n" << r.output);
      REQUIRE(r.code == 0);
      // Each rank solves its own frames (warm starts within its range): equal to the solver's tolerance.
      CHECK(frames_difference(dir / "one.npy", dir / "ranks.npy") <=
            morphcl::solved_frame_tolerance(morphcl::Precision::f32));
      fs::remove(dir / "ranks.npy");
    }
  }
  fs::remove_all(dir);
}

TEST_CASE("cli mpi: a rank that fails fails the run with its message, and no output is written", "[cli][mpi]") {
  if (!have_mpi()) return;
  const fs::path dir = fresh_dir("mpi-fail");
  const morphcl::Shape sphere = morphcl::icosphere(3);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", morphcl::bumpy_copy(sphere, 1.0));
  const std::vector<std::string> inputs = {"a.obj", "b.obj"};
  const std::string good = exe() + "linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 400";
  const std::string bad = exe() + "linear " + q(dir / "a.obj") + " " + q(dir / "gone.obj") + " -n 400";
  for (const std::string out : {"x.pc2", "x.glb"}) {
    INFO(out);
    // Rank 1 of 3 cannot read an input (its command line names one that is not there); the others stop.
    const Run r = mpirun(3, "sh -c 'if [ \"$OMPI_COMM_WORLD_RANK\" = 1 ]; then exec " + bad + " -o " +
                                q(dir / out) + "; else exec " + good + " -o " + q(dir / out) + "; fi'");
    INFO(r.output);
    CHECK(r.code == 66);
    CHECK(r.output.find("MPI rank 1 of 3 (shard 2/3)") != std::string::npos);
    CHECK(r.output.find("gone.obj") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / out));
    // No temporary or lock is left; a complete shard of a rank that finished first may stay (a rerun with
    // --no-overwrite keeps it), but nothing named like the output.
    for (const auto& name : others_in(dir, inputs)) {
      INFO(name);
      CHECK(name.find(".shard-") != std::string::npos);
      CHECK(name.find(".part") == std::string::npos);
      CHECK(name.find(".lock") == std::string::npos);
    }
    for (const auto& name : others_in(dir, inputs)) fs::remove(dir / name);
  }
  // A sequence: the failing rank writes nothing, and the run fails.
  const Run seq = mpirun(2, "sh -c 'if [ \"$OMPI_COMM_WORLD_RANK\" = 0 ]; then exec " + bad + " -o " +
                                q(dir / "seq") + "; else exec " + good + " -o " + q(dir / "seq") + "; fi'");
  INFO(seq.output);
  CHECK(seq.code == 66);
  CHECK(seq.output.find("MPI rank 0 of 2 (shard 1/2)") != std::string::npos);
  // --shard is the ranks' own business under mpirun.
  const Run shard = mpirun(2, good + " --shard 1/2 -o " + q(dir / "y.npy"));
  INFO(shard.output);
  CHECK(shard.code == 64);
  CHECK(shard.output.find("under mpirun") != std::string::npos);
  CHECK_FALSE(fs::exists(dir / "y.npy"));
  fs::remove_all(dir);
}

TEST_CASE("cli mpi: a command without frames runs once, on rank 0, and every rank exits with its code",
          "[cli][mpi]") {
  if (!have_mpi()) return;
  const fs::path dir = fresh_dir("mpi-once");
  const morphcl::Shape sphere = morphcl::icosphere(1);
  write_obj(dir / "a.obj", sphere);
  const Run info = mpirun(3, exe() + "info " + q(dir / "a.obj"));
  INFO(info.output);
  CHECK(info.code == 0);
  // One report, not three.
  const std::string line = (dir / "a.obj").string() + ": 3-D mesh, 42 vertices";
  const auto first = info.output.find(line);
  REQUIRE(first != std::string::npos);
  CHECK(info.output.find(line, first + 1) == std::string::npos);
  // Rank 0's failure is every rank's exit code.
  const Run missing = mpirun(2, exe() + "info " + q(dir / "gone.obj"));
  INFO(missing.output);
  CHECK(missing.code == 66);
  fs::remove_all(dir);
}
