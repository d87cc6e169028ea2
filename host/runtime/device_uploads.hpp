#pragma once
// Buffers of a method's inputs in the device precision, for the methods whose kernels assemble what the batched
// PCG solves (kernels/arap.cl, kernels/differential.cl); errors name the method and the device.
#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "runtime/cl_runtime.hpp"

namespace morphcl {

class DeviceUploads {
 public:
  /// what: the method, as errors name it ("ARAP", "differential").
  DeviceUploads(const Device& device, Precision precision, std::string what)
      : device_(device), precision_(precision), what_(std::move(what)) {}
  Precision precision() const { return precision_; }
  std::size_t real_size() const { return precision_ == Precision::f64 ? sizeof(double) : sizeof(float); }

  /// values converted to the device precision, in a new buffer.
  cl::Buffer reals(const std::vector<double>& values, cl_mem_flags flags = CL_MEM_READ_ONLY) const {
    return with_cl_errors("uploading the " + what_ + " inputs to " + device_.info().name, [&] {
      cl::Buffer buffer(device_.impl().context, flags, std::max<std::size_t>(1, values.size()) * real_size());
      write_reals(device_.impl().queue, buffer, precision_, values.data(), values.size());
      return buffer;
    });
  }
  cl::Buffer ints(const std::vector<int>& values) const {
    return with_cl_errors("uploading the " + what_ + " inputs to " + device_.info().name, [&] {
      cl::Buffer buffer(device_.impl().context, CL_MEM_READ_ONLY,
                        std::max<std::size_t>(1, values.size()) * sizeof(int));
      if (!values.empty())
        device_.impl().queue.enqueueWriteBuffer(buffer, CL_TRUE, 0, values.size() * sizeof(int), values.data());
      return buffer;
    });
  }
  /// A buffer of n reals from the device's pool (back to it with its last handle), its values unspecified.
  std::shared_ptr<PooledBuffer> scratch(std::size_t n) const {
    return device_.impl().take_buffer(std::max<std::size_t>(1, n) * real_size());
  }
  /// The first `count` values of `buffer`, widened to double, into `to`.
  void read_into(const cl::Buffer& buffer, double* to, std::size_t count) const {
    with_cl_errors("reading the " + what_ + " blocks from " + device_.info().name,
                   [&] { read_reals(device_.impl().queue, buffer, precision_, to, count); });
  }

 private:
  Device device_;
  Precision precision_;
  std::string what_;
};

}  // namespace morphcl
