// --shard I/N and morphcl merge end to end: N processes of one command line fill one output, byte for byte what one
// process writes (linear, affine, intrinsic) or to the solver's tolerance (differential, ARAP); a bad set of shards
// is refused by name with nothing written.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "morphcl/check.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/io/io.hpp"
#include "morphcl/io/shard.hpp"
#include "test_cli_util.hpp"

using namespace morphcl_test;

namespace {

/// Runs `command -o output` as `count` shard processes one after another, then `merge output` when the output is
/// one file; returns the merge's (or the last shard's) run.
Run run_sharded(const std::string& command, const fs::path& output, int count, bool single_file) {
  for (int i = 1; i <= count; ++i) {
    const Run shard = run(command + " -q --shard " + std::to_string(i) + "/" + std::to_string(count) + " -o " +
                          q(output));
    INFO(shard.output);
    REQUIRE(shard.code == 0);
    if (!single_file) continue;
    CHECK(fs::exists(morphcl::shard_path(output.string(), i, count)));
    CHECK_FALSE(fs::exists(output));
  }
  if (!single_file) return {0, ""};
  const Run merged = run("merge " + q(output));
  INFO(merged.output);
  REQUIRE(merged.code == 0);
  return merged;
}

}  // namespace

TEST_CASE("cli shard: shards then merge are the bytes of one process for linear, affine and intrinsic",
          "[cli][shard]") {
  const fs::path dir = fresh_dir("shard-bytes");
  const morphcl::Shape sphere = morphcl::icosphere(2);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", morphcl::bumpy_copy(sphere, 2.0));
  std::ofstream(dir / "p.txt") << "0 0\n2 0\n2 1\n0 1\n";
  std::ofstream(dir / "r.txt") << "3 3\n1 3\n1 2\n3 2\n";
  const std::string meshes = q(dir / "a.obj") + " " + q(dir / "b.obj");
  struct Case {
    std::string command, format;
    int count;
  };
  const std::vector<Case> cases = {
      {"linear " + meshes + " -n 17", "pc2", 3},
      {"linear " + meshes + " -n 17 --frames 2-15:3,16", "npy", 3},
      {"linear " + meshes + " -n 3", "mdd", 3},
      {"linear " + meshes + " -n 1", "npy", 1},
      {"affine " + meshes + " -n 17 --fps 30", "usda", 3},
      {"affine " + meshes + " -n 17 --normals", "glb", 2},
      {"affine " + meshes + " -n 17 --precision double", "npy", 7},
      {"affine " + meshes + " -n 17 --device reference", "pc2", 17},
      {"affine " + meshes + " -n 17", "obj", 3},
      {"intrinsic " + q(dir / "p.txt") + " " + q(dir / "r.txt") + " -n 17", "npy", 3},
      {"intrinsic " + q(dir / "p.txt") + " " + q(dir / "r.txt") + " -n 17 --frames 1-17:2", "txt", 3},
  };
  int k = 0;
  for (const Case& c : cases) {
    INFO(c.command << " into " << c.format << " by " << c.count << " shards");
    const bool single = c.format != "obj" && c.format != "txt";
    const fs::path one = dir / ("one" + std::to_string(k) + (single ? "." + c.format : ""));
    const fs::path sharded = dir / ("sharded" + std::to_string(k) + (single ? "." + c.format : ""));
    ++k;
    const std::string format = single ? "" : " --format " + c.format;
    const Run whole = run(c.command + format + " -q -o " + q(one));
    INFO(whole.output);
    REQUIRE(whole.code == 0);
    run_sharded(c.command + format, sharded, c.count, single);
    if (single) {
      REQUIRE(file_bytes(sharded) == file_bytes(one));
    } else {
      REQUIRE(names_in(sharded) == names_in(one));
      for (const auto& name : names_in(one)) REQUIRE(file_bytes(sharded / name) == file_bytes(one / name));
    }
  }
  fs::remove_all(dir);
}

