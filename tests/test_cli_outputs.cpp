// Outputs that are never lost, mixed or turned into inputs: one run per output at a time, frames final as soon
// as they are written, clean stops on SIGINT and SIGTERM, no frame that is not finite, and plain errors for edge
// arguments.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/io/io.hpp"
#include "test_skip.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace morphcl;

namespace {

struct Run {
  int code = -1;
  std::string output;  // stdout and stderr together
};

// A shell command line as it is.
Run shell(const std::string& command_line) {
  const std::string command = "( " + command_line + " ) 2>&1";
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

Run run(const std::string& arguments) { return shell("\"" MORPHCL_EXE "\" " + arguments); }

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("morphcl-outputs-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string q(const fs::path& p) { return "\"" + p.string() + "\""; }

std::string bytes_of(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_obj(const fs::path& path, const Shape& shape) {
  std::ofstream out(path);
  out.precision(17);
  for (int i = 0; i < shape.n_vertices(); ++i) out << "v " << shape.V(i, 0) << ' ' << shape.V(i, 1) << ' ' << shape.V(i, 2) << '\n';
  for (int f = 0; f < shape.n_faces(); ++f)
    out << "f " << shape.F(f, 0) + 1 << ' ' << shape.F(f, 1) + 1 << ' ' << shape.F(f, 2) + 1 << '\n';
}

// Two corresponding meshes in `dir`: a.obj and b.obj (the level-3 icosphere, 642 vertices, and a bumpy copy).
void write_pair(const fs::path& dir) {
  const Shape a = icosphere(3);
  write_obj(dir / "a.obj", a);
  write_obj(dir / "b.obj", bumpy_copy(a, 0.7));
}

// Every file in `dir` (recursively) whose name holds `text`.
std::vector<std::string> files_with(const fs::path& dir, const std::string& text) {
  std::vector<std::string> found;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    if (entry.path().filename().string().find(text) != std::string::npos) found.push_back(entry.path().string());
  return found;
}

// The same files with the same bytes in both folders (the names relative to each).
void require_same_tree(const fs::path& a, const fs::path& b) {
  std::vector<std::string> names_a, names_b;
  for (const auto& e : fs::directory_iterator(a)) names_a.push_back(e.path().filename().string());
  for (const auto& e : fs::directory_iterator(b)) names_b.push_back(e.path().filename().string());
  std::sort(names_a.begin(), names_a.end());
  std::sort(names_b.begin(), names_b.end());
  REQUIRE(names_a == names_b);
  for (const auto& name : names_a) {
    INFO(name);
    CHECK(bytes_of(a / name) == bytes_of(b / name));
  }
}

// Starts morphcl with `arguments` (split on spaces; no quoting) with stdout and stderr into `log`.
pid_t start(const std::vector<std::string>& arguments, const fs::path& log) {
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
    }
    std::vector<char*> argv{const_cast<char*>(MORPHCL_EXE)};
    for (const auto& a : arguments) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(MORPHCL_EXE, argv.data());
    _exit(127);
  }
  return pid;
}

// Waits until `dir` holds at least `count` finished frames (frame.*.obj), at most 60 s.
bool wait_for_frames(const fs::path& dir, std::size_t count) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    std::size_t done = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string name = e.path().filename().string();
      if (name.rfind("frame.", 0) == 0 && name.size() > 4 && name.compare(name.size() - 4, 4, ".obj") == 0) ++done;
    }
    if (done >= count) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

