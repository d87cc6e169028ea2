#pragma once
// OpenCL devices: listing, choosing, and the programs built on them. The OpenCL headers stay out of this
// file (they are heavy); code that launches kernels includes the private host/cl_runtime.hpp.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "morphcl/frames.hpp"

namespace morphcl {

struct DeviceInfo {
  int platform = 0;  ///< index P of "P:D"
  int device = 0;    ///< index D of "P:D"
  std::string platform_name;
  std::string name;
  std::string type;  ///< "gpu", "cpu", "accelerator" or "other"
  unsigned compute_units = 0;
  std::uint64_t global_mem_bytes = 0;
  std::uint64_t max_alloc_bytes = 0;
  bool fp64 = false;
  /// Bytes of the vector (realv) the kernels are built with: the widest the device's registers hold (its native
  /// float vector width on CPU devices, 16 to 64 bytes; 64 elsewhere), or $MORPHCL_VECTOR_BYTES (16, 32 or 64)
  /// for a device whose compiler targets another CPU than the one it reports (e.g. PoCL's POCL_LLVM_CPU_NAME).
  int vector_bytes = 64;
  std::string index() const { return std::to_string(platform) + ":" + std::to_string(device); }
};

/// Every device of every platform. Throws Error(unavailable) with how to install a driver when there is no
/// OpenCL platform at all.
std::vector<DeviceInfo> list_devices();

/// The realv width (bytes) for a CPU device whose native float vector holds `native_float_width` floats: the
/// power of two from 16 to 64 bytes that holds them (SSE 4 floats: 16, AVX2 8: 32, AVX-512 16: 64).
int cpu_vector_bytes(unsigned native_float_width);

/// The device spec in force: `requested` if not empty, else $MORPHCL_DEVICE, else "" (the default choice).
std::string device_spec(const std::string& requested);
/// True for the spec "reference": the Eigen path, no OpenCL.
bool is_reference(const std::string& spec);

/// One context and one profiling queue on one device, with its programs built once and kept.
class Device {
 public:
  /// spec: "P:D", a case-insensitive substring of the device name, "cpu", "gpu", or "" (the first GPU, else the
  /// first CPU device). Throws Error(unavailable) naming the devices there are when nothing matches.
  static Device open(const std::string& spec);

  /// False for a default-constructed Device (no OpenCL at all).
  bool valid() const { return impl_ != nullptr; }
  const DeviceInfo& info() const;
  bool is_cpu() const { return info().type == "cpu"; }
  /// Throws Error(unavailable) when `precision` is f64 and the device lacks fp64.
  void require(Precision precision) const;
  /// The device memory kept for the next solves and methods on this device (and every copy of it): the buffers a
  /// run no longer uses stay, up to a quarter of the device's memory, so that the next run finds its pages touched.
  std::size_t kept_bytes() const;
  /// Releases the kept buffers (a program done with its runs can give the memory back; the next run allocates anew).
  void release_kept_buffers() const;

  struct Impl;
  Impl& impl() const { return *impl_; }

 private:
  std::shared_ptr<Impl> impl_;
};

/// Every embedded program (kernels/*.cl) as (file name, source with its #line directive).
const std::vector<std::pair<std::string, std::string>>& kernel_sources();

/// Builds the named programs (kernels/<file>, default options) in `precision`, so that their first use finds them
/// built: a command line can do it on a thread of its own while it reads its inputs.
void build_programs(const Device& device, Precision precision, const std::vector<std::string>& files);

/// Builds every embedded kernel program on `device` in `precision` with `extra_options` (e.g. "-Werror") and
/// vectors (realv) of `vector_bytes` (0: the device's own, DeviceInfo::vector_bytes); throws Error(software)
/// carrying the device name and the whole build log of the first that fails.
void build_all_programs(const Device& device, Precision precision, const std::string& extra_options,
                        int vector_bytes = 0);

}  // namespace morphcl