TEST_CASE("cli shard: differential and arap shards merge to a one-process run within the solver's tolerance",
          "[cli][shard]") {
  const fs::path dir = fresh_dir("shard-solved");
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
  for (const std::string& command : {wave, arap, wave + " --device reference", arap + " --device reference"}) {
    INFO(command);
    const bool reference = command.find("reference") != std::string::npos;
    const Run whole = run(command + " -q -o " + q(dir / "one.npy"));
    INFO(whole.output);
    REQUIRE(whole.code == 0);
    run_sharded(command, dir / "sharded.npy", 3, true);
    // Each shard solves its own frames (warm starts within its range): equal to the solver's tolerance, and on the
    // reference (every frame its own back-substitution of one factorisation) to rounding.
    const double tolerance =
        reference ? 1e-12 : morphcl::solved_frame_tolerance(morphcl::Precision::f32);
    CHECK(frames_difference(dir / "one.npy", dir / "sharded.npy") <= tolerance);
    fs::remove(dir / "sharded.npy");
    for (const auto& shard : morphcl::find_shards((dir / "sharded.npy").string())) fs::remove(shard);
  }
  fs::remove_all(dir);
}

TEST_CASE("cli shard: merge refuses a missing, duplicated, foreign or truncated shard by name and writes nothing",
          "[cli][shard]") {
  const fs::path dir = fresh_dir("shard-refuse");
  const morphcl::Shape sphere = morphcl::icosphere(1);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", morphcl::bumpy_copy(sphere, 1.0));
  const std::string command = "linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 7 -q";
  const fs::path out = dir / "f.pc2";
  for (int i = 1; i <= 3; ++i)
    REQUIRE(run(command + " --shard " + std::to_string(i) + "/3 -o " + q(out)).code == 0);
  REQUIRE(run("linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 8 -q --shard 2/3 -o " +
              q(dir / "other.pc2")).code == 0);
  const std::string s1 = morphcl::shard_path(out.string(), 1, 3), s2 = morphcl::shard_path(out.string(), 2, 3),
                    s3 = morphcl::shard_path(out.string(), 3, 3);
  const std::string foreign = morphcl::shard_path((dir / "other.pc2").string(), 2, 3);
  const auto refused = [&](const std::string& arguments, int code, const std::vector<std::string>& parts) {
    const Run r = run("merge " + arguments);
    INFO("merge " << arguments << "\n" << r.output);
    CHECK(r.code == code);
    for (const auto& part : parts) CHECK(r.output.find(part) != std::string::npos);
    CHECK_FALSE(fs::exists(out));
  };
  refused(q(out) + " " + q(s1) + " " + q(s3), 66, {"1 of 3 shards missing", s2});
  refused(q(out) + " " + q(s1) + " " + q(s2) + " " + q(s3) + " " + q(s2), 65, {"shard 2 of 3 is given twice"});
  refused(q(out) + " " + q(s1) + " " + q(foreign) + " " + q(s3), 65, {foreign, "another run"});
  refused(q(dir / "f.npy") + " " + q(s1) + " " + q(s2) + " " + q(s3), 64, {"f.npy is not a .pc2 file"});
  refused(q(dir / "nothing.pc2"), 66, {"no shards of", "nothing.pc2"});
  const std::string whole = file_bytes(s2);
  std::ofstream(s2, std::ios::binary | std::ios::trunc) << whole.substr(0, whole.size() - 12);
  refused(q(out), 65, {s2, "truncated"});
  std::ofstream(s2, std::ios::binary | std::ios::trunc) << whole;

  // Without shards named, merge takes OUT's shards beside it; --remove deletes them once OUT is in place.
  const Run merged = run("merge --remove " + q(out));
  INFO(merged.output);
  REQUIRE(merged.code == 0);
  CHECK(merged.output.find("merged 3 shards") != std::string::npos);
  CHECK(fs::exists(out));
  CHECK_FALSE(fs::exists(s1));
  CHECK_FALSE(fs::exists(s2));
  CHECK_FALSE(fs::exists(s3));
  fs::remove_all(dir);
}

