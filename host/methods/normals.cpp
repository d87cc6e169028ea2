// Per-frame vertex normals: the wrapper of kernels/normals.cl and its Eigen reference.
#include "morphcl/methods/normals.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "runtime/cl_runtime.hpp"
#include "runtime/device_frames.hpp"

namespace morphcl {
namespace {

/// The vertex -> face lists, as a CSR: the faces of vertex i are list[start[i] .. start[i + 1]), increasing.
struct VertexFaces {
  std::vector<int> start, list;
};

VertexFaces vertex_faces(const Eigen::MatrixXi& F, int n_vertices) {
  VertexFaces csr;
  csr.start.assign(static_cast<std::size_t>(n_vertices) + 1, 0);
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int c = 0; c < 3; ++c) {
      const int v = F(t, c);
      if (v < 0 || v >= n_vertices)
        throw Error(Exit::data, "face " + std::to_string(t) + " has vertex " + std::to_string(v) + ", outside [0, " +
                                    std::to_string(n_vertices) + ")");
      ++csr.start[static_cast<std::size_t>(v) + 1];
    }
  for (std::size_t i = 1; i < csr.start.size(); ++i) csr.start[i] += csr.start[i - 1];
  csr.list.resize(static_cast<std::size_t>(csr.start.back()));
  std::vector<int> fill(csr.start.begin(), csr.start.end() - 1);
  for (Eigen::Index t = 0; t < F.rows(); ++t)
    for (int c = 0; c < 3; ++c)
      csr.list[static_cast<std::size_t>(fill[static_cast<std::size_t>(F(t, c))]++)] = static_cast<int>(t);
  return csr;
}

}  // namespace

Eigen::MatrixXd vertex_normals_reference(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  const int n = static_cast<int>(V.rows());
  const VertexFaces csr = vertex_faces(F, n);
  Eigen::MatrixXd N(n, 3);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int k = csr.start[static_cast<std::size_t>(i)]; k < csr.start[static_cast<std::size_t>(i) + 1]; ++k) {
      const int t = csr.list[static_cast<std::size_t>(k)];
      const Eigen::Vector3d a = V.row(F(t, 0)).transpose(), b = V.row(F(t, 1)).transpose(),
                            c = V.row(F(t, 2)).transpose();
      sum += (b - a).cross(c - a);
    }
    const double norm = std::sqrt(sum.dot(sum));
    const Eigen::Vector3d unit = norm > 0 ? Eigen::Vector3d(sum / norm) : Eigen::Vector3d::Zero();
    N.row(i) = unit.transpose();
  }
  return N;
}

std::vector<double> vertex_normals_reference(const FrameBlock& block, const Eigen::MatrixXi& F) {
  if (block.dim != 3) throw Error(Exit::usage, "vertex normals need 3-D frames");
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(block.n_frames) * block.n_vertices * 3);
  Eigen::MatrixXd V(block.n_vertices, 3);
  for (int f = 0; f < block.n_frames; ++f) {
    for (int i = 0; i < block.n_vertices; ++i)
      for (int c = 0; c < 3; ++c) V(i, c) = block.at(f, i, c);
    const Eigen::MatrixXd N = vertex_normals_reference(V, F);
    for (int i = 0; i < block.n_vertices; ++i)
      for (int c = 0; c < 3; ++c) out.push_back(N(i, c));
  }
  return out;
}

/// A vector of frames through frames_to_lanes and vertex_normals_lanes costs about as much as this fraction of its
/// lanes' frames through vertex_normals (PoCL, AVX-512 and AVX2, float and double; 26 000 to 163 842 vertices): the
/// lanes take a block whose vectors are filled further than that (not 1 or 3 frames, nor 17 of 16-wide vectors).
constexpr double kLaneChunkCost = 0.6;

