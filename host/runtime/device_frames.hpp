#pragma once
// Private to the library: what every frame-generating kernel wrapper shares. Inputs go up once, converted to the
// device precision; frames are computed a block at a time into one output buffer that leaves by mapping.
#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <functional>
#include <vector>

#include "runtime/cl_runtime.hpp"

namespace morphcl {

/// The most frame memory one block of frames takes on a device (also bounded by the device's largest buffer). The
/// frame rate stops rising at 8-16 MiB (bench BM_blend_block_size: 100k vertices, blocks of 1-256 MiB; 256 MiB
/// was no faster), so a larger block would only cost memory.
constexpr std::size_t kMaxBlockBytes = std::size_t(16) << 20;
/// The most solution memory one batched solve takes (ARAP): the solver keeps several blocks of its size, and its
/// iterations cost less per column the more columns share each pass over the matrix.
constexpr std::size_t kMaxSolveBlockBytes = std::size_t(256) << 20;

/// Frames [first, first + count) of a reference in double: count by #V by dim values, row-major.
using ReferenceFrames = std::function<std::vector<double>(int first, int count)>;

/// Runs a method's reference a block at a time (at most kMaxBlockBytes of doubles) and hands each block to sink.
void reference_blocks(int n_frames, int n_vertices, int dim, const ReferenceFrames& compute, const FrameSink& sink);

/// `m` (rows by cols) as rows * cols values, row by row: #V by dim vertices become the frames' layout.
std::vector<double> row_major(const Eigen::MatrixXd& m);

/// Bytes of one value in `precision`.
inline std::size_t real_bytes(Precision precision) {
  return precision == Precision::f64 ? sizeof(double) : sizeof(float);
}
/// Values in one vector (realv) of `precision` on `device`: REALV_WIDTH of kernels/common.clh.
inline int realv_width(const Device& device, Precision precision) {
  return std::max(1, device.info().vector_bytes / static_cast<int>(real_bytes(precision)));
}
/// Vectors of `width` values that `count` values take (the last one partly used).
inline std::size_t realv_chunks(int count, int width) { return static_cast<std::size_t>((count + width - 1) / width); }

class DeviceFrames {
 public:
  /// Sizes the block to at most max_block_frames (0: as many as max_block_bytes and the device allow) and n_frames.
  DeviceFrames(const Device& device, Precision precision, int n_vertices, int dim, int n_frames, int max_block_frames,
               std::size_t max_block_bytes = kMaxBlockBytes);

  const Device& device() const { return device_; }
  Precision precision() const { return precision_; }
  int block_frames() const { return block_frames_; }
  int n_values() const { return n_values_; }
  std::size_t real_size() const { return real_bytes(precision_); }
  cl::Buffer& out() { return out_; }
  /// One work-item per value, rounded up to a multiple of 256 so prime sizes still get large work-groups.
  cl::NDRange global_range() const;

  /// A read-only buffer holding `values` in the device precision.
  cl::Buffer upload(const std::vector<double>& values) const;
  /// A read-only buffer for n values in the device precision, filled later with write().
  cl::Buffer allocate(std::size_t n) const;
  /// Blocking write of `values` (converted) to the start of `buffer`.
  void write(cl::Buffer& buffer, const std::vector<double>& values) const;

  /// Checks that [first, first + count) fits a block of a run of n_frames (Error(software) otherwise).
  void check_block(int first, int count) const;
  /// Launches `kernel` over `global` (default: global_range()), waits, records the block, returns the kernel's
  /// seconds.
  double launch(cl::Kernel& kernel, int first, int count, const cl::NDRange& global,
                const cl::NDRange& local = cl::NullRange);
  double launch(cl::Kernel& kernel, int first, int count) { return launch(kernel, first, count, global_range()); }
  /// Values in one vector (realv) of the device precision: REALV_WIDTH of kernels/common.clh.
  int vector_width() const { return realv_width(device_, precision_); }
  /// Maps the block launched last, hands it to `sink`, unmaps (also when the sink throws).
  void deliver(const FrameSink& sink);

 private:
  Device device_;
  Precision precision_;
  int n_vertices_, dim_, n_frames_, n_values_;
  int block_frames_ = 0;
  int last_first_ = 0, last_count_ = 0;
  cl::Buffer out_;
};

}  // namespace morphcl