TEST_CASE("cli shard: --shard is I/N with 1 <= I <= N <= frames, and a complete shard is kept by --no-overwrite",
          "[cli][shard]") {
  const fs::path dir = fresh_dir("shard-options");
  const morphcl::Shape sphere = morphcl::icosphere(1);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", morphcl::bumpy_copy(sphere, 1.0));
  const std::string command = "linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 5";
  for (const std::string bad : {"0/3", "4/3", "3", "a/b", "1/0"}) {
    const Run r = run(command + " --shard " + bad + " -o " + q(dir / "x.npy"));
    INFO(bad << "\n" << r.output);
    CHECK(r.code == 64);
    CHECK(r.output.find("--shard '" + bad + "'") != std::string::npos);
  }
  const Run too_many = run(command + " --shard 1/6 -o " + q(dir / "x.npy"));
  INFO(too_many.output);
  CHECK(too_many.code == 64);
  CHECK(too_many.output.find("the run has 5 frames, so at most 5 shards") != std::string::npos);
  const Run preview = run(command + " --shard 1/2 --preview " + q(dir / "p.png") + " -o " + q(dir / "x.npy"));
  CHECK(preview.code == 64);
  CHECK(preview.output.find("--shard with --preview") != std::string::npos);
  CHECK(names_in(dir) == std::vector<std::string>{"a.obj", "b.obj"});

  // A shard that failed (an input it cannot read) leaves no shard file.
  const Run missing = run("linear " + q(dir / "a.obj") + " " + q(dir / "gone.obj") + " -n 5 --shard 1/2 -o " +
                          q(dir / "x.npy"));
  CHECK(missing.code == 66);
  CHECK(names_in(dir) == std::vector<std::string>{"a.obj", "b.obj"});

  // A task run again (a render farm's retry) keeps its complete shard; one of another run is replaced.
  REQUIRE(run(command + " -q --shard 2/2 -o " + q(dir / "x.npy")).code == 0);
  const Run again = run(command + " --no-overwrite --shard 2/2 -o " + q(dir / "x.npy"));
  INFO(again.output);
  CHECK(again.code == 0);
  CHECK(again.output.find("nothing to do") != std::string::npos);
  const std::string shard = morphcl::shard_path((dir / "x.npy").string(), 2, 2);
  const std::string before = file_bytes(shard);
  const Run other = run("linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") +
                        " -n 6 --no-overwrite --shard 2/2 -o " + q(dir / "x.npy"));
  INFO(other.output);
  CHECK(other.code == 0);
  CHECK(other.output.find("is replaced: it is a shard of another run") != std::string::npos);
  CHECK(file_bytes(shard) != before);
  // The sequence's shards need no merge: their frames go under their numbers.
  REQUIRE(run(command + " -q --shard 2/2 -o " + q(dir / "seq")).code == 0);
  CHECK(names_in(dir / "seq") == std::vector<std::string>{"frame.0003.obj", "frame.0004.obj", "frame.0005.obj"});
  fs::remove_all(dir);
}

TEST_CASE("cli shard: the shards of a sequence run at once into one folder, and two runs of one shard do not",
          "[cli][shard]") {
  const fs::path dir = fresh_dir("shard-concurrent");
  const morphcl::Shape sphere = morphcl::icosphere(4);
  write_obj(dir / "a.obj", sphere);
  write_obj(dir / "b.obj", morphcl::bumpy_copy(sphere, 1.0));
  const std::string command = "\"" MORPHCL_EXE "\" linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 300 -q";
  REQUIRE(run_command(command + " -o " + q(dir / "whole") + " > /dev/null").code == 0);
  // Both shards hold their claims for the whole run (300 frames), so they overlap in time.
  const auto at_once = [&](const std::string& first, const std::string& second) {
    run_command("( " + command + " --shard " + first + " -o " + q(dir / "seq") + " > /dev/null 2> " + q(dir / "e1") +
                "; echo $? > " + q(dir / "c1") + " ) & ( " + command + " --shard " + second + " -o " +
                q(dir / "seq") + " > /dev/null 2> " + q(dir / "e2") + "; echo $? > " + q(dir / "c2") + " ) & wait");
    return std::vector<int>{std::stoi(file_bytes(dir / "c1")), std::stoi(file_bytes(dir / "c2"))};
  };
  const std::vector<int> codes = at_once("1/2", "2/2");
  INFO(file_bytes(dir / "e1") << file_bytes(dir / "e2"));
  CHECK(codes == std::vector<int>{0, 0});
  const std::vector<std::string> whole = names_in(dir / "whole");
  REQUIRE(whole.size() == 300);
  CHECK(names_in(dir / "seq") == whole);
  for (const std::string& name : whole) CHECK(file_bytes(dir / "seq" / name) == file_bytes(dir / "whole" / name));
  // The same shard twice at once: one finds the other's claim (73) or they ran one after the other.
  fs::remove_all(dir / "seq");
  const std::vector<int> twice = at_once("1/2", "1/2");
  INFO(file_bytes(dir / "e1") << file_bytes(dir / "e2"));
  CHECK(((twice[0] == 0 && twice[1] == 0) || (twice[0] == 0 && twice[1] == 73) || (twice[0] == 73 && twice[1] == 0)));
  CHECK(names_in(dir / "seq").size() == 150);
  fs::remove_all(dir);
}