struct FrameNormals::Impl {
  Backend backend;
  Eigen::MatrixXi F;
  int n_vertices = 0;
  NormalsKernel choice = NormalsKernel::frame_per_item;  // automatic: chosen per block (uses_lanes)
  int width = 1;  // frames in a vector of the device's precision (REALV_WIDTH)
  cl::Kernel per_frame, lanes, to_lanes;
  cl::Buffer faces, start, list, positions, transposed, normals;
  void* mapped = nullptr;  // the last block's normals, mapped for the caller
  std::size_t capacity_frames = 0;
  std::vector<float> out32;
  std::vector<double> out64;

  std::size_t real_size() const { return real_bytes(backend.precision); }

  /// Whether a block of n_frames takes vertex_normals_lanes (after frames_to_lanes) instead of vertex_normals.
  bool uses_lanes(int n_frames) const {
    if (choice != NormalsKernel::automatic) return choice == NormalsKernel::vector_of_frames;
    return kLaneChunkCost * width * static_cast<double>(realv_chunks(n_frames, width)) < n_frames;
  }

  void unmap() {
    if (!mapped) return;
    auto& queue = backend.device.impl().queue;
    queue.enqueueUnmapMemObject(normals, mapped);
    mapped = nullptr;
    queue.finish();
  }
};

FrameNormals::FrameNormals(const Backend& backend, const Eigen::MatrixXi& F, int n_vertices, NormalsKernel kernel)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.backend = backend;
  s.F = F;
  s.n_vertices = n_vertices;
  const VertexFaces csr = vertex_faces(F, n_vertices);  // checks the indices on every backend
  if (backend.is_reference()) return;
  const Device& device = backend.device;
  device.require(backend.precision);
  s.choice = kernel != NormalsKernel::automatic || device.is_cpu() ? kernel : NormalsKernel::frame_per_item;
  s.width = realv_width(device, backend.precision);
  with_cl_errors("preparing the vertex normals on " + device.info().name, [&] {
    auto& context = device.impl().context;
    cl::Program& program = device.impl().program("normals.cl", backend.precision);
    if (s.choice != NormalsKernel::vector_of_frames) s.per_frame = cl::Kernel(program, "vertex_normals");
    if (s.choice != NormalsKernel::frame_per_item) {
      s.lanes = cl::Kernel(program, "vertex_normals_lanes");
      s.to_lanes = cl::Kernel(program, "frames_to_lanes");
    }
    std::vector<int> corners(static_cast<std::size_t>(F.rows()) * 3);
    for (Eigen::Index t = 0; t < F.rows(); ++t)
      for (int c = 0; c < 3; ++c) corners[static_cast<std::size_t>(t) * 3 + c] = F(t, c);
    const auto buffer = [&](std::vector<int>& values) {
      if (values.empty()) values.push_back(0);  // OpenCL buffers cannot be empty
      return cl::Buffer(context, CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, values.size() * sizeof(int), values.data());
    };
    std::vector<int> start = csr.start, list = csr.list;
    s.faces = buffer(corners);
    s.start = buffer(start);
    s.list = buffer(list);
  });
}

FrameNormals::~FrameNormals() {
  try {
    impl_->unmap();
  } catch (const cl::Error&) {  // a destructor must not throw; the buffer goes with the context
  }
}

