// Per-frame affine application: the Eigen reference and the OpenCL wrapper of kernels/affine_frames.cl.
#include "morphcl/methods/affine_frames.hpp"

#include <algorithm>

#include "runtime/device_frames.hpp"

namespace morphcl {
namespace {

// Frames one work-item of apply_affine_frames writes, as for blend_frames.
constexpr int kFramesPerItem = 8;

void check_matrices(Eigen::Index dim, const std::vector<Eigen::MatrixXd>& matrices, const std::vector<double>& ts) {
  if (matrices.size() != ts.size()) throw Error(Exit::software, "one t per affine matrix is needed");
  for (const auto& m : matrices)
    if (m.rows() != dim || m.cols() != dim + 1) throw Error(Exit::software, "affine matrices must be dim by (dim + 1)");
}

void check_shapes(const Eigen::MatrixXd& source, const Eigen::MatrixXd& residual) {
  if (residual.rows() != source.rows() || residual.cols() != source.cols())
    throw Error(Exit::software, "the residual must be #V by dim like the source");
  if (source.rows() < 1 || (source.cols() != 2 && source.cols() != 3))
    throw Error(Exit::software, "the source must be #V (>= 1) by 2 or 3");
}

}  // namespace

std::vector<double> apply_affine_reference(const Eigen::MatrixXd& source, const Eigen::MatrixXd& residual,
                                           const std::vector<Eigen::MatrixXd>& matrices, const std::vector<double>& ts) {
  check_shapes(source, residual);
  check_matrices(source.cols(), matrices, ts);
  const Eigen::Index n = source.rows(), dim = source.cols();
  std::vector<double> out(static_cast<std::size_t>(n * dim) * matrices.size());
  for (std::size_t f = 0; f < matrices.size(); ++f) {
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> frame(
        out.data() + static_cast<std::size_t>(n * dim) * f, n, dim);
    const Eigen::MatrixXd& m = matrices[f];
    frame = (source * m.leftCols(dim).transpose()).rowwise() + m.col(dim).transpose();
    frame += ts[f] * residual;
  }
  return out;
}

struct DeviceAffine::Impl {
  DeviceFrames frames;
  int dim;
  cl::Kernel kernel;
  cl::Buffer columns, residual, matrices, coefficients, ts;