int exit_status(pid_t pid, bool* signalled = nullptr) {
  int status = 0;
  waitpid(pid, &status, 0);
  if (signalled) *signalled = WIFSIGNALED(status);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST_CASE("cli outputs: a run stops with 73 while another live run holds the output", "[cli][outputs]") {
  const fs::path dir = fresh_dir("claim");
  write_pair(dir);
  fs::create_directories(dir / "f");
  // Hold the claim as a running morphcl would: the lock file beside the output, locked.
  const fs::path lock = dir / "f" / ".frame.%d.obj.lock";
  const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT, 0644);
  REQUIRE(fd >= 0);
  REQUIRE(flock(fd, LOCK_EX | LOCK_NB) == 0);
  const std::string holder = std::to_string(getpid()) + "-0badc0de\n";
  REQUIRE(::write(fd, holder.data(), holder.size()) == static_cast<ssize_t>(holder.size()));
  const Run r = run("linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 5 -o " + q(dir / "f/frame.%d.obj"));
  INFO(r.output);
  CHECK(r.code == 73);
  CHECK(r.output.find("being written by another morphcl run (pid " + std::to_string(getpid())) != std::string::npos);
  CHECK(files_with(dir / "f", "obj") == std::vector<std::string>{lock.string()});  // nothing written
  ::close(fd);  // the run ends: its lock goes with it (a stale claim now)
  const Run again = run("linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 5 -o " + q(dir / "f/frame.%d.obj"));
  INFO(again.output);
  CHECK(again.code == 0);
  CHECK(fs::exists(dir / "f" / "frame.5.obj"));
  CHECK(!fs::exists(lock));  // removed when the run ended
  fs::remove_all(dir);
}

TEST_CASE("cli outputs: a stale claim is taken over and its temporaries removed", "[cli][outputs]") {
  const fs::path dir = fresh_dir("stale");
  write_pair(dir);
  fs::create_directories(dir / "f");
  // What a run killed with -9 leaves: its unlocked claim and the temporary of the frame it was writing.
  std::ofstream(dir / "f" / ".anim.pc2.lock") << "999999-deadbeef\n";
  std::ofstream(dir / "f" / "anim.pc2.part-999999-deadbeef") << "half a file";
  const Run r = run("linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 4 -o " + q(dir / "f/anim.pc2"));
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK(files_with(dir, ".part").empty());
  CHECK(files_with(dir, ".lock").empty());
  CHECK(read_frames((dir / "f" / "anim.pc2").string()).n_frames == 4);
  fs::remove_all(dir);
}

TEST_CASE("cli outputs: two runs at once on one output never mix", "[cli][outputs]") {
  const fs::path dir = fresh_dir("concurrent");
  write_pair(dir);
  const std::string args = "linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 400 -q -o ";
  REQUIRE(run(args + q(dir / "clean") + " > /dev/null").code == 0);
  REQUIRE(run(args + q(dir / "clean.pc2")).code == 0);
  for (const std::string& out : {std::string("seq"), std::string("one.pc2")}) {
    INFO(out);
    const Run r = shell("( " + std::string("\"" MORPHCL_EXE "\" ") + args + q(dir / out) +
                      " > /dev/null 2> " + q(dir / "e1") + "; echo $? > " + q(dir / "c1") + " ) & ( " +
                      std::string("\"" MORPHCL_EXE "\" ") + args + q(dir / out) + " > /dev/null 2> " +
                      q(dir / "e2") + "; echo $? > " + q(dir / "c2") + " ) & wait");
    (void)r;
    const int c1 = std::stoi(bytes_of(dir / "c1")), c2 = std::stoi(bytes_of(dir / "c2"));
    INFO(bytes_of(dir / "e1") << bytes_of(dir / "e2"));
    // Either one found the other running (73, before writing anything) or they ran one after the other.
    CHECK(((c1 == 0 && c2 == 0) || (c1 == 0 && c2 == 73) || (c1 == 73 && c2 == 0)));
    if (out == "seq") {
      require_same_tree(dir / "clean", dir / out);
    } else {
      CHECK(bytes_of(dir / out) == bytes_of(dir / "clean.pc2"));
    }
    CHECK(files_with(dir, ".part").empty());
  }
  fs::remove_all(dir);
}