FrameBlock FrameNormals::add_normals(const FrameBlock& block) {
  Impl& s = *impl_;
  if (block.dim != 3 || block.n_vertices != s.n_vertices)
    throw Error(Exit::software, "FrameNormals: a block of " + std::to_string(block.n_vertices) + " vertices in " +
                                    std::to_string(block.dim) + "-D, expected " + std::to_string(s.n_vertices) +
                                    " in 3-D");
  const std::size_t n = static_cast<std::size_t>(block.n_frames) * block.n_vertices * 3;
  FrameBlock out = block;
  out.normals_f32 = nullptr;
  out.normals_f64 = nullptr;
  // The normals in the block's precision, a converted copy of `count` values at `values`.
  const auto deliver = [&](const auto* values, std::size_t count) {
    if (block.f32) {
      s.out32.assign(values, values + count);
      out.normals_f32 = s.out32.data();
    } else {
      s.out64.assign(values, values + count);
      out.normals_f64 = s.out64.data();
    }
  };
  if (s.backend.is_reference()) {
    const std::vector<double> reference = vertex_normals_reference(block, s.F);
    deliver(reference.data(), reference.size());
    return out;
  }
  if (n == 0) {
    deliver(static_cast<const double*>(nullptr), 0);
    return out;
  }
  const Device& device = s.backend.device;
  with_cl_errors("computing vertex normals on " + device.info().name, [&] {
    auto& queue = device.impl().queue;
    auto& context = device.impl().context;
    s.unmap();
    const bool lanes = s.uses_lanes(block.n_frames);
    const std::size_t chunks = realv_chunks(block.n_frames, s.width);
    // The lanes read whole vectors of frames: the last one's frames past the block are zeros (or, after a larger
    // block, its frames), whose normals are never written.
    const std::size_t frames = lanes ? chunks * static_cast<std::size_t>(s.width) : block.n_frames;
    if (frames > s.capacity_frames) {
      const std::size_t bytes = frames * block.n_vertices * 3 * s.real_size();
      s.capacity_frames = frames;
      s.positions = cl::Buffer(context, CL_MEM_READ_ONLY, bytes);
      s.normals = cl::Buffer(context, CL_MEM_READ_WRITE | CL_MEM_ALLOC_HOST_PTR, bytes);
      const std::size_t used = n * s.real_size();
      if (bytes > used) queue.enqueueFillBuffer(s.positions, cl_uchar(0), used, bytes - used);
      s.transposed = cl::Buffer();
    }
    if (lanes && !s.transposed())
      s.transposed = cl::Buffer(context, CL_MEM_READ_WRITE, s.capacity_frames * block.n_vertices * 3 * s.real_size());
    // Positions go up in the device's precision (a differential block is double whatever the device's).
    if (block.f32) {
      write_reals(queue, s.positions, s.backend.precision, block.f32, n);
    } else {
      write_reals(queue, s.positions, s.backend.precision, block.f64, n);
    }
    const auto launch = [&](cl::Kernel& kernel, std::size_t items) {
      const std::size_t group = group_size(device.impl(), kernel, 256);
      queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(round_up(items, group)), cl::NDRange(group));
    };
    const auto n_vertices = static_cast<cl_uint>(block.n_vertices), n_frames = static_cast<cl_uint>(block.n_frames);
    if (lanes) {
      s.to_lanes.setArg(0, s.positions);
      s.to_lanes.setArg(1, s.transposed);
      s.to_lanes.setArg(2, n_vertices);
      s.to_lanes.setArg(3, n_frames);
      launch(s.to_lanes, chunks * realv_chunks(block.n_vertices * 3, s.width));
    }
    cl::Kernel& kernel = lanes ? s.lanes : s.per_frame;
    kernel.setArg(0, lanes ? s.transposed : s.positions);
    kernel.setArg(1, s.faces);
    kernel.setArg(2, s.start);
    kernel.setArg(3, s.list);
    kernel.setArg(4, s.normals);
    kernel.setArg(5, n_vertices);
    kernel.setArg(6, n_frames);
    launch(kernel, (lanes ? chunks : static_cast<std::size_t>(block.n_frames)) * block.n_vertices);
    // The normals stay mapped until the next block (on a CPU device the map is the buffer itself: no copy);
    // frames of the other precision get a converted copy.
    void* mapped = queue.enqueueMapBuffer(s.normals, CL_TRUE, CL_MAP_READ, 0, n * s.real_size());
    s.mapped = mapped;
    const bool same = (s.backend.precision == Precision::f32) == (block.f32 != nullptr);
    if (same && block.f32) {
      out.normals_f32 = static_cast<const float*>(mapped);
    } else if (same) {
      out.normals_f64 = static_cast<const double*>(mapped);
    } else if (block.f32) {
      deliver(static_cast<const double*>(mapped), n);
      s.unmap();
    } else {
      deliver(static_cast<const float*>(mapped), n);
      s.unmap();
    }
  });
  return out;
}

}  // namespace morphcl
