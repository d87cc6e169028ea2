// Linear blending: the Eigen reference and the OpenCL wrapper of kernels/blend_frames.cl.
#include "morphcl/blend.hpp"

#include <algorithm>
#include <cmath>

#include "cl_runtime.hpp"

namespace morphcl {
namespace {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr std::size_t kMaxBlockBytes = std::size_t(256) << 20;

// Shapes as #shapes blocks of #V * dim values (vertex-major, coordinates interleaved), the layout of the frames.
template <class T>
std::vector<T> flatten_shapes(const BlendProblem& problem) {
  const std::size_t n_values = static_cast<std::size_t>(problem.n_vertices()) * problem.dim();
  std::vector<T> flat(n_values * problem.shapes.size());
  for (std::size_t k = 0; k < problem.shapes.size(); ++k) {
    const RowMajor rows = problem.shapes[k];
    for (std::size_t j = 0; j < n_values; ++j) flat[k * n_values + j] = static_cast<T>(rows.data()[j]);
  }
  return flat;
}

template <class T>
std::vector<T> to_vector(const double* data, std::size_t n) {
  std::vector<T> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<T>(data[i]);
  return out;
}

}  // namespace

int BlendProblem::n_frames() const {
  if (per_vertex()) return n_vertices() > 0 ? static_cast<int>(vertex_weights.rows() / n_vertices()) : 0;
  return static_cast<int>(weights.rows());
}

Eigen::MatrixXd two_shape_weights(int n_frames) {
  Eigen::MatrixXd w(n_frames, 2);
  for (int f = 0; f < n_frames; ++f) {
    const double t = n_frames > 1 ? static_cast<double>(f) / (n_frames - 1) : 0.0;
    w(f, 0) = 1.0 - t;
    w(f, 1) = t;
  }
  return w;
}

void validate(const BlendProblem& problem) {
  if (problem.shapes.size() < 2) throw Error(Exit::usage, "a blend needs at least two shapes");
  const Eigen::Index n = problem.shapes[0].rows(), dim = problem.shapes[0].cols();
  if (n < 1) throw Error(Exit::data, "the shapes have no vertices");
  if (dim != 2 && dim != 3) throw Error(Exit::data, "shapes must be 2-D or 3-D");
  for (std::size_t k = 0; k < problem.shapes.size(); ++k) {
    const auto& s = problem.shapes[k];
    if (s.rows() != n || s.cols() != dim)
      throw Error(Exit::data, "shape " + std::to_string(k) + " is " + std::to_string(s.rows()) + " by " +
                                  std::to_string(s.cols()) + ", shape 0 is " + std::to_string(n) + " by " +
                                  std::to_string(dim));
    if (!s.allFinite()) throw Error(Exit::data, "shape " + std::to_string(k) + " has a NaN or Inf coordinate");
  }
  const Eigen::Index n_shapes = static_cast<Eigen::Index>(problem.shapes.size());
  if (problem.per_vertex()) {
    if (problem.vertex_weights.cols() != n_shapes || problem.vertex_weights.rows() % n != 0)
      throw Error(Exit::data, "vertex weights must be (#frames * #V) by #shapes = (F * " + std::to_string(n) +
                                  ") by " + std::to_string(n_shapes));
    if (!problem.vertex_weights.allFinite()) throw Error(Exit::data, "vertex weights have a NaN or Inf");
  } else {
    if (problem.weights.cols() != n_shapes)
      throw Error(Exit::data, "weights have " + std::to_string(problem.weights.cols()) + " columns, expected one per shape (" +
                                  std::to_string(n_shapes) + ")");
    if (!problem.weights.allFinite()) throw Error(Exit::data, "weights have a NaN or Inf");
    if (problem.mask.size() != 0) {
      if (problem.mask.size() != n)
        throw Error(Exit::data, "the mask has " + std::to_string(problem.mask.size()) + " values, expected one per vertex (" +
                                    std::to_string(n) + ")");
      if (!problem.mask.allFinite() || problem.mask.minCoeff() < 0 || problem.mask.maxCoeff() > 1)
        throw Error(Exit::data, "mask values must be finite numbers in [0, 1]");
    }
  }
  if (problem.n_frames() < 1) throw Error(Exit::usage, "no frames to compute");
}

std::vector<double> blend_reference(const BlendProblem& problem, int first, int count) {
  const Eigen::Index n = problem.n_vertices(), dim = problem.dim();
  const std::size_t per_frame = static_cast<std::size_t>(n * dim);
  std::vector<double> out(per_frame * static_cast<std::size_t>(count));
  for (int b = 0; b < count; ++b) {
    const int f = first + b;
    Eigen::Map<RowMajor> frame(out.data() + per_frame * b, n, dim);
    if (problem.per_vertex()) {
      const auto w = problem.vertex_weights.middleRows(static_cast<Eigen::Index>(f) * n, n);
      frame.setZero();
      for (int k = 0; k < problem.n_shapes(); ++k) frame += w.col(k).asDiagonal() * problem.shapes[k];
      continue;
    }
    Eigen::MatrixXd acc = Eigen::MatrixXd::Zero(n, dim);
    for (int k = 0; k < problem.n_shapes(); ++k) acc += problem.weights(f, k) * problem.shapes[k];
    if (problem.mask.size() != 0) {
      const auto& source = problem.shapes[0];
      frame = source + problem.mask.asDiagonal() * (acc - source);
    } else {
      frame = acc;
    }
  }
  return out;
}

struct DeviceBlend::Impl {
  const Device device;
  const Precision precision;
  const BlendProblem& problem;
  int n_values = 0;
  int block_frames = 0;
  int last_first = 0, last_count = 0;
  cl::Kernel kernel;
  cl::Buffer shapes, weights, mask, out;

