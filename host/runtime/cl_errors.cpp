// Names of OpenCL error codes, and the conversion of cl::Error into morphcl::Error.
#include "runtime/cl_runtime.hpp"

namespace morphcl {

const char* cl_error_name(cl_int code) {
#define MORPHCL_CL_NAME(name) \
  case name:                  \
    return #name;
  switch (code) {
    MORPHCL_CL_NAME(CL_SUCCESS)
    MORPHCL_CL_NAME(CL_DEVICE_NOT_FOUND)
    MORPHCL_CL_NAME(CL_DEVICE_NOT_AVAILABLE)
    MORPHCL_CL_NAME(CL_COMPILER_NOT_AVAILABLE)
    MORPHCL_CL_NAME(CL_MEM_OBJECT_ALLOCATION_FAILURE)
    MORPHCL_CL_NAME(CL_OUT_OF_RESOURCES)
    MORPHCL_CL_NAME(CL_OUT_OF_HOST_MEMORY)
    MORPHCL_CL_NAME(CL_PROFILING_INFO_NOT_AVAILABLE)
    MORPHCL_CL_NAME(CL_MEM_COPY_OVERLAP)
    MORPHCL_CL_NAME(CL_IMAGE_FORMAT_MISMATCH)
    MORPHCL_CL_NAME(CL_IMAGE_FORMAT_NOT_SUPPORTED)
    MORPHCL_CL_NAME(CL_BUILD_PROGRAM_FAILURE)
    MORPHCL_CL_NAME(CL_MAP_FAILURE)
    MORPHCL_CL_NAME(CL_MISALIGNED_SUB_BUFFER_OFFSET)
    MORPHCL_CL_NAME(CL_EXEC_STATUS_ERROR_FOR_EVENTS_IN_WAIT_LIST)
    MORPHCL_CL_NAME(CL_COMPILE_PROGRAM_FAILURE)
    MORPHCL_CL_NAME(CL_LINKER_NOT_AVAILABLE)
    MORPHCL_CL_NAME(CL_LINK_PROGRAM_FAILURE)
    MORPHCL_CL_NAME(CL_DEVICE_PARTITION_FAILED)
    MORPHCL_CL_NAME(CL_KERNEL_ARG_INFO_NOT_AVAILABLE)
    MORPHCL_CL_NAME(CL_INVALID_VALUE)
    MORPHCL_CL_NAME(CL_INVALID_DEVICE_TYPE)
    MORPHCL_CL_NAME(CL_INVALID_PLATFORM)
    MORPHCL_CL_NAME(CL_INVALID_DEVICE)
    MORPHCL_CL_NAME(CL_INVALID_CONTEXT)
    MORPHCL_CL_NAME(CL_INVALID_QUEUE_PROPERTIES)
    MORPHCL_CL_NAME(CL_INVALID_COMMAND_QUEUE)
    MORPHCL_CL_NAME(CL_INVALID_HOST_PTR)
    MORPHCL_CL_NAME(CL_INVALID_MEM_OBJECT)
    MORPHCL_CL_NAME(CL_INVALID_IMAGE_FORMAT_DESCRIPTOR)
    MORPHCL_CL_NAME(CL_INVALID_IMAGE_SIZE)
    MORPHCL_CL_NAME(CL_INVALID_SAMPLER)
    MORPHCL_CL_NAME(CL_INVALID_BINARY)
    MORPHCL_CL_NAME(CL_INVALID_BUILD_OPTIONS)
    MORPHCL_CL_NAME(CL_INVALID_PROGRAM)
    MORPHCL_CL_NAME(CL_INVALID_PROGRAM_EXECUTABLE)
    MORPHCL_CL_NAME(CL_INVALID_KERNEL_NAME)
    MORPHCL_CL_NAME(CL_INVALID_KERNEL_DEFINITION)
    MORPHCL_CL_NAME(CL_INVALID_KERNEL)
    MORPHCL_CL_NAME(CL_INVALID_ARG_INDEX)
    MORPHCL_CL_NAME(CL_INVALID_ARG_VALUE)
    MORPHCL_CL_NAME(CL_INVALID_ARG_SIZE)
    MORPHCL_CL_NAME(CL_INVALID_KERNEL_ARGS)
    MORPHCL_CL_NAME(CL_INVALID_WORK_DIMENSION)
    MORPHCL_CL_NAME(CL_INVALID_WORK_GROUP_SIZE)
    MORPHCL_CL_NAME(CL_INVALID_WORK_ITEM_SIZE)
    MORPHCL_CL_NAME(CL_INVALID_GLOBAL_OFFSET)
    MORPHCL_CL_NAME(CL_INVALID_EVENT_WAIT_LIST)
    MORPHCL_CL_NAME(CL_INVALID_EVENT)
    MORPHCL_CL_NAME(CL_INVALID_OPERATION)
    MORPHCL_CL_NAME(CL_INVALID_GL_OBJECT)
    MORPHCL_CL_NAME(CL_INVALID_BUFFER_SIZE)
    MORPHCL_CL_NAME(CL_INVALID_MIP_LEVEL)
    MORPHCL_CL_NAME(CL_INVALID_GLOBAL_WORK_SIZE)
    MORPHCL_CL_NAME(CL_INVALID_PROPERTY)
    MORPHCL_CL_NAME(CL_INVALID_IMAGE_DESCRIPTOR)
    MORPHCL_CL_NAME(CL_INVALID_COMPILER_OPTIONS)
    MORPHCL_CL_NAME(CL_INVALID_LINKER_OPTIONS)
    MORPHCL_CL_NAME(CL_INVALID_DEVICE_PARTITION_COUNT)
    // OpenCL 2.0+ codes, spelled out: the headers hide them when targeting 1.2.
    case -69:
      return "CL_INVALID_PIPE_SIZE";
    case -70:
      return "CL_INVALID_DEVICE_QUEUE";
    case -71:
      return "CL_INVALID_SPEC_ID";
    case -72:
      return "CL_MAX_SIZE_RESTRICTION_EXCEEDED";
    case -1001:
      return "CL_PLATFORM_NOT_FOUND_KHR";
    default:
      return "CL error (unnamed code)";
  }
#undef MORPHCL_CL_NAME
}

void throw_cl_error(const cl::Error& e, const std::string& context) {
  const cl_int code = e.err();
  std::string message = context + ": " + e.what() + " failed: " + cl_error_name(code) + " (" + std::to_string(code) + ")";
  // Running out of device memory or resources is a property of the device, not a bug of ours.
  const bool device_limit = code == CL_OUT_OF_RESOURCES || code == CL_MEM_OBJECT_ALLOCATION_FAILURE ||
                            code == CL_OUT_OF_HOST_MEMORY || code == CL_DEVICE_NOT_AVAILABLE ||
                            code == CL_INVALID_BUFFER_SIZE || code == -1001;
  throw Error(device_limit ? Exit::unavailable : Exit::software, message);
}

double event_seconds(const cl::Event& event) {
  const auto start = event.getProfilingInfo<CL_PROFILING_COMMAND_START>();
  const auto end = event.getProfilingInfo<CL_PROFILING_COMMAND_END>();
  return static_cast<double>(end - start) * 1e-9;
}

std::size_t group_size(const Device::Impl& impl, const cl::Kernel& kernel, std::size_t wanted) {
  const auto limit = kernel.getWorkGroupInfo<CL_KERNEL_WORK_GROUP_SIZE>(impl.device);
  std::size_t group = std::max<std::size_t>(1, wanted);
  while (group > 1 && group > limit) group /= 2;
  return group;
}

}  // namespace morphcl
