// Linear blending: the Eigen reference and the OpenCL wrapper of kernels/blend.cl.
#include "morphcl/frames.hpp"
#include "morphcl/methods/blend.hpp"

#include <algorithm>
#include <cmath>

#include "runtime/device_frames.hpp"

namespace morphcl {
namespace {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Frames one work-item of blend_frames writes: its inputs are read once for all of them (8 was fastest on PoCL).
constexpr int kFramesPerItem = 8;

}  // namespace

int BlendProblem::n_frames() const {
  if (per_vertex()) return n_vertices() > 0 ? static_cast<int>(vertex_weights.rows() / n_vertices()) : 0;
  return static_cast<int>(weights.rows());
}

Eigen::MatrixXd two_shape_weights(int n_frames) {
  Eigen::MatrixXd w(n_frames, 2);
  for (int f = 0; f < n_frames; ++f) {
    const double t = frame_time(f, n_frames);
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
  const BlendProblem& problem;
  DeviceFrames frames;
  cl::Kernel kernel;
  cl::Buffer shapes, weights, mask;

  Impl(const Device& device, Precision precision, const BlendProblem& p, int max_block_frames)
      : problem(p), frames(device, precision, p.n_vertices(), p.dim(), p.n_frames(), max_block_frames) {}
};

DeviceBlend::DeviceBlend(const Device& device, Precision precision, const BlendProblem& problem, int max_block_frames) {
  validate(problem);
  impl_ = std::make_unique<Impl>(device, precision, problem, max_block_frames);
  Impl& m = *impl_;
  with_cl_errors("preparing the blend on " + device.info().name, [&] {
    m.kernel = cl::Kernel(device.impl().program("blend.cl", precision,
                                                "-DBLEND_FRAMES_PER_ITEM=" + std::to_string(kFramesPerItem) +
                                                    " -DBLEND_N_SHAPES=" + std::to_string(problem.n_shapes()) +
                                                    " -DBLEND_MASKED=" + (problem.mask.size() != 0 ? "1" : "0")),
                          problem.per_vertex() ? "blend_frames_per_vertex" : "blend_frames");
  });
  // Shapes as #shapes blocks of #V * dim values, the layout of the frames.
  std::vector<double> shapes;
  for (const auto& s : problem.shapes) {
    const auto rows = row_major(s);
    shapes.insert(shapes.end(), rows.begin(), rows.end());
  }
  m.shapes = m.frames.upload(shapes);
  m.weights = m.frames.allocate(static_cast<std::size_t>(problem.n_shapes()) * m.frames.block_frames() *
                                (problem.per_vertex() ? problem.n_vertices() : 1));
  // The mask per value, each vertex's factor repeated dim times, so the kernel loads it like a shape.
  std::vector<double> mask_values;
  for (Eigen::Index i = 0; i < problem.mask.size(); ++i) mask_values.insert(mask_values.end(), problem.dim(), problem.mask(i));
  m.mask = m.frames.upload(mask_values);
}

DeviceBlend::~DeviceBlend() = default;

int DeviceBlend::block_frames() const { return impl_->frames.block_frames(); }

double DeviceBlend::compute(int first, int count) {
  Impl& m = *impl_;
  const BlendProblem& p = m.problem;
  m.frames.check_block(first, count);
  // The block's weights: a few values per frame, or the full transition state's rows.
  const Eigen::Index rows = p.per_vertex() ? p.n_vertices() : 1;
  m.frames.write(m.weights, row_major(p.per_vertex() ? p.vertex_weights.middleRows(first * rows, count * rows)
                                                     : p.weights.middleRows(first, count)));
  return with_cl_errors("setting the blend's arguments", [&] {
    int arg = 0;
    m.kernel.setArg(arg++, m.shapes);
    m.kernel.setArg(arg++, m.weights);
    if (p.per_vertex()) {
      m.kernel.setArg(arg++, m.frames.out());
      m.kernel.setArg(arg++, p.n_shapes());
      m.kernel.setArg(arg++, m.frames.n_values());
      m.kernel.setArg(arg++, p.dim());
      m.kernel.setArg(arg++, count);
      return m.frames.launch(m.kernel, first, count);
    }
    m.kernel.setArg(arg++, m.mask);
    m.kernel.setArg(arg++, m.frames.out());
    m.kernel.setArg(arg++, p.n_shapes());
    m.kernel.setArg(arg++, m.frames.n_values());
    m.kernel.setArg(arg++, count);
    m.kernel.setArg(arg++, p.mask.size() != 0 ? 1 : 0);
    // One work-item per whole vector of a frame plus one for its head and tail, by tiles of frames; a multiple
    // of 256 work-items, the work-group size DeviceFrames::launch names.
    const std::size_t chunks = static_cast<std::size_t>(m.frames.n_values() / m.frames.vector_width()) + 1;
    const std::size_t tiles = static_cast<std::size_t>((count + kFramesPerItem - 1) / kFramesPerItem);
    return m.frames.launch(m.kernel, first, count, cl::NDRange((chunks + 255) / 256 * 256, tiles));
  });
}

void DeviceBlend::deliver(const FrameSink& sink) { impl_->frames.deliver(sink); }

void blend(const Backend& backend, const BlendProblem& problem, const FrameSink& sink) {
  validate(problem);
  const int n_frames = problem.n_frames();
  if (backend.is_reference()) {
    reference_blocks(
        n_frames, problem.n_vertices(), problem.dim(),
        [&](int first, int count) { return blend_reference(problem, first, count); }, sink);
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