  Impl(const Device& device, Precision precision, const Eigen::MatrixXd& s, int n_frames, int max_block_frames)
      : frames(device, precision, static_cast<int>(s.rows()), static_cast<int>(s.cols()), n_frames, max_block_frames),
        dim(static_cast<int>(s.cols())) {}
};

DeviceAffine::DeviceAffine(const Device& device, Precision precision, const Eigen::MatrixXd& source,
                           const Eigen::MatrixXd& residual, int n_frames, int max_block_frames) {
  check_shapes(source, residual);
  impl_ = std::make_unique<Impl>(device, precision, source, n_frames, max_block_frames);
  Impl& m = *impl_;
  with_cl_errors("preparing the affine frames on " + device.info().name, [&] {
    m.kernel = cl::Kernel(device.impl().program("affine_frames.cl", precision,
                                                "-DAFFINE_FRAMES_PER_ITEM=" + std::to_string(kFramesPerItem) +
                                                    " -DAFFINE_DIM=" + std::to_string(m.dim)),
                          "apply_affine_frames");
  });
  // The source as dim columns spread over the values, columns[d][i * dim + c] = source(i, d), so the kernel reads
  // every input as whole vectors in step with the output.
  const Eigen::Index n = source.rows();
  std::vector<double> columns(static_cast<std::size_t>(m.dim) * static_cast<std::size_t>(n * m.dim));
  for (int d = 0; d < m.dim; ++d)
    for (Eigen::Index i = 0; i < n; ++i)
      for (int c = 0; c < m.dim; ++c)
        columns[(static_cast<std::size_t>(d) * n + i) * m.dim + c] = source(i, d);
  m.columns = m.frames.upload(columns);
  m.residual = m.frames.upload(row_major(residual));
  m.matrices = m.frames.allocate(static_cast<std::size_t>(m.dim * (m.dim + 1)) * m.frames.block_frames());
  m.coefficients = m.frames.allocate(static_cast<std::size_t>(m.dim * m.dim * (m.dim + 1) * m.frames.vector_width()) *
                                     m.frames.block_frames());
  m.ts = m.frames.allocate(static_cast<std::size_t>(m.frames.block_frames()));
}

DeviceAffine::~DeviceAffine() = default;

int DeviceAffine::block_frames() const { return impl_->frames.block_frames(); }

double DeviceAffine::compute(int first, const std::vector<Eigen::MatrixXd>& matrices, const std::vector<double>& ts) {
  Impl& m = *impl_;
  check_matrices(m.dim, matrices, ts);
  const int count = static_cast<int>(matrices.size());
  m.frames.check_block(first, count);
  std::vector<double> packed;
  packed.reserve(static_cast<std::size_t>(count * m.dim * (m.dim + 1)));
  for (const auto& matrix : matrices) {
    const auto rows = row_major(matrix);
    packed.insert(packed.end(), rows.begin(), rows.end());
  }
  m.frames.write(m.matrices, packed);
  // Each matrix entry per lane, for each phase p = j % dim of a vector starting at value j (see the kernel).
  const int width = m.frames.vector_width();
  std::vector<double> lanes;
  lanes.reserve(static_cast<std::size_t>(count * m.dim * (m.dim + 1) * width));
  for (const auto& matrix : matrices)
    for (int phase = 0; phase < m.dim; ++phase)
      for (int entry = 0; entry <= m.dim; ++entry)
        for (int lane = 0; lane < width; ++lane) lanes.push_back(matrix((phase + lane) % m.dim, entry));
  m.frames.write(m.coefficients, lanes);
  m.frames.write(m.ts, ts);
  with_cl_errors("setting the affine kernel's arguments", [&] {
    int arg = 0;
    m.kernel.setArg(arg++, m.columns);
    m.kernel.setArg(arg++, m.residual);
    m.kernel.setArg(arg++, m.matrices);
    m.kernel.setArg(arg++, m.coefficients);
    m.kernel.setArg(arg++, m.ts);
    m.kernel.setArg(arg++, m.frames.out());
    m.kernel.setArg(arg++, m.frames.n_values());
    m.kernel.setArg(arg++, count);
  });
  const std::size_t chunks = static_cast<std::size_t>(m.frames.n_values() / m.frames.vector_width()) + 1;
  const std::size_t tiles = static_cast<std::size_t>((count + kFramesPerItem - 1) / kFramesPerItem);
  return m.frames.launch(m.kernel, first, count, cl::NDRange((chunks + 255) / 256 * 256, tiles));
}

void DeviceAffine::deliver(const FrameSink& sink) { impl_->frames.deliver(sink); }

void affine(const Backend& backend, const AffinePlan& plan, const Eigen::MatrixXd& V0, const std::vector<double>& ts,
            const FrameSink& sink) {
  if (V0.cols() != plan.dim || V0.rows() != plan.E.rows())
    throw Error(Exit::software, "affine: the source does not match the plan");
  if (ts.empty()) throw Error(Exit::usage, "no frames to compute");
  const int n_frames = static_cast<int>(ts.size());
  const auto matrices_for = [&](int first, int count) {
    std::vector<Eigen::MatrixXd> matrices;
    for (int f = first; f < first + count; ++f) matrices.push_back(affine_frame_matrix(plan, ts[f]));
    return matrices;
  };
  const auto ts_for = [&](int first, int count) {
    return std::vector<double>(ts.begin() + first, ts.begin() + first + count);
  };
  if (backend.is_reference()) {
    reference_blocks(
        n_frames, static_cast<int>(V0.rows()), plan.dim,
        [&](int first, int count) {
          return apply_affine_reference(V0, plan.E, matrices_for(first, count), ts_for(first, count));
        },
        sink);
    return;
  }
  DeviceAffine device(backend.device, backend.precision, V0, plan.E, n_frames);
  for (int first = 0; first < n_frames; first += device.block_frames()) {
    const int count = std::min(device.block_frames(), n_frames - first);
    device.compute(first, matrices_for(first, count), ts_for(first, count));
    device.deliver(sink);
  }
}

}  // namespace morphcl
