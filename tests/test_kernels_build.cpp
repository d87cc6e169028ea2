// Every embedded kernel program builds on the device with warnings as errors, and a broken one says why.
#include "cl_runtime.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

TEST_CASE("kernels: every program builds with -Werror in float", "[kernel][build]") {
  REQUIRE(kernel_sources().size() >= 2);
  CHECK_NOTHROW(build_all_programs(test_device(), Precision::f32, "-Werror"));
}

TEST_CASE("kernels: every program builds with -Werror in double", "[kernel][build]") {
  if (!test_device().info().fp64) {
    WARN("device has no fp64: skipped");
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