  Impl(const Device& d, Precision p, const BlendProblem& pr) : device(d), precision(p), problem(pr) {}

  std::size_t real_size() const { return precision == Precision::f32 ? sizeof(float) : sizeof(double); }

  template <class T>
  cl::Buffer upload(const std::vector<T>& values) {
    auto& cl = device.impl();
    return cl::Buffer(cl.context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, values.size() * sizeof(T),
                      const_cast<T*>(values.data()));
  }

  template <class T>
  cl::Buffer upload_flat(const double* data, std::size_t n) {
    return upload(to_vector<T>(data, n));
  }
};

DeviceBlend::DeviceBlend(const Device& device, Precision precision, const BlendProblem& problem, int max_block_frames)
    : impl_(std::make_unique<Impl>(device, precision, problem)) {
  validate(problem);
  device.require(precision);
  Impl& m = *impl_;
  m.n_values = problem.n_vertices() * problem.dim();
  const std::size_t frame_bytes = static_cast<std::size_t>(m.n_values) * m.real_size();
  const std::size_t limit = std::min<std::size_t>(kMaxBlockBytes, device.info().max_alloc_bytes);
  if (frame_bytes > limit)
    throw Error(Exit::unavailable, "one frame (" + std::to_string(frame_bytes) + " bytes) exceeds the device's largest buffer (" +
                                       std::to_string(device.info().max_alloc_bytes) + " bytes)");
  const int fit = static_cast<int>(std::max<std::size_t>(1, limit / frame_bytes));
  m.block_frames = std::min(problem.n_frames(), max_block_frames > 0 ? std::min(max_block_frames, fit) : fit);

  with_cl_errors("preparing the blend on " + device.info().name, [&] {
    auto& cl = device.impl();
    m.kernel = cl::Kernel(cl.program("blend_frames.cl", precision),
                          problem.per_vertex() ? "blend_frames_per_vertex" : "blend_frames");
    const bool f32 = precision == Precision::f32;
    m.shapes = f32 ? m.upload(flatten_shapes<float>(problem)) : m.upload(flatten_shapes<double>(problem));
    const std::size_t n_weights = static_cast<std::size_t>(problem.n_shapes()) * m.block_frames *
                                  (problem.per_vertex() ? problem.n_vertices() : 1);
    m.weights = cl::Buffer(cl.context, CL_MEM_READ_ONLY, n_weights * m.real_size());
    if (problem.mask.size() != 0) {
      m.mask = f32 ? m.upload_flat<float>(problem.mask.data(), problem.mask.size())
                   : m.upload_flat<double>(problem.mask.data(), problem.mask.size());
    } else {
      m.mask = cl::Buffer(cl.context, CL_MEM_READ_ONLY, m.real_size());
    }
    // Host-allocatable memory: on CPU devices mapping it is free, where a read would copy every frame.
    m.out = cl::Buffer(cl.context, CL_MEM_WRITE_ONLY | CL_MEM_ALLOC_HOST_PTR, frame_bytes * m.block_frames);
  });
}

DeviceBlend::~DeviceBlend() = default;

int DeviceBlend::block_frames() const { return impl_->block_frames; }

double DeviceBlend::compute(int first, int count) {
  Impl& m = *impl_;
  const BlendProblem& p = m.problem;
  if (count < 1 || count > m.block_frames || first < 0 || first + count > p.n_frames())
    throw Error(Exit::software, "DeviceBlend::compute: frames [" + std::to_string(first) + ", " +
                                    std::to_string(first + count) + ") do not fit the block");
  return with_cl_errors("blending frames on " + m.device.info().name, [&] {
    auto& cl = m.device.impl();
    // The block's weights: a few values per frame, or the full transition state's rows.
    const Eigen::Index rows_per_frame = p.per_vertex() ? p.n_vertices() : 1;
    const RowMajor w = p.per_vertex() ? RowMajor(p.vertex_weights.middleRows(first * rows_per_frame, count * rows_per_frame))
                                      : RowMajor(p.weights.middleRows(first, count));
    const std::size_t n_w = static_cast<std::size_t>(w.size());
    if (m.precision == Precision::f32) {
      const auto values = to_vector<float>(w.data(), n_w);
      cl.queue.enqueueWriteBuffer(m.weights, CL_TRUE, 0, n_w * sizeof(float), values.data());
    } else {
      cl.queue.enqueueWriteBuffer(m.weights, CL_TRUE, 0, n_w * sizeof(double), w.data());
    }
    int arg = 0;
    m.kernel.setArg(arg++, m.shapes);
    m.kernel.setArg(arg++, m.weights);
    if (!p.per_vertex()) m.kernel.setArg(arg++, m.mask);
    m.kernel.setArg(arg++, m.out);
    m.kernel.setArg(arg++, p.n_shapes());
    m.kernel.setArg(arg++, m.n_values);
    m.kernel.setArg(arg++, p.dim());
    m.kernel.setArg(arg++, count);
    if (!p.per_vertex()) m.kernel.setArg(arg++, p.mask.size() != 0 ? 1 : 0);
    // A multiple of 256 work-items lets the runtime pick a large work-group even for prime vertex counts.
    const std::size_t global = (static_cast<std::size_t>(m.n_values) + 255) / 256 * 256;
    cl::Event done;
    cl.queue.enqueueNDRangeKernel(m.kernel, cl::NullRange, cl::NDRange(global), cl::NullRange, nullptr, &done);
    done.wait();
    m.last_first = first;
    m.last_count = count;
    return event_seconds(done);
  });
}

void DeviceBlend::deliver(const FrameSink& sink) {
  Impl& m = *impl_;
  auto& cl = m.device.impl();
  const std::size_t bytes = static_cast<std::size_t>(m.n_values) * m.real_size() * m.last_count;
  void* mapped = with_cl_errors("mapping frames on " + m.device.info().name, [&] {
    return cl.queue.enqueueMapBuffer(m.out, CL_TRUE, CL_MAP_READ, 0, bytes);
  });
  FrameBlock block;
  block.first_frame = m.last_first;
  block.n_frames = m.last_count;
  block.n_vertices = m.problem.n_vertices();
  block.dim = m.problem.dim();
  if (m.precision == Precision::f32) block.f32 = static_cast<const float*>(mapped);
  else block.f64 = static_cast<const double*>(mapped);
  // Unmap even when the sink throws (a full disk), so the buffer is not left mapped.
  try {
    sink(block);
  } catch (...) {
    cl.queue.enqueueUnmapMemObject(m.out, mapped);
    cl.queue.finish();
    throw;
  }
  with_cl_errors("unmapping frames", [&] {
    cl.queue.enqueueUnmapMemObject(m.out, mapped);
    cl.queue.finish();
  });
}

void blend(const Backend& backend, const BlendProblem& problem, const FrameSink& sink) {
  validate(problem);
  const int n_frames = problem.n_frames();
  if (backend.is_reference()) {
    const std::size_t frame_values = static_cast<std::size_t>(problem.n_vertices()) * problem.dim();
    const int block = static_cast<int>(std::max<std::size_t>(1, kMaxBlockBytes / (frame_values * sizeof(double))));
    for (int first = 0; first < n_frames; first += block) {
      const int count = std::min(block, n_frames - first);
      const auto values = blend_reference(problem, first, count);
      FrameBlock b;
      b.first_frame = first;
      b.n_frames = count;
      b.n_vertices = problem.n_vertices();
      b.dim = problem.dim();
      b.f64 = values.data();
      sink(b);
    }
    return;
  }
  DeviceBlend device_blend(backend.device, backend.precision, problem);
  for (int first = 0; first < n_frames; first += device_blend.block_frames()) {
    const int count = std::min(device_blend.block_frames(), n_frames - first);
    device_blend.compute(first, count);
    device_blend.deliver(sink);
  }
}

}  // namespace morphcl
