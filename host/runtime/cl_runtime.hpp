#pragma once
// Private to the library: the OpenCL C++ wrapper and the helpers that turn its failures into morphcl::Error.
// The bindings target OpenCL 1.2: Debian's opencl.hpp does not compile with target 3.0 and minimum 1.2.
#define CL_HPP_TARGET_OPENCL_VERSION 120
#define CL_HPP_MINIMUM_OPENCL_VERSION 120
#define CL_HPP_ENABLE_EXCEPTIONS
#include <CL/opencl.hpp>
#include <algorithm>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <type_traits>
#include <vector>

#include "morphcl/runtime/device.hpp"
#include "morphcl/error.hpp"
#include "morphcl/parallel_rows.hpp"

namespace morphcl {

/// "CL_OUT_OF_RESOURCES" for -5, and so on; "CL error (unnamed code)" for codes no header names (messages give
/// the number beside the name).
const char* cl_error_name(cl_int code);

/// Error(software or unavailable) that carries the failed call and the error's name.
[[noreturn]] void throw_cl_error(const cl::Error& e, const std::string& context);

/// A device buffer from a BufferPool: back to the pool, not released, when its last handle goes.
struct PooledBuffer {
  cl::Buffer buffer;
  std::size_t bytes = 0;  // the buffer's size, which may exceed what its user asked for
};

/// The buffers that a device's solves and methods no longer use, kept for their next requests: a fresh buffer
/// costs its first touch (on a CPU device the pages are faulted in at a few microseconds each, about 0.2 s for the
/// 190 000 pages of a 64-frame differential run at 163 842 vertices), and every run makes its blocks anew. Best
/// fit: a request takes the smallest free buffer that holds it. Free buffers beyond `limit` bytes go, the longest
/// unused first.
class BufferPool {
 public:
  static std::shared_ptr<BufferPool> make(cl::Context context, std::size_t limit) {
    std::shared_ptr<BufferPool> pool(new BufferPool(std::move(context), limit));
    pool->self_ = pool;
    return pool;
  }
  /// A buffer of at least `bytes` (at least one), its values unspecified: a free one, else a new one (cl::Error
  /// when the runtime has none).
  std::shared_ptr<PooledBuffer> take(std::size_t bytes);
  std::size_t free_bytes() const;
  /// Releases every free buffer.
  void release();

 private:
  struct Free {
    cl::Buffer buffer;
    std::uint64_t returned = 0;  // when it came back, in give_backs
  };
  BufferPool(cl::Context context, std::size_t limit) : context_(std::move(context)), limit_(limit) {}
  void give_back(std::size_t bytes, cl::Buffer&& buffer);

  cl::Context context_;
  std::size_t limit_ = 0;
  mutable std::mutex mutex_;
  std::multimap<std::size_t, Free> free_;
  std::size_t free_bytes_ = 0;
  std::uint64_t returns_ = 0;
  std::weak_ptr<BufferPool> self_;
};

struct Device::Impl {
  DeviceInfo info;
  cl::Device device;
  cl::Context context;
  cl::CommandQueue queue;
  std::map<std::string, cl::Program> programs;
  /// Free buffers for every solve and method on this device, up to a quarter of its memory.
  std::shared_ptr<BufferPool> buffers;
  /// A buffer of at least `bytes` from `buffers`; a failure throws Error naming the size and the device.
  std::shared_ptr<PooledBuffer> take_buffer(std::size_t bytes);