TEST_CASE("cli outputs: an output that is an input is refused before any work", "[cli][outputs]") {
  const fs::path dir = fresh_dir("input");
  write_pair(dir);
  fs::copy_file(dir / "a.obj", dir / "frame.0003.obj");
  const std::string before = bytes_of(dir / "frame.0003.obj");
  SECTION("by its own name") {
    const Run r = run("linear " + q(dir / "frame.0003.obj") + " " + q(dir / "b.obj") + " -n 3 -o " + q(dir));
    INFO(r.output);
    CHECK(r.code == 64);
    CHECK(r.output.find("frame.0003.obj is one of the inputs") != std::string::npos);
  }
  SECTION("through a hard link and a symbolic link") {
    fs::create_directories(dir / "out");
    fs::create_hard_link(dir / "frame.0003.obj", dir / "out" / "frame.0002.obj");
    fs::create_symlink(dir / "b.obj", dir / "out" / "frame.0001.obj");
    const Run r = run("linear " + q(dir / "frame.0003.obj") + " " + q(dir / "b.obj") + " -n 3 -o " + q(dir / "out"));
    INFO(r.output);
    CHECK(r.code == 64);
    CHECK(r.output.find("is one of the inputs") != std::string::npos);
  }
  SECTION("a mask file as the preview") {
    std::ofstream mask(dir / "m.txt");
    for (int i = 0; i < icosphere(3).n_vertices(); ++i) mask << "1\n";
    mask.close();
    const Run r = run("linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 3 --mask " + q(dir / "m.txt") +
                      " -o " + q(dir / "out2") + " --preview " + q(dir / "m.txt"));
    INFO(r.output);
    CHECK(r.code == 64);
    CHECK(!fs::exists(dir / "out2" / "frame.0001.obj"));
  }
  CHECK(bytes_of(dir / "frame.0003.obj") == before);
  CHECK(bytes_of(dir / "a.obj") == before);
  fs::remove_all(dir);
}

TEST_CASE("cli outputs: killed or interrupted or terminated runs keep their frames and resume to a clean run's bytes",
          "[cli][outputs]") {
  const fs::path dir = fresh_dir("resume");
  write_pair(dir);
  const std::vector<std::string> args{"linear", (dir / "a.obj").string(), (dir / "b.obj").string(), "-n", "1500",
                                      "--progress", "none"};
  const auto with_output = [&](const fs::path& out) {
    auto a = args;
    a.push_back("-o");
    a.push_back(out.string());
    return a;
  };
  REQUIRE(exit_status(start(with_output(dir / "clean"), dir / "clean.log")) == 0);
  struct Case {
    int signal;
    int code;  // the exit status; -1: killed
    const char* said;
  };
  for (const Case c : {Case{SIGKILL, -1, ""}, Case{SIGINT, 130, "stopped by SIGINT"},
                       Case{SIGTERM, 143, "stopped by SIGTERM"}}) {
    const fs::path out = dir / ("out-" + std::to_string(c.signal));
    fs::create_directories(out);
    const pid_t pid = start(with_output(out), dir / "run.log");
    REQUIRE(wait_for_frames(out, 5));
    kill(pid, c.signal);
    bool signalled = false;
    const int code = exit_status(pid, &signalled);
    const std::string log = bytes_of(dir / "run.log");
    INFO("signal " << c.signal << ": " << log);
    CHECK(code == c.code);
    if (c.signal == SIGKILL) {
      CHECK(signalled);
    } else {
      CHECK(log.find(c.said) != std::string::npos);
      CHECK(log.find("--no-overwrite writes the rest") != std::string::npos);
      CHECK(files_with(out, ".part").empty());  // this run's temporaries are gone
      CHECK(files_with(out, ".lock").empty());
    }
    const std::size_t kept = files_with(out, ".obj").size() - files_with(out, ".part").size();
    CHECK(kept >= 5);
    CHECK(kept < 1500);
    // Every kept frame is whole: equal to the clean run's.
    for (const auto& e : fs::directory_iterator(out)) {
      const std::string name = e.path().filename().string();
      if (name.find(".part") == std::string::npos && name.find(".lock") == std::string::npos) {
        INFO(name);
        CHECK(bytes_of(e.path()) == bytes_of(dir / "clean" / name));
      }
    }
    auto resume = with_output(out);
    resume.push_back("--no-overwrite");
    REQUIRE(exit_status(start(resume, dir / "resume.log")) == 0);
    INFO(bytes_of(dir / "resume.log"));
    CHECK(bytes_of(dir / "resume.log").find("frames are already written") != std::string::npos);
    require_same_tree(dir / "clean", out);  // no temporaries or claims left, even after kill -9
  }
  fs::remove_all(dir);
}

