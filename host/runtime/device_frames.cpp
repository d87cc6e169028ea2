// Output blocks of frames on a device, shared by every frame-generating kernel wrapper.
#include "runtime/device_frames.hpp"

#include <algorithm>

namespace morphcl {

std::vector<double> row_major(const Eigen::MatrixXd& m) {
  std::vector<double> values(static_cast<std::size_t>(m.size()));
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(values.data(), m.rows(), m.cols()) = m;
  return values;
}

void reference_blocks(int n_frames, int n_vertices, int dim, const ReferenceFrames& compute, const FrameSink& sink) {
  const std::size_t frame_bytes = static_cast<std::size_t>(n_vertices) * dim * sizeof(double);
  const int block = static_cast<int>(std::max<std::size_t>(1, kMaxBlockBytes / std::max<std::size_t>(1, frame_bytes)));
  for (int first = 0; first < n_frames; first += block) {
    const int count = std::min(block, n_frames - first);
    const std::vector<double> values = compute(first, count);
    FrameBlock b;
    b.first_frame = first;
    b.n_frames = count;
    b.n_vertices = n_vertices;
    b.dim = dim;
    b.f64 = values.data();
    sink(b);
  }
}

DeviceFrames::DeviceFrames(const Device& device, Precision precision, int n_vertices, int dim, int n_frames,
                           int max_block_frames, std::size_t max_block_bytes)
    : device_(device), precision_(precision), n_vertices_(n_vertices), dim_(dim), n_frames_(n_frames),
      n_values_(n_vertices * dim) {
  device.require(precision);
  const std::size_t frame_bytes = static_cast<std::size_t>(n_values_) * real_size();
  // A block holds as many frames as fit max_block_bytes (kMaxBlockBytes unless the method asks), and one frame
  // however large, up to the device's largest buffer (a 16 MiB block is 1.4 million vertices of float, 700 000 of
  // double).
  if (frame_bytes > device.info().max_alloc_bytes)
    throw Error(Exit::unavailable, "one frame (" + std::to_string(frame_bytes) +
                                       " bytes) exceeds the device's largest buffer (" +
                                       std::to_string(device.info().max_alloc_bytes) + " bytes)");
  const std::size_t limit = std::min<std::size_t>(max_block_bytes, device.info().max_alloc_bytes);
  const int fit = static_cast<int>(std::max<std::size_t>(1, limit / frame_bytes));
  block_frames_ = std::max(1, std::min(n_frames, max_block_frames > 0 ? std::min(max_block_frames, fit) : fit));
  // Kernels write whole vectors (at most 64 bytes) at vector-aligned offsets of the output buffer.
  if (device.impl().device.getInfo<CL_DEVICE_MEM_BASE_ADDR_ALIGN>() < 512)
    throw Error(Exit::unavailable, "device '" + device.info().name + "' aligns buffers to less than 64 bytes");
  with_cl_errors("allocating frames on " + device.info().name, [&] {
    // Host-allocatable memory: on CPU devices mapping it is free, where a read would copy every frame. Kernels
    // may use a frame's own slots as scratch before writing it (intrinsic_frames does), hence read-write.
    out_ = cl::Buffer(device.impl().context, CL_MEM_READ_WRITE | CL_MEM_ALLOC_HOST_PTR, frame_bytes * block_frames_);
  });
}

cl::NDRange DeviceFrames::global_range() const {
  return cl::NDRange((static_cast<std::size_t>(n_values_) + 255) / 256 * 256);
}

cl::Buffer DeviceFrames::upload(const std::vector<double>& values) const {
  cl::Buffer buffer = allocate(std::max<std::size_t>(1, values.size()));
  if (!values.empty()) {
    cl::Buffer copy = buffer;
    write(copy, values);
  }
  return buffer;
}

cl::Buffer DeviceFrames::allocate(std::size_t n) const {
  return with_cl_errors("allocating inputs on " + device_.info().name, [&] {
    return cl::Buffer(device_.impl().context, CL_MEM_READ_ONLY, std::max<std::size_t>(1, n) * real_size());
  });
}

void DeviceFrames::write(cl::Buffer& buffer, const std::vector<double>& values) const {
  with_cl_errors("uploading inputs to " + device_.info().name,
                 [&] { write_reals(device_.impl().queue, buffer, precision_, values.data(), values.size()); });
}

void DeviceFrames::check_block(int first, int count) const {
  if (count < 1 || count > block_frames_ || first < 0 || first + count > n_frames_)
    throw Error(Exit::software, "frames [" + std::to_string(first) + ", " + std::to_string(first + count) +
                                    ") do not fit a block of " + std::to_string(block_frames_) + " of " +
                                    std::to_string(n_frames_) + " frames");
}

double DeviceFrames::launch(cl::Kernel& kernel, int first, int count, const cl::NDRange& global,
                            const cl::NDRange& local) {
  check_block(first, count);
  return with_cl_errors("computing frames on " + device_.info().name, [&] {
    cl::Event done;
    // A named work-group size (see group_size): 256 work-items along the first dimension, which every global
    // range here is a multiple of, unless the caller names its own.
    cl::NDRange group = local;
    if (local.dimensions() == 0) {
      const std::size_t size = group_size(device_.impl(), kernel, 256);
      group = global.dimensions() == 1 ? cl::NDRange(size) : global.dimensions() == 2 ? cl::NDRange(size, 1)
                                                                                       : cl::NDRange(size, 1, 1);
    }
    device_.impl().queue.enqueueNDRangeKernel(kernel, cl::NullRange, global, group, nullptr, &done);
    done.wait();
    last_first_ = first;
    last_count_ = count;
    return event_seconds(done);
  });
}

void DeviceFrames::deliver(const FrameSink& sink) {
  auto& queue = device_.impl().queue;
  const std::size_t bytes = static_cast<std::size_t>(n_values_) * real_size() * last_count_;
  void* mapped = with_cl_errors("mapping frames on " + device_.info().name,
                                [&] { return queue.enqueueMapBuffer(out_, CL_TRUE, CL_MAP_READ, 0, bytes); });
  FrameBlock block;
  block.first_frame = last_first_;
  block.n_frames = last_count_;
  block.n_vertices = n_vertices_;
  block.dim = dim_;
  if (precision_ == Precision::f32) block.f32 = static_cast<const float*>(mapped);
  else block.f64 = static_cast<const double*>(mapped);
  const auto unmap = [&] {
    queue.enqueueUnmapMemObject(out_, mapped);
    queue.finish();
  };
  try {
    sink(block);
  } catch (...) {
    // The sink failed (a full disk): unmap before passing its error on, and let no unmap error hide it.
    try {
      unmap();
    } catch (const cl::Error&) {
    }
    throw;
  }
  with_cl_errors("unmapping frames", unmap);
}

}  // namespace morphcl