  /// The program of kernels/<file> built for `precision` (cached); build failures throw with the whole log.
  /// vector_bytes: the realv width to build with (0: info.vector_bytes, the device's own).
  cl::Program& program(const std::string& file, Precision precision, const std::string& extra_options = "",
                       int vector_bytes = 0);
};

/// Builds `sources` (named `name` in messages) for impl's device with `options`; a failed build throws
/// Error(software) with the device's name, the options and the whole build log.
cl::Program build_program(const Device::Impl& impl, const std::string& name, const cl::Program::Sources& sources,
                          const std::string& options);

/// Runs `body`, turning a cl::Error it throws into a morphcl::Error that names `context`.
template <class F>
auto with_cl_errors(const std::string& context, F&& body) -> decltype(body()) {
  try {
    return body();
  } catch (const cl::Error& e) {
    throw_cl_error(e, context);
  }
}

/// to[k] = from[k] for k < count, converted, on the host's threads (a block of 10^7 values takes tens of
/// milliseconds on one).
template <typename From, typename To>
void convert_values(const From* from, To* to, std::size_t count) {
  parallel_rows(static_cast<Eigen::Index>(count), 1, host_threads(), [&](Eigen::Index begin, Eigen::Index end, int) {
    std::copy(from + begin, from + end, to + begin);
  });
}

/// Blocking write of `count` values (float or double) to the start of `buffer`, whose elements are of `precision`:
/// written as they are when the types agree, converted on the host otherwise, straight into the mapped buffer (no
/// temporary: on a CPU device the map is the buffer itself). Every upload of reals goes through here, so the device
/// precision is decided in one place.
template <typename Real>
void write_reals(cl::CommandQueue& queue, const cl::Buffer& buffer, Precision precision, const Real* values,
                 std::size_t count) {
  static_assert(std::is_same_v<Real, float> || std::is_same_v<Real, double>, "float or double values");
  if (count == 0) return;
  if ((precision == Precision::f32) == std::is_same_v<Real, float>) {
    queue.enqueueWriteBuffer(buffer, CL_TRUE, 0, count * sizeof(Real), values);
    return;
  }
  const auto convert = [&](auto* to) {
    convert_values(values, to, count);
    queue.enqueueUnmapMemObject(buffer, to);
    queue.finish();
  };
  if (precision == Precision::f32)
    convert(static_cast<float*>(
        queue.enqueueMapBuffer(buffer, CL_TRUE, CL_MAP_WRITE_INVALIDATE_REGION, 0, count * sizeof(float))));
  else
    convert(static_cast<double*>(
        queue.enqueueMapBuffer(buffer, CL_TRUE, CL_MAP_WRITE_INVALIDATE_REGION, 0, count * sizeof(double))));
}

/// Blocking read of `count` values of `precision` from the start of `buffer`, widened to double (from the mapped
/// buffer, as write_reals).
inline void read_reals(cl::CommandQueue& queue, const cl::Buffer& buffer, Precision precision, double* values,
                       std::size_t count) {
  if (count == 0) return;
  if (precision == Precision::f64) {
    queue.enqueueReadBuffer(buffer, CL_TRUE, 0, count * sizeof(double), values);
  } else {
    auto* from =
        static_cast<const float*>(queue.enqueueMapBuffer(buffer, CL_TRUE, CL_MAP_READ, 0, count * sizeof(float)));
    convert_values(from, values, count);
    queue.enqueueUnmapMemObject(buffer, const_cast<float*>(from));
    queue.finish();
  }
}

/// The work-group size to launch `kernel` with: `wanted` (a power of two), halved while the kernel cannot run
/// groups that large on impl's device. Every launch names its work-group size: left to choose, PoCL picks one from
/// the global size and compiles a work-group function for each size it picks (tens of milliseconds each, the first
/// time a mesh or frame count is seen; 0.5-0.8 s on the first run of a new mesh), and a GPU may pick badly.
/// Global sizes are then rounded up to a multiple of it, and the kernels skip the work-items past their ends.
std::size_t group_size(const Device::Impl& impl, const cl::Kernel& kernel, std::size_t wanted);

/// n rounded up to a multiple of group.
inline std::size_t round_up(std::size_t n, std::size_t group) { return (n + group - 1) / group * group; }

/// Seconds between an event's start and end, from the queue's profiling.
double event_seconds(const cl::Event& event);

}  // namespace morphcl