TEST_CASE("cli outputs: values beyond the precision are refused and non-finite frames never written", "[cli][outputs]") {
  const fs::path dir = fresh_dir("finite");
  write_pair(dir);
  SECTION("a coordinate beyond float") {
    std::ofstream(dir / "big.off") << "OFF\n3 1 0\n0 0 0\n1e39 0 0\n0 1 0\n3 0 1 2\n";
    std::ofstream(dir / "small.off") << "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    const Run r = run("linear " + q(dir / "big.off") + " " + q(dir / "small.off") + " -n 3 -o " + q(dir / "o"));
    INFO(r.output);
    CHECK(r.code == 65);
    CHECK(r.output.find("big.off: vertex 2 has the coordinate 1e+39") != std::string::npos);
    CHECK(r.output.find("--precision double") != std::string::npos);
    CHECK(!fs::exists(dir / "o" / "frame.0001.off"));
    const Run d = run("linear " + q(dir / "big.off") + " " + q(dir / "small.off") + " -n 3 --precision double -o " +
                      q(dir / "o2") + " -q");
    INFO(d.output);
    CHECK(d.code == 0);
  }
  SECTION("weights that overflow") {
    std::ofstream(dir / "w.txt") << "0.5 0.5\n1e308 1e308\n";
    const Run r = run("linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " --weights " + q(dir / "w.txt") +
                      " --precision double -o " + q(dir / "o"));
    INFO(r.output);
    CHECK(r.code == 65);
    CHECK(r.output.find("frame 2's weights") != std::string::npos);
    CHECK((!fs::exists(dir / "o") || files_with(dir / "o", "frame").empty()));
  }
  SECTION("a polygon whose arithmetic overflows in double") {
    std::ofstream(dir / "p.txt") << "0 0\n1.79e308 0\n1.79e308 1\n0 1\n";
    std::ofstream(dir / "r.txt") << "0 0\n1 0\n1 1\n0 1\n";
    const Run r = run("intrinsic " + q(dir / "p.txt") + " " + q(dir / "r.txt") + " -n 3 --precision double -o " +
                      q(dir / "o"));
    INFO(r.output);
    CHECK(r.code != 0);
    CHECK((!fs::exists(dir / "o") || files_with(dir / "o", "frame").empty()));
  }
  fs::remove_all(dir);
}

TEST_CASE("cli outputs: edge arguments get the error a user expects", "[cli][outputs]") {
  const fs::path dir = fresh_dir("edges");
  write_pair(dir);
  const std::string pair = q(dir / "a.obj") + " " + q(dir / "b.obj");
  struct Case {
    std::string arguments;
    int code;
    std::string said;
  };
  const std::vector<Case> cases{
      {"linear " + pair + " -n 0x10 -o " + q(dir / "o"), 64, "'0x10' is not a whole number in decimal digits"},
      {"linear " + pair + " -n 1e3 -o " + q(dir / "o"), 64, "not a whole number"},
      {"linear " + pair + " -n 3 --frames '' -o " + q(dir / "o"), 64, "no frames selected"},
      {"linear " + pair + " -n 3 -o -", 64, "frames cannot go to standard output"},
      {"linear " + pair + " -n 3 --fps 0 -o " + q(dir / "o.pc2"), 64, "'0' must be a finite number greater than 0"},
      {"linear " + q(dir) + " " + q(dir / "b.obj") + " -n 3 -o " + q(dir / "o"), 66, "is a folder, expected a shape"},
      {"linear " + pair + " -n 3 -o " + q(dir / "o") + " --preview " + q(dir / "a.obj/p.png"), 73, "Not a directory"},
  };
  for (const Case& c : cases) {
    const Run r = run(c.arguments);
    INFO(c.arguments << "\n" << r.output);
    CHECK(r.code == c.code);
    CHECK(r.output.find(c.said) != std::string::npos);
    CHECK(r.output.size() < 400);  // one plain line, not a 300-digit range
  }
  CHECK(!fs::exists("-"));
  fs::remove_all(dir);
}

