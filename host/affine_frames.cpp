// Per-frame affine application: the Eigen reference and the OpenCL wrapper of kernels/apply_affine_frames.cl.
#include "morphcl/affine_frames.hpp"

#include "device_frames.hpp"

namespace morphcl {
namespace {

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
  cl::Buffer source, residual, matrices, ts;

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
    m.kernel = cl::Kernel(device.impl().program("apply_affine_frames.cl", precision), "apply_affine_frames");
  });
  m.source = m.frames.upload(row_major(source));
  m.residual = m.frames.upload(row_major(residual));
  m.matrices = m.frames.allocate(static_cast<std::size_t>(m.dim * (m.dim + 1)) * m.frames.block_frames());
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
  m.frames.write(m.ts, ts);
  with_cl_errors("setting the affine kernel's arguments", [&] {
    int arg = 0;
    m.kernel.setArg(arg++, m.source);
    m.kernel.setArg(arg++, m.residual);
    m.kernel.setArg(arg++, m.matrices);
    m.kernel.setArg(arg++, m.ts);
    m.kernel.setArg(arg++, m.frames.out());
    m.kernel.setArg(arg++, m.frames.n_values());
    m.kernel.setArg(arg++, m.dim);
    m.kernel.setArg(arg++, count);
  });
  return m.frames.launch(m.kernel, first, count);
}

void DeviceAffine::deliver(const FrameSink& sink) { impl_->frames.deliver(sink); }

}  // namespace morphcl
