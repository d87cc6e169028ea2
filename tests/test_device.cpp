// Device listing and choice, and OpenCL errors by name.
#include <cstdlib>
#include <set>
#include <string>

#include "runtime/cl_runtime.hpp"
#include "morphcl/runtime/backend.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

TEST_CASE("device: listing finds at least one device with its properties", "[device]") {
  const auto devices = list_devices();
  REQUIRE(!devices.empty());
  for (const auto& d : devices) {
    INFO(d.index() << " " << d.name);
    CHECK(!d.name.empty());
    CHECK(d.compute_units > 0);
    CHECK(d.global_mem_bytes > 0);
    CHECK((d.type == "cpu" || d.type == "gpu" || d.type == "accelerator" || d.type == "other"));
  }
}

TEST_CASE("device: chosen by index, type and name substring", "[device]") {
  const auto devices = list_devices();
  const auto& first = devices.front();
  CHECK(Device::open(first.index()).info().name == first.name);
  CHECK(Device::open(first.type).info().type == first.type);
  // A name substring, in another case.
  std::string part = first.name.substr(0, std::min<std::size_t>(first.name.size(), 6));
  for (auto& c : part) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  CHECK(Device::open(part).info().name.find(first.name.substr(0, part.size())) == 0);
  // The default prefers a GPU.
  const bool has_gpu = std::any_of(devices.begin(), devices.end(), [](const DeviceInfo& d) { return d.type == "gpu"; });
  CHECK(Device::open("").info().type == (has_gpu ? "gpu" : "cpu"));
}

TEST_CASE("device: a spec that matches nothing lists the devices there are", "[device]") {
  const auto first = list_devices().front();
  require_error([] { Device::open("no-such-device-anywhere"); }, Exit::unavailable, {"no-such-device-anywhere", first.name});
  require_error([] { Device::open("99:0"); }, Exit::unavailable, {"99:0"});
}

TEST_CASE("device: MORPHCL_DEVICE applies unless --device is given", "[device]") {
  const ScopedEnv device("MORPHCL_DEVICE", "reference");
  CHECK(device_spec("") == "reference");
  CHECK(device_spec("0:0") == "0:0");
  CHECK(Backend::open(device_spec(""), Precision::f32).is_reference());
}

TEST_CASE("device: OpenCL errors carry the call and the error's name", "[device]") {
  CHECK(std::string(cl_error_name(CL_OUT_OF_RESOURCES)) == "CL_OUT_OF_RESOURCES");
  CHECK(std::string(cl_error_name(-1001)) == "CL_PLATFORM_NOT_FOUND_KHR");
  CHECK(std::string(cl_error_name(CL_INVALID_KERNEL_NAME)) == "CL_INVALID_KERNEL_NAME");
  // Every code OpenCL 1.2 and 2.x define, 0 down to -72, and the platform-less ICD's -1001, has a name of its own;
  // a code no header names gets the fallback, never another code's name.
  std::set<std::string> names;
  const std::string fallback = cl_error_name(-73);
  for (cl_int code = 0; code >= -72; --code) {
    const std::string name = cl_error_name(code);
    INFO("code " << code << ": " << name);
    if (code <= -20 && code >= -29) {  // -20 .. -29 are not assigned by any version
      CHECK(name == fallback);
      continue;
    }
    CHECK(name.rfind("CL_", 0) == 0);
    CHECK(names.insert(name).second);
  }
  CHECK(names.insert(cl_error_name(-1001)).second);
  for (const cl_int unnamed : {1, -73, -1000, -1002, -9999}) CHECK(std::string(cl_error_name(unnamed)) == fallback);
  CHECK(fallback.rfind("CL_", 0) != 0);

  // What the device lacks (memory, resources, a platform) is Exit::unavailable; anything else is our bug.
  for (const cl_int code : {CL_OUT_OF_RESOURCES, CL_MEM_OBJECT_ALLOCATION_FAILURE, CL_OUT_OF_HOST_MEMORY,
                            CL_DEVICE_NOT_AVAILABLE, CL_INVALID_BUFFER_SIZE, -1001})
    require_error([&] { throw_cl_error(cl::Error(code, "clSomething"), "doing a thing"); }, Exit::unavailable,
                  {"doing a thing: clSomething failed: ", cl_error_name(code), "(" + std::to_string(code) + ")"});
  for (const cl_int code : {CL_INVALID_VALUE, CL_INVALID_KERNEL_ARGS, CL_BUILD_PROGRAM_FAILURE, -73})
    require_error([&] { throw_cl_error(cl::Error(code, "clSomething"), "doing a thing"); }, Exit::software,
                  {"doing a thing: clSomething failed: ", cl_error_name(code), "(" + std::to_string(code) + ")"});

  // A real failing call: a kernel name the program does not have.
  cl::Program& program = test_device().impl().program("blend.cl", Precision::f32);
  require_error([&] { with_cl_errors("making a kernel", [&] { return cl::Kernel(program, "no_such_kernel"); }); },
                Exit::software, {"making a kernel", "clCreateKernel", "CL_INVALID_KERNEL_NAME"});
}

TEST_CASE("device: double precision is refused on devices without fp64", "[device]") {
  const Device& device = test_device();
  if (device.info().fp64) {
    CHECK_NOTHROW(device.require(Precision::f64));
  } else {
    require_error([&] { device.require(Precision::f64); }, Exit::unavailable, {"fp64"});
  }
  CHECK_NOTHROW(device.require(Precision::f32));
}

TEST_CASE("device: launches name a work-group size the kernel can run, a power of two that divides the rounded "
          "global size", "[device]") {
  const Device& device = test_device();
  const cl::Program& program = device.impl().program("pcg.cl", Precision::f32);
  for (const char* name : {"cg_copy_columns", "cg_rows_csr"}) {
    INFO("kernel " << name);
    const cl::Kernel kernel(program, name);
    const auto limit = kernel.getWorkGroupInfo<CL_KERNEL_WORK_GROUP_SIZE>(device.impl().device);
    for (const std::size_t wanted : {std::size_t(1), std::size_t(64), std::size_t(256), std::size_t(1) << 20}) {
      INFO("wanted " << wanted);
      const std::size_t group = group_size(device.impl(), kernel, wanted);
      CHECK(group >= 1);
      CHECK(group <= std::max<std::size_t>(1, limit));
      CHECK(group <= wanted);
      CHECK((group & (group - 1)) == 0);
      if (wanted <= limit) CHECK(group == wanted);
      for (const std::size_t n : {std::size_t(1), std::size_t(7), std::size_t(93), std::size_t(100003)}) {
        CHECK(round_up(n, group) % group == 0);
        CHECK(round_up(n, group) >= n);
        CHECK(round_up(n, group) < n + group);
      }
    }
  }
}