TEST_CASE("cli outputs: memory does not grow with the frame count", "[cli][outputs][memory]") {
  // 20 and 2 000 frames of a 40 962-vertex mesh to PC2 (0.49 MB a frame: 1 GB more output): blocks of at most
  // 16 MiB and a queue of 2 x 16 MiB bound the frames in memory, so the peaks differ by less than 64 MiB.
  const fs::path dir = fresh_dir("memory");
  const Shape a = icosphere(6);
  write_obj(dir / "a.obj", a);
  write_obj(dir / "b.obj", bumpy_copy(a, 0.7));
  const auto peak_mib = [&](int frames) {
    const fs::path out = dir / ("m" + std::to_string(frames) + ".pc2");
    const pid_t pid = start({"linear", (dir / "a.obj").string(), (dir / "b.obj").string(), "-n",
                             std::to_string(frames), "-q", "-o", out.string()},
                            dir / "memory.log");
    int status = 0;
    rusage usage{};
    REQUIRE(wait4(pid, &status, 0, &usage) == pid);
    INFO(bytes_of(dir / "memory.log"));
    REQUIRE(WIFEXITED(status));
    REQUIRE(WEXITSTATUS(status) == 0);
    CHECK(fs::file_size(out) == 32 + 12 * static_cast<std::uintmax_t>(a.n_vertices()) * frames);
    fs::remove(out);
    return static_cast<double>(usage.ru_maxrss) / 1024.0;
  };
  const double small = peak_mib(20), large = peak_mib(2000);
  INFO("peak RSS: 20 frames " << small << " MiB, 2000 frames " << large << " MiB");
  CHECK(large - small < 64.0);
  fs::remove_all(dir);
}

