// Every embedded kernel program builds on the device with warnings as errors, and a broken one says why; and
// builds for every x86 target PoCL may pick (SSE2, AVX2, AVX-512) with the vector width the host would choose
// there, whatever CPU runs the tests.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sys/wait.h>
#include <unistd.h>

#include "runtime/cl_runtime.hpp"
#include "test_tempdir.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

TEST_CASE("kernels: every program builds with -Werror in float", "[kernel][build]") {
  REQUIRE(kernel_sources().size() >= 2);
  CHECK_NOTHROW(build_all_programs(test_device(), Precision::f32, "-Werror"));
}

TEST_CASE("kernels: every program builds with -Werror in double", "[kernel][build]") {
  if (!test_device().info().fp64) {
    skip("device " + test_device().info().name + " has no fp64: the double programs are not built");
    return;
  }
  CHECK_NOTHROW(build_all_programs(test_device(), Precision::f64, "-Werror"));
}

TEST_CASE("kernels: embedded sources keep their file names and line numbers", "[kernel][build]") {
  for (const auto& source : kernel_sources()) {
    INFO(source.first);
    CHECK(source.second.rfind("#line 1 \"kernels/" + source.first + "\"\n", 0) == 0);
  }
}

TEST_CASE("kernels: a failed build carries the device name and the whole build log", "[kernel][build]") {
  const auto& impl = test_device().impl();
  const std::string broken = "#line 1 \"kernels/broken.cl\"\n__kernel void broken(__global float* x) {\n  x[0] = y;\n}\n";
  require_error([&] { build_program(impl, "kernels/broken.cl", cl::Program::Sources{broken}, "-cl-std=CL1.2"); },
                Exit::software, {"kernels/broken.cl", test_device().info().name, "build log", "CL_BUILD_PROGRAM_FAILURE",
                                 "broken.cl:2"});
}

TEST_CASE("kernels: -Werror turns a warning into a failed build", "[kernel][build]") {
  const auto& impl = test_device().impl();
  const std::string warns = "__kernel void warns(__global float* x) {\n  int unused_value = 3;\n  x[0] = 1.0f;\n}\n";
  CHECK_NOTHROW(build_program(impl, "warns.cl", cl::Program::Sources{warns}, "-cl-std=CL1.2"));
  CHECK_THROWS_AS(build_program(impl, "warns.cl", cl::Program::Sources{warns}, "-cl-std=CL1.2 -Wall -Werror"),
                  morphcl::Error);
}

TEST_CASE("kernels: the vector width follows the CPU's registers", "[kernel][build]") {
  CHECK(cpu_vector_bytes(0) == 16);
  CHECK(cpu_vector_bytes(1) == 16);
  CHECK(cpu_vector_bytes(4) == 16);   // SSE
  CHECK(cpu_vector_bytes(8) == 32);   // AVX2
  CHECK(cpu_vector_bytes(16) == 64);  // AVX-512
  CHECK(cpu_vector_bytes(32) == 64);
  const DeviceInfo& info = test_device().info();
  INFO(info.name);
  CHECK((info.vector_bytes == 16 || info.vector_bytes == 32 || info.vector_bytes == 64));
}

#ifdef MORPHCL_OPENCL_CLANG
namespace {

struct X86Target {
  const char* name;
  const char* cpu;              ///< clang's -march
  unsigned native_float_width;  ///< what PoCL reports there as CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT
};

// PoCL compiles for the host CPU: these are the register widths it can meet on x86-64.
const X86Target kTargets[] = {
    {"SSE2 (x86-64 baseline)", "x86-64", 4},
    {"AVX2 (haswell)", "haswell", 8},
    {"AVX2 (znver3)", "znver3", 8},
    {"AVX-512 (skylake-avx512)", "skylake-avx512", 16},
};

struct Compiled {
  int status = -1;
  std::string output;
};

// Compiles common.clh + `file` (as the host does) with clang's OpenCL front end for `cpu`, to LLVM IR: the
// x86 calling-convention warnings come from code generation, not from parsing.
Compiled compile_offline(const std::string& dir, const std::string& file, const std::string& cpu, bool f64,
                         int vector_bytes) {
  const auto& sources = kernel_sources();
  std::string text;
  for (const std::string& name : {std::string("common.clh"), file})
    for (const auto& s : sources)
      if (s.first == name) text += s.second + "\n";
  const std::string source = dir + "/program.cl", log = dir + "/log.txt";
  std::ofstream(source) << text;
  const std::string command = std::string(MORPHCL_OPENCL_CLANG) +
                              " -x cl -cl-std=CL1.2 -Xclang -finclude-default-header -target x86_64-pc-linux-gnu"
                              " -march=" + cpu + (f64 ? " -DMORPHCL_DOUBLE" : "") +
                              " -DMORPHCL_VECTOR_BYTES=" + std::to_string(vector_bytes) +
                              " -Wall -Werror -c -emit-llvm -o /dev/null " + source + " > " + log + " 2>&1";
  Compiled result;
  const int raw = std::system(command.c_str());
  result.status = raw == -1 ? -1 : WEXITSTATUS(raw);
  std::ifstream in(log);
  result.output.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return result;
}

std::vector<std::string> program_files() {
  std::vector<std::string> files;
  for (const auto& s : kernel_sources())
    if (s.first.size() > 3 && s.first.compare(s.first.size() - 3, 3, ".cl") == 0) files.push_back(s.first);
  return files;
}

}  // namespace

TEST_CASE("kernels: every program builds with -Werror for SSE2, AVX2 and AVX-512 in float and double",
          "[kernel][build][x86]") {
  morphcl_test::TempDir dir;
  for (const X86Target& target : kTargets) {
    const int bytes = cpu_vector_bytes(target.native_float_width);
    for (const bool f64 : {false, true}) {
      for (const std::string& file : program_files()) {
        INFO(target.name << ", " << (f64 ? "double" : "float") << ", " << bytes << "-byte vectors, " << file);
        const Compiled c = compile_offline(dir.file(""), file, target.cpu, f64, bytes);
        INFO(c.output);
        CHECK(c.status == 0);
        CHECK(c.output.find("warning") == std::string::npos);
      }
    }
  }
}

TEST_CASE("kernels: the offline x86 build fails on a vector wider than the target's registers", "[kernel][build][x86]") {
  // A 64-byte realv on an AVX2 target is what the device build used to meet there: the check must catch it.
  morphcl_test::TempDir dir;
  const Compiled c = compile_offline(dir.file(""), "blend.cl", "haswell", false, 64);
  INFO(c.output);
  CHECK(c.status != 0);
  CHECK(c.output.find("changes the ABI") != std::string::npos);
}
#endif