TEST_CASE("cli outputs: an interrupted PC2 or NPY or MDD run continues with --resume to a clean run's bytes",
          "[cli][outputs]") {
  const fs::path dir = fresh_dir("resume-single");
  write_pair(dir);
  for (const std::string& format : {std::string("pc2"), std::string("npy"), std::string("mdd")}) {
    INFO(format);
    const fs::path out = dir / ("anim." + format), clean = dir / ("clean." + format);
    const std::vector<std::string> args{"linear", (dir / "a.obj").string(), (dir / "b.obj").string(), "-n",
                                        "20000", "--progress", "none", "-o"};
    auto to = [&](const fs::path& p, bool resume) {
      auto a = args;
      a.push_back(p.string());
      if (resume) a.push_back("--resume");
      return a;
    };
    REQUIRE(exit_status(start(to(clean, false), dir / "clean.log")) == 0);
    const pid_t pid = start(to(out, false), dir / "run.log");
    // Wait for the .partial file to hold some frames, then interrupt.
    const fs::path partial = out.string() + ".partial";
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    std::error_code ec;
    const auto partial_bytes = [&] {
      const auto size = fs::file_size(partial, ec);
      return ec ? std::uintmax_t(0) : size;  // 0 until the file exists
    };
    while (std::chrono::steady_clock::now() < deadline && partial_bytes() < (4u << 20))
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    kill(pid, SIGINT);
    const int code = exit_status(pid);
    INFO(bytes_of(dir / "run.log"));
    if (code == 0) continue;  // the machine wrote all 20 000 frames before the signal: nothing to resume
    CHECK(code == 130);
    CHECK(bytes_of(dir / "run.log").find("--resume continues it") != std::string::npos);
    CHECK(fs::exists(partial));
    CHECK(!fs::exists(out));
    // Other inputs: the partial file is not this run's.
    const Run other = run("linear " + q(dir / "b.obj") + " " + q(dir / "a.obj") + " -n 20000 -o " + q(out) +
                          " --resume -q");
    INFO(other.output);
    CHECK(other.code == 65);
    CHECK(other.output.find("other inputs or options") != std::string::npos);
    REQUIRE(exit_status(start(to(out, true), dir / "resume.log")) == 0);
    INFO(bytes_of(dir / "resume.log"));
    CHECK(bytes_of(dir / "resume.log").find("frames are in") != std::string::npos);
    CHECK(bytes_of(out) == bytes_of(clean));
    CHECK(!fs::exists(partial));
    CHECK(!fs::exists(partial.string() + ".key"));
  }
  const Run glb = run("linear " + q(dir / "a.obj") + " " + q(dir / "b.obj") + " -n 3 -o " + q(dir / "x.glb") +
                      " --resume");
  CHECK(glb.code == 64);
  CHECK(glb.output.find("cannot be continued") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("cli outputs: a full disk keeps whole frames, no temporaries, and a resumable PC2", "[cli][outputs]") {
  const fs::path dir = fresh_dir("full");
  write_pair(dir);
  const fs::path disk = dir / "disk";
  fs::create_directories(disk);
  // A 1 MiB file system of our own (root, as CI runs, may mount one).
  if (std::system(("mount -t tmpfs -o size=1m tmpfs " + q(disk) + " 2> /dev/null").c_str()) != 0) {
    morphcl_test::skip("cannot mount a tmpfs here (needs root): the full-disk behaviour is not checked");
    fs::remove_all(dir);
    return;
  }
  struct Unmount {
    fs::path at, dir;
    ~Unmount() {
      if (std::system(("umount " + q(at) + " 2> /dev/null").c_str()) == 0) fs::remove_all(dir);
    }
  } unmount{disk, dir};
  const std::string pair = q(dir / "a.obj") + " " + q(dir / "b.obj");
  REQUIRE(run("linear " + pair + " -n 100 -q -o " + q(dir / "clean") + " > /dev/null").code == 0);
  REQUIRE(run("linear " + pair + " -n 300 -q -o " + q(dir / "clean.pc2") + " > /dev/null").code == 0);

  const Run seq = run("linear " + pair + " -n 100 -q -o " + q(disk / "seq") + " > /dev/null");
  INFO(seq.output);
  CHECK(seq.code == 74);
  CHECK(seq.output.find("No space left on device") != std::string::npos);
  CHECK(files_with(disk, ".part").empty());
  CHECK(files_with(disk, ".lock").empty());
  std::size_t whole = 0;
  for (const auto& e : fs::directory_iterator(disk / "seq")) {
    INFO(e.path());
    CHECK(bytes_of(e.path()) == bytes_of(dir / "clean" / e.path().filename()));
    ++whole;
  }
  CHECK(whole > 0);
  CHECK(whole < 100);
  fs::remove_all(disk / "seq");

  const Run pc2 = run("linear " + pair + " -n 300 -q -o " + q(disk / "anim.pc2"));
  INFO(pc2.output);
  CHECK(pc2.code == 74);
  CHECK(!fs::exists(disk / "anim.pc2"));
  CHECK(fs::exists(disk / "anim.pc2.partial"));
  // More room, then the same command with --resume finishes the file as one run would have.
  REQUIRE(std::system(("mount -o remount,size=4m " + q(disk)).c_str()) == 0);
  const Run resumed = run("linear " + pair + " -n 300 -q -o " + q(disk / "anim.pc2") + " --resume");
  INFO(resumed.output);
  CHECK(resumed.code == 0);
  CHECK(bytes_of(disk / "anim.pc2") == bytes_of(dir / "clean.pc2"));
  CHECK(files_with(disk, ".partial").empty());
}
