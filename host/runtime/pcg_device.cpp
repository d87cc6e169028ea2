// The OpenCL backend of batched_pcg: one kernel of kernels/pcg.cl per operation, on one in-order queue.
#include "morphcl/runtime/pcg_device.hpp"

#include <algorithm>
#include <cstdlib>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include "runtime/cl_runtime.hpp"
#include "runtime/pcg_buffer.hpp"

namespace morphcl {

struct OpenclPcgBackend::Kernels {
  cl::Kernel dot, axpy, xpay, jacobi, copy, zero, update, precondition;
  cl::Kernel update_precondition, precondition_xpay;                            // entries layout
  cl::Kernel rows_spmm_dots, rows_update_precondition, rows_precondition_xpay;  // rows layout
  cl::Kernel rows_csr, csr, rows_sweep_dots;                                    // multigrid products
  cl::Kernel rows_update, rows_dots, rows_scale;                                // rows layout, unfused
  // f64 only: between precisions, and the projection's products.
  cl::Kernel convert_float_double, convert_double_double, convert_double_float, add_scaled_float, add_scaled_double;
  cl::Kernel basis_partials, basis_sum, basis_add, basis_times;
};

namespace {

// Must match CG_DOT_GROUP and CG_DOT_ROWS of kernels/pcg.cl.
constexpr std::size_t kDotGroup = 128;
constexpr std::size_t kDotRows = 16;
constexpr std::size_t kEntryGroup = 256;
// Must match CG_CSR_* of kernels/pcg.cl.
constexpr int kCsrProduct = 0, kCsrResidual = 1, kCsrAdd = 2, kCsrSweep = 3, kCsrJacobiResidual = 4,
              kCsrJacobiAdd = 5;

int checked_int(Eigen::Index value, const char* what) {
  if (value < 0 || value > std::numeric_limits<int>::max())
    throw Error(Exit::data, std::string("OpenclPcgBackend: ") + what + " " + std::to_string(value) +
                                " does not fit the kernels' int indices");
  return static_cast<int>(value);
}

void check_same_shape(const OpenclPcgBackend::Block& X, const OpenclPcgBackend::Block& Y, const char* op) {
  if (X.rows != Y.rows || X.cols != Y.cols || X.pitch != Y.pitch)
    throw Error(Exit::software, std::string("OpenclPcgBackend::") + op + ": blocks are " + std::to_string(X.rows) +
                                    " by " + std::to_string(X.cols) + " and " + std::to_string(Y.rows) + " by " +
                                    std::to_string(Y.cols));
}

// Checks that X and Y have the same shape and that its sizes fit the kernels' int indices; returns (rows, pitch):
// the kernels run over every stored column, the padding as inactive ones.
std::pair<int, int> block_dims(const OpenclPcgBackend::Block& X, const OpenclPcgBackend::Block& Y, const char* op) {
  check_same_shape(X, Y, op);
  const int n = checked_int(X.rows, "rows"), m = checked_int(X.pitch, "columns");
  checked_int(X.rows * X.pitch, "entries");
  return {n, m};
}

}  // namespace

OpenclPcgBackend::Layout OpenclPcgBackend::layout_named_by_environment() {
  const char* env = std::getenv("MORPHCL_PCG_LAYOUT");
  if (!env || !*env) return Layout::automatic;
  const std::string value = env;
  if (value == "rows") return Layout::rows;
  if (value == "entries") return Layout::entries;
  throw Error(Exit::usage, "MORPHCL_PCG_LAYOUT=" + value + ": expected rows or entries");
}

OpenclPcgBackend::OpenclPcgBackend(const Device& device)
    : OpenclPcgBackend(device, device.info().fp64 ? Precision::f64 : Precision::f32) {}

OpenclPcgBackend::OpenclPcgBackend(const Device& device, Precision precision, Layout layout)
    : device_(device), precision_(precision), kernels_(std::make_shared<Kernels>()) {
  device.require(precision);
  if (layout == Layout::automatic) layout = layout_named_by_environment();
  layout_ = layout != Layout::automatic ? layout : device.info().type == "cpu" ? Layout::rows : Layout::entries;
  if (layout_ == Layout::rows)
    vector_width_ = std::max<Index>(1, static_cast<Index>(device.info().vector_bytes / real_size()));
  with_cl_errors("creating the cg_columns kernels on " + device.info().name, [&] {
    cl::Program& program = device_.impl().program("pcg.cl", precision_);
    kernels_->dot = cl::Kernel(program, "cg_dot_columns");
    kernels_->axpy = cl::Kernel(program, "cg_axpy_columns");
    kernels_->xpay = cl::Kernel(program, "cg_xpay_columns");
    kernels_->jacobi = cl::Kernel(program, "cg_jacobi_columns");
    kernels_->copy = cl::Kernel(program, "cg_copy_columns");
    kernels_->zero = cl::Kernel(program, "cg_zero_columns");
    kernels_->update = cl::Kernel(program, "cg_update_columns");
    kernels_->precondition = cl::Kernel(program, "cg_precondition_columns");
    kernels_->update_precondition = cl::Kernel(program, "cg_update_precondition_columns");
    kernels_->precondition_xpay = cl::Kernel(program, "cg_precondition_xpay_columns");
    kernels_->rows_spmm_dots = cl::Kernel(program, "cg_rows_spmm_dots");
    kernels_->rows_update_precondition = cl::Kernel(program, "cg_rows_update_precondition");
    kernels_->rows_precondition_xpay = cl::Kernel(program, "cg_rows_precondition_xpay");
    kernels_->rows_csr = cl::Kernel(program, "cg_rows_csr");
    kernels_->csr = cl::Kernel(program, "cg_csr_columns");
    kernels_->rows_sweep_dots = cl::Kernel(program, "cg_rows_sweep_dots");
    kernels_->rows_update = cl::Kernel(program, "cg_rows_update");
    kernels_->rows_dots = cl::Kernel(program, "cg_rows_dots");
    kernels_->rows_scale = cl::Kernel(program, "cg_rows_scale");
    if (precision_ == Precision::f64) {
      kernels_->convert_float_double = cl::Kernel(program, "cg_convert_float_double");
      kernels_->convert_double_double = cl::Kernel(program, "cg_convert_double_double");
      kernels_->convert_double_float = cl::Kernel(program, "cg_convert_double_float");
      kernels_->add_scaled_float = cl::Kernel(program, "cg_add_scaled_float");
      kernels_->add_scaled_double = cl::Kernel(program, "cg_add_scaled_double");
      kernels_->basis_partials = cl::Kernel(program, "cg_basis_partials");
      kernels_->basis_sum = cl::Kernel(program, "cg_basis_sum");
      kernels_->basis_add = cl::Kernel(program, "cg_basis_add");
      kernels_->basis_times = cl::Kernel(program, "cg_basis_times");
    }
  });
}

const cl::Buffer& device_buffer(const OpenclPcgBackend::Block& block) {
  if (!block.data) throw Error(Exit::software, "device_buffer: the block has no buffer");
  return block.data->buffer;
}

std::shared_ptr<OpenclPcgBackend::Buffer> OpenclPcgBackend::allocate(std::size_t bytes) const {
  return device_.impl().take_buffer(bytes);
}

OpenclPcgBackend::Index OpenclPcgBackend::pitch_of(Index m) const {
  // A row of a few columns runs them one at a time (the kernels' scalar tail) faster than one padded vector: at
  // 162 203 rows and 16-wide vectors a 3-column block took 47 ms unpadded and 57 ms padded, 4 columns 58-61 both
  // ways, 5 columns 66 and 56, 27 columns 171 and 91-109 (PCG, four iterations with the AMG V-cycle).
  if (m <= vector_width_ / 4) return m;
  return (m + vector_width_ - 1) / vector_width_ * vector_width_;
}

void OpenclPcgBackend::reserve_blocks(Index n, Index m, int count) const {
  const std::size_t bytes = static_cast<std::size_t>(n * pitch_of(m)) * real_size();
  if (bytes == 0) return;
  std::vector<Block> blocks;
  for (int k = 0; k < count; ++k) blocks.push_back(make_block(n, m));  // zero-filled: every page touched once
  with_cl_errors("reserving PCG blocks on " + device_.info().name, [&] { device_.impl().queue.finish(); });
}

void OpenclPcgBackend::write_reals(Buffer& buffer, const double* values, std::size_t count) const {
  if (count == 0) return;
  with_cl_errors("uploading to " + device_.info().name,
                 [&] { morphcl::write_reals(device_.impl().queue, buffer.buffer, precision_, values, count); });
}

std::shared_ptr<OpenclPcgBackend::Buffer> OpenclPcgBackend::upload_reals(const std::vector<double>& values) const {
  auto b = allocate(values.size() * real_size());
  write_reals(*b, values.data(), values.size());
  return b;
}

void OpenclPcgBackend::upload_mask(const Mask& given, Index pitch) {
  const Mask* padded = &given;
  if (static_cast<Index>(given.size()) < pitch) {
    padded_mask_.assign(given.begin(), given.end());
    padded_mask_.resize(static_cast<std::size_t>(pitch), 0);
    padded = &padded_mask_;
  }
  const Mask& mask = *padded;
  // The writes are blocking on an in-order queue, so reusing one buffer never races an earlier kernel.
  if (mask.size() > mask_bytes_ || !mask_) {
    mask_bytes_ = std::max<std::size_t>(1, mask.size());
    mask_ = allocate(mask_bytes_);
    last_mask_.clear();
  }
  // The mask changes only when a column stops: most calls find it on the device already.
  if (mask.empty() || mask == last_mask_) return;
  with_cl_errors("uploading a mask to " + device_.info().name, [&] {
    device_.impl().queue.enqueueWriteBuffer(mask_->buffer, CL_TRUE, 0, mask.size(), mask.data());
  });
  last_mask_ = mask;
}

void OpenclPcgBackend::upload_scalars(const Columns& given, Index pitch) {
  const Columns* padded = &given;
  if (static_cast<Index>(given.size()) < pitch) {
    padded_scalars_.assign(given.begin(), given.end());
    padded_scalars_.resize(static_cast<std::size_t>(pitch), 0.0);
    padded = &padded_scalars_;
  }
  const Columns& values = *padded;
  const std::size_t bytes = values.size() * real_size();
  if (bytes > scalars_bytes_ || !scalars_) {
    scalars_bytes_ = std::max<std::size_t>(1, bytes);
    scalars_ = allocate(scalars_bytes_);
  }
  write_reals(*scalars_, values.data(), values.size());
}

OpenclPcgBackend::Matrix OpenclPcgBackend::upload_matrix(const HostMatrix& A) const {
  HostMatrix compressed = A;
  compressed.makeCompressed();
  Matrix M;
  M.rows = compressed.rows();
  M.cols = compressed.cols();
  const auto n = static_cast<std::size_t>(M.rows);
  const auto nnz = static_cast<std::size_t>(compressed.nonZeros());
  checked_int(compressed.nonZeros(), "the number of nonzeros");
  M.row_ptr = allocate((n + 1) * sizeof(int));
  M.col_idx = allocate(nnz * sizeof(int));
  with_cl_errors("uploading a matrix to " + device_.info().name, [&] {
    auto& queue = device_.impl().queue;
    queue.enqueueWriteBuffer(M.row_ptr->buffer, CL_TRUE, 0, (n + 1) * sizeof(int), compressed.outerIndexPtr());
    if (nnz > 0) queue.enqueueWriteBuffer(M.col_idx->buffer, CL_TRUE, 0, nnz * sizeof(int), compressed.innerIndexPtr());
  });
  M.values = upload_reals(std::vector<double>(compressed.valuePtr(), compressed.valuePtr() + nnz));
  M.diagonal.assign(static_cast<std::size_t>(std::min(M.rows, M.cols)), 0.0);
  const Eigen::VectorXd d = compressed.diagonal();
  for (Index i = 0; i < d.size(); ++i) M.diagonal[static_cast<std::size_t>(i)] = d(i);
  return M;
}

void OpenclPcgBackend::write_rows(const Eigen::Ref<const HostBlock>& X, const Eigen::VectorXd* row_scale,
                                  const Block& Y) const {
  const auto count = static_cast<std::size_t>(Y.rows * Y.pitch);
  if (count == 0) return;
  if (!row_scale && Y.pitch == X.cols() && X.outerStride() == X.cols()) {
    write_reals(*Y.data, X.data(), count);
    return;
  }
  // Straight into the mapped buffer, as write_reals (on a CPU device the map is the buffer itself), each row
  // scaled as it is converted and its padding zeroed.
  const auto rows_into = [&](auto* to) {
    using To = std::remove_pointer_t<decltype(to)>;
    parallel_rows(X.rows(), Y.pitch, host_threads(), [&](Index begin, Index end, int) {
      for (Index i = begin; i < end; ++i) {
        const double s = row_scale ? (*row_scale)(i) : 1.0;
        To* row = to + i * Y.pitch;
        for (Index j = 0; j < X.cols(); ++j) row[j] = static_cast<To>(s * X(i, j));
        std::fill(row + X.cols(), row + Y.pitch, To(0));
      }
    });
  };
  with_cl_errors("uploading a block to " + device_.info().name, [&] {
    auto& queue = device_.impl().queue;
    void* mapped = queue.enqueueMapBuffer(Y.data->buffer, CL_TRUE, CL_MAP_WRITE_INVALIDATE_REGION, 0,
                                          count * real_size());
    if (precision_ == Precision::f64)
      rows_into(static_cast<double*>(mapped));
    else
      rows_into(static_cast<float*>(mapped));
    queue.enqueueUnmapMemObject(Y.data->buffer, mapped);
    queue.finish();
  });
}

OpenclPcgBackend::Block OpenclPcgBackend::upload_block(const Eigen::Ref<const HostBlock>& X) const {
  Block B;
  B.rows = X.rows();
  B.cols = X.cols();
  B.pitch = pitch_of(X.cols());
  B.data = allocate(static_cast<std::size_t>(B.rows * B.pitch) * real_size());
  write_rows(X, nullptr, B);
  return B;
}

OpenclPcgBackend::Block OpenclPcgBackend::upload_block(const Eigen::Ref<const HostBlock>& X,
                                                       const Eigen::VectorXd& row_scale) const {
  if (row_scale.size() != X.rows())
    throw Error(Exit::software, "OpenclPcgBackend::upload_block: " + std::to_string(row_scale.size()) +
                                    " row scales for " + std::to_string(X.rows()) + " rows");
  Block B;
  B.rows = X.rows();
  B.cols = X.cols();
  B.pitch = pitch_of(X.cols());
  B.data = allocate(static_cast<std::size_t>(B.rows * B.pitch) * real_size());
  write_rows(X, &row_scale, B);
  return B;
}

OpenclPcgBackend::HostBlock OpenclPcgBackend::download_block(const Block& X) const {
  HostBlock out(X.rows, X.cols);
  download_into(X, out);
  return out;
}

void OpenclPcgBackend::download_into(const Block& X, Eigen::Ref<HostBlock> out) const {
  if (out.rows() != X.rows || out.cols() != X.cols)
    throw Error(Exit::software, "OpenclPcgBackend::download_into: the block is " + std::to_string(X.rows) + " by " +
                                    std::to_string(X.cols) + ", the destination " + std::to_string(out.rows()) +
                                    " by " + std::to_string(out.cols()));
  const auto count = static_cast<std::size_t>(X.rows * X.pitch);
  if (count == 0) return;
  if (X.pitch == X.cols && out.outerStride() == out.cols()) {
    with_cl_errors("downloading a block from " + device_.info().name,
                   [&] { read_reals(device_.impl().queue, X.data->buffer, precision_, out.data(), count); });
    return;
  }
  // From the mapped buffer, row by row, the padding left behind.
  const auto rows_from = [&](const auto* from) {
    parallel_rows(out.rows(), X.pitch, host_threads(), [&](Index begin, Index end, int) {
      for (Index i = begin; i < end; ++i) {
        const auto* row = from + i * X.pitch;
        for (Index j = 0; j < out.cols(); ++j) out(i, j) = static_cast<double>(row[j]);
      }
    });
  };
  with_cl_errors("downloading a block from " + device_.info().name, [&] {
    auto& queue = device_.impl().queue;
    void* mapped = queue.enqueueMapBuffer(X.data->buffer, CL_TRUE, CL_MAP_READ, 0, count * real_size());
    if (precision_ == Precision::f64)
      rows_from(static_cast<const double*>(mapped));
    else
      rows_from(static_cast<const float*>(mapped));
    queue.enqueueUnmapMemObject(X.data->buffer, mapped);
    queue.finish();
  });
}

OpenclPcgBackend::Index OpenclPcgBackend::rows(const Matrix& A) const {
  if (A.rows != A.cols)
    throw Error(Exit::data,
                "batched_pcg: A is " + std::to_string(A.rows) + " by " + std::to_string(A.cols) + ", not square");
  return A.rows;
}

OpenclPcgBackend::Block OpenclPcgBackend::scratch_block(Index n, Index m) const {
  Block B;
  B.rows = n;
  B.cols = m;
  B.pitch = pitch_of(m);
  B.data = allocate(static_cast<std::size_t>(n * B.pitch) * real_size());
  return B;
}

OpenclPcgBackend::Block OpenclPcgBackend::make_block(Index n, Index m) const {
  Block B;
  B.rows = n;
  B.cols = m;
  B.pitch = pitch_of(m);
  const std::size_t bytes = static_cast<std::size_t>(n * B.pitch) * real_size();
  B.data = allocate(bytes);
  if (bytes > 0)
    with_cl_errors("zeroing a block on " + device_.info().name, [&] {
      // Filling a byte pattern of zeros gives 0.0 in float and in double alike.
      const cl_uchar zero = 0;
      device_.impl().queue.enqueueFillBuffer(B.data->buffer, zero, 0, bytes);
    });
  return B;
}

OpenclPcgBackend::Vector OpenclPcgBackend::inverse_diagonal(const Matrix& A) const {
  Vector v;
  v.host.resize(A.diagonal.size());
  for (std::size_t i = 0; i < A.diagonal.size(); ++i) {
    const double d = A.diagonal[i];
    v.host[i] = d > 0 ? 1.0 / d : (d == 0 ? std::numeric_limits<double>::infinity() : -1.0);
  }
  v.data = upload_reals(v.host);
  return v;
}

OpenclPcgBackend::Index OpenclPcgBackend::first_bad_diagonal(const Vector& dinv) const {
  for (std::size_t i = 0; i < dinv.host.size(); ++i) {
    // In float a tiny diagonal's inverse overflows to inf on the device: judge the value the kernels will use.
    const double d = dinv.host[i];
    const double used = precision_ == Precision::f64 ? d : static_cast<double>(static_cast<float>(d));
    if (!(used > 0) || !std::isfinite(used)) return static_cast<Index>(i);
  }
  return -1;
}

namespace {

// One work-item per entry, in whole groups of kEntryGroup: prime #n still gets large work-groups.
void launch_entries(const Device& device, cl::Kernel& kernel, Eigen::Index n, Eigen::Index m, const char* name) {
  const auto entries = static_cast<std::size_t>(n * m);
  if (entries == 0) return;
  with_cl_errors(std::string("running ") + name + " on " + device.info().name, [&] {
    const std::size_t group = group_size(device.impl(), kernel, kEntryGroup);
    device.impl().queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(round_up(entries, group)),
                                             cl::NDRange(group));
  });
}

// Groups of kDotGroup work-items, each work-item summing kDotRows rows: how many groups cover `rows`.
std::size_t reduction_groups(Eigen::Index rows) {
  return (static_cast<std::size_t>(rows) + kDotGroup * kDotRows - 1) / (kDotGroup * kDotRows);
}

// Launches `kernel` (its other arguments set) over reduction_groups(rows) groups with `partial` (at least groups by
// pitch reals) as argument `partial_arg`, and adds the groups' sums into out: #cols, 0 for the inactive columns.
void reduce_columns(const Device& device, Precision precision, cl::Kernel& kernel, cl_uint partial_arg,
                    OpenclPcgBackend::Buffer& partial, Eigen::Index rows, Eigen::Index cols, Eigen::Index pitch,
                    const OpenclPcgBackend::Mask& active, OpenclPcgBackend::Columns& out) {
  const auto m = static_cast<std::size_t>(cols), stride = static_cast<std::size_t>(pitch);
  out.assign(m, 0.0);
  if (rows == 0 || cols == 0) return;
  const std::size_t groups = reduction_groups(rows);
  const std::size_t n_partial = groups * stride;
  with_cl_errors("running a column reduction on " + device.info().name, [&] {
    kernel.setArg(partial_arg, partial.buffer);
    auto& queue = device.impl().queue;
    queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(groups * kDotGroup), cl::NDRange(kDotGroup));
    // The groups' sums are added on the host in double, in group order: the same result on every run.
    const auto add = [&](const auto& sums) {
      for (std::size_t g = 0; g < groups; ++g)
        for (std::size_t j = 0; j < m; ++j)
          if (active[j]) out[j] += static_cast<double>(sums[g * stride + j]);
    };
    if (precision == Precision::f64) {
      std::vector<double> sums(n_partial);
      queue.enqueueReadBuffer(partial.buffer, CL_TRUE, 0, n_partial * sizeof(double), sums.data());
      add(sums);
    } else {
      std::vector<float> sums(n_partial);
      queue.enqueueReadBuffer(partial.buffer, CL_TRUE, 0, n_partial * sizeof(float), sums.data());
      add(sums);
    }
  });
}

// Sets a kernel's arguments in order; a failure names the kernel.
template <class... Args>
void set_args(cl::Kernel& kernel, const char* name, const Args&... args) {
  with_cl_errors(std::string("setting ") + name + "' arguments", [&] {
    cl_uint index = 0;
    (kernel.setArg(index++, args), ...);
  });
}

// The rows layout's slabs: enough work-items for every core several times over, at least 16 rows each.
struct Slabs {
  std::size_t items = 0;
  int rows_per_item = 0;
};

Slabs slabs(const Device& device, Eigen::Index rows) {
  const auto n = static_cast<std::size_t>(rows);
  const std::size_t wanted = std::max<std::size_t>(1, 16 * std::max(1u, device.info().compute_units));
  const std::size_t items = std::max<std::size_t>(1, std::min(wanted, (n + 15) / 16));
  const auto per = static_cast<int>((n + items - 1) / items);
  return {per > 0 ? (n + per - 1) / per : 1, std::max(per, 1)};
}

// Launches a rows-layout kernel whose arguments are set but the partial sums' (argument `partial_arg`, when
// `sums` > 0), then adds the slabs' sums into out[s][j] for the active columns (the kernel writes `sums` rows of
// #pitch per slab), in slab order, in double: the same result on every run.
void run_rows(const Device& device, Precision precision, cl::Kernel& kernel, const char* name, const Slabs& plan,
              Eigen::Index cols, Eigen::Index pitch, cl_uint partial_arg, OpenclPcgBackend::Buffer* partial,
              const std::vector<OpenclPcgBackend::Columns*>& out, const OpenclPcgBackend::Mask& active) {
  const auto m = static_cast<std::size_t>(cols), p = static_cast<std::size_t>(pitch);
  for (auto* o : out) o->assign(m, 0.0);
  if (plan.rows_per_item == 0 || cols == 0) return;
  with_cl_errors(std::string("running ") + name + " on " + device.info().name, [&] {
    auto& queue = device.impl().queue;
    if (partial) kernel.setArg(partial_arg, partial->buffer);
    // One work-item per work-group: each runs its slab as written, with its own vectors. Left to choose, PoCL 3.1
    // picks larger groups and vectorises across work-items, which made the products 1.8x slower here.
    queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(plan.items), cl::NDRange(1));
    if (out.empty()) return;
    const std::size_t stride = out.size() * p, count = plan.items * stride;
    const auto add = [&](const auto& values) {
      for (std::size_t g = 0; g < plan.items; ++g)
        for (std::size_t s = 0; s < out.size(); ++s)
          for (std::size_t j = 0; j < m; ++j)
            if (active[j]) (*out[s])[j] += static_cast<double>(values[g * stride + s * p + j]);
    };
    if (precision == Precision::f64) {
      std::vector<double> values(count);
      queue.enqueueReadBuffer(partial->buffer, CL_TRUE, 0, count * sizeof(double), values.data());
      add(values);
    } else {
      std::vector<float> values(count);
      queue.enqueueReadBuffer(partial->buffer, CL_TRUE, 0, count * sizeof(float), values.data());
      add(values);
    }
  });
}

}  // namespace

void OpenclPcgBackend::spmm_dots(const Matrix& A, const Block& P, Block& Q, Columns& pq, const Mask& active) {
  if (layout_ == Layout::entries) {
    spmm(A, P, Q, active);
    dots(P, Q, pq, active);
    return;
  }
  const auto [n, m] = block_dims(P, Q, "spmm_dots");
  upload_mask(active, m);
  const Slabs plan = slabs(device_, P.rows);
  auto& partial = partial_buffer(plan.items * static_cast<std::size_t>(m) * real_size());
  auto& k = kernels_->rows_spmm_dots;
  set_args(k, "cg_rows_spmm_dots", n, m, plan.rows_per_item, A.row_ptr->buffer, A.col_idx->buffer, A.values->buffer,
           P.data->buffer, Q.data->buffer, mask_->buffer);
  run_rows(device_, precision_, k, "cg_rows_spmm_dots", plan, P.cols, P.pitch, 9, &partial, {&pq}, active);
}

void OpenclPcgBackend::update_precondition(const Columns& alpha, const Block& P, const Block& Q, Block& X, Block& R,
                                           const Vector& dinv, Columns& rr, Columns& rz, const Mask& active) {
  check_same_shape(P, Q, "update_precondition");
  check_same_shape(P, X, "update_precondition");
  const auto [n, m] = block_dims(P, R, "update_precondition");
  upload_mask(active, m);
  upload_scalars(alpha, m);
  if (layout_ == Layout::entries) {
    auto& k = kernels_->update_precondition;
    set_args(k, "cg_update_precondition_columns", n, m, scalars_->buffer, P.data->buffer, Q.data->buffer,
             X.data->buffer, R.data->buffer, dinv.data->buffer, mask_->buffer);
    const std::size_t groups = reduction_groups(P.rows);
    auto& partial = partial_buffer(groups * 2 * static_cast<std::size_t>(m) * real_size());
    // The kernel interleaves rr and rz per group: reduce 2m columns with both halves' masks, then split.
    Mask both(active);
    both.insert(both.end(), active.begin(), active.end());
    Columns sums;
    reduce_columns(device_, precision_, k, 9, partial, P.rows, 2 * P.cols, 2 * P.pitch, both, sums);
    rr.assign(sums.begin(), sums.begin() + m);
    rz.assign(sums.begin() + m, sums.end());
    return;
  }
  const Slabs plan = slabs(device_, P.rows);
  auto& partial = partial_buffer(plan.items * 2 * static_cast<std::size_t>(m) * real_size());
  auto& k = kernels_->rows_update_precondition;
  set_args(k, "cg_rows_update_precondition", n, m, plan.rows_per_item, scalars_->buffer, P.data->buffer,
           Q.data->buffer, X.data->buffer, R.data->buffer, dinv.data->buffer, mask_->buffer);
  run_rows(device_, precision_, k, "cg_rows_update_precondition", plan, P.cols, P.pitch, 10, &partial, {&rr, &rz},
           active);
}

void OpenclPcgBackend::precondition_xpay(const Vector& dinv, const Block& R, const Columns& beta, Block& P,
                                         const Mask& active) {
  const auto [n, m] = block_dims(R, P, "precondition_xpay");
  upload_mask(active, m);
  upload_scalars(beta, m);
  if (layout_ == Layout::entries) {
    auto& k = kernels_->precondition_xpay;
    set_args(k, "cg_precondition_xpay_columns", n, m, dinv.data->buffer, R.data->buffer, scalars_->buffer,
             P.data->buffer, mask_->buffer);
    launch_entries(device_, k, R.rows, R.pitch, "cg_precondition_xpay_columns");
    return;
  }
  const Slabs plan = slabs(device_, R.rows);
  auto& k = kernels_->rows_precondition_xpay;
  set_args(k, "cg_rows_precondition_xpay", n, m, plan.rows_per_item, dinv.data->buffer, R.data->buffer,
           scalars_->buffer, P.data->buffer, mask_->buffer);
  run_rows(device_, precision_, k, "cg_rows_precondition_xpay", plan, R.cols, R.pitch, 0, nullptr, {}, active);
}

void OpenclPcgBackend::spmm(const Matrix& A, const Block& X, Block& Y, const Mask& active) {
  if (layout_ == Layout::rows) {
    Columns ignored;
    spmm_dots(A, X, Y, ignored, active);
    return;
  }
  block_dims(X, Y, "spmm");
  csr_columns(kCsrProduct, A, X, nullptr, nullptr, Y, active, "spmm");
}

void OpenclPcgBackend::residual(const Matrix& A, const Block& B, const Block& X, Block& R) {
  residual_columns(A, B, X, R, Mask(static_cast<std::size_t>(X.cols), 1));
}

void OpenclPcgBackend::dots(const Block& X, const Block& Y, Columns& out, const Mask& active) {
  const auto [n, m] = block_dims(X, Y, "dots");
  upload_mask(active, m);
  if (layout_ == Layout::rows) {
    const Slabs plan = slabs(device_, X.rows);
    auto& partial = partial_buffer(plan.items * static_cast<std::size_t>(m) * real_size());
    auto& k = kernels_->rows_dots;
    set_args(k, "cg_rows_dots", n, m, plan.rows_per_item, X.data->buffer, Y.data->buffer, mask_->buffer);
    run_rows(device_, precision_, k, "cg_rows_dots", plan, X.cols, X.pitch, 6, &partial, {&out}, active);
    return;
  }
  auto& k = kernels_->dot;
  set_args(k, "cg_dot_columns", n, m, X.data->buffer, Y.data->buffer, mask_->buffer);
  auto& partial = partial_buffer(reduction_groups(X.rows) * static_cast<std::size_t>(X.pitch) * real_size());
  reduce_columns(device_, precision_, k, 5, partial, X.rows, X.cols, X.pitch, active, out);
}

void OpenclPcgBackend::update_solution(const Columns& alpha, const Block& P, const Block& Q, Block& X, Block& R,
                                       Columns& rr, const Mask& active) {
  check_same_shape(P, Q, "update_solution");
  check_same_shape(P, X, "update_solution");
  const auto [n, m] = block_dims(P, R, "update_solution");
  upload_mask(active, m);
  upload_scalars(alpha, m);
  if (layout_ == Layout::rows) {
    const Slabs plan = slabs(device_, P.rows);
    auto& partial = partial_buffer(plan.items * static_cast<std::size_t>(m) * real_size());
    auto& k = kernels_->rows_update;
    set_args(k, "cg_rows_update", n, m, plan.rows_per_item, scalars_->buffer, P.data->buffer, Q.data->buffer,
             X.data->buffer, R.data->buffer, mask_->buffer);
    run_rows(device_, precision_, k, "cg_rows_update", plan, P.cols, P.pitch, 9, &partial, {&rr}, active);
    return;
  }
  auto& k = kernels_->update;
  set_args(k, "cg_update_columns",
           n, m, scalars_->buffer, P.data->buffer, Q.data->buffer, X.data->buffer, R.data->buffer, mask_->buffer);
  auto& partial = partial_buffer(reduction_groups(P.rows) * static_cast<std::size_t>(P.pitch) * real_size());
  reduce_columns(device_, precision_, k, 8, partial, P.rows, P.cols, P.pitch, active, rr);
}

void OpenclPcgBackend::precondition_dots(const Vector& dinv, const Block& R, Block& Z, Columns& rz,
                                         const Mask& active) {
  const auto [n, m] = block_dims(R, Z, "precondition_dots");
  upload_mask(active, m);
  auto& k = kernels_->precondition;
  set_args(k, "cg_precondition_columns", n, m, dinv.data->buffer, R.data->buffer, Z.data->buffer, mask_->buffer);
  auto& partial = partial_buffer(reduction_groups(R.rows) * static_cast<std::size_t>(R.pitch) * real_size());
  reduce_columns(device_, precision_, k, 6, partial, R.rows, R.cols, R.pitch, active, rz);
}

OpenclPcgBackend::Buffer& OpenclPcgBackend::partial_buffer(std::size_t bytes) {
  if (bytes > partial_bytes_ || !partial_) {
    partial_bytes_ = std::max<std::size_t>(1, bytes);
    partial_ = allocate(partial_bytes_);
  }
  return *partial_;
}

void OpenclPcgBackend::axpy_columns(const Columns& alpha, const Block& X, Block& Y, const Mask& active) {
  const auto [n, m] = block_dims(X, Y, "axpy_columns");
  upload_mask(active, m);
  upload_scalars(alpha, m);
  auto& k = kernels_->axpy;
  set_args(k, "cg_axpy_columns", n, m, scalars_->buffer, X.data->buffer, Y.data->buffer, mask_->buffer);
  launch_entries(device_, k, X.rows, X.pitch, "cg_axpy_columns");
}

void OpenclPcgBackend::rows_scale(int mode, const Block& X, const Buffer& scale, Block& Y, const Mask& active) {
  const Slabs plan = slabs(device_, X.rows);
  auto& k = kernels_->rows_scale;
  set_args(k, "cg_rows_scale", static_cast<int>(X.rows), static_cast<int>(X.pitch), plan.rows_per_item, mode,
           X.data->buffer, scale.buffer, scale.buffer, Y.data->buffer, mask_->buffer);
  run_rows(device_, precision_, k, "cg_rows_scale", plan, X.cols, X.pitch, 0, nullptr, {}, active);
}

void OpenclPcgBackend::xpay_columns(const Block& X, const Columns& beta, Block& Y, const Mask& active) {
  const auto [n, m] = block_dims(X, Y, "xpay_columns");
  upload_mask(active, m);
  upload_scalars(beta, m);
  if (layout_ == Layout::rows) {
    rows_scale(0, X, *scalars_, Y, active);
    return;
  }
  auto& k = kernels_->xpay;
  set_args(k, "cg_xpay_columns", n, m, X.data->buffer, scalars_->buffer, Y.data->buffer, mask_->buffer);
  launch_entries(device_, k, X.rows, X.pitch, "cg_xpay_columns");
}

void OpenclPcgBackend::apply_jacobi(const Vector& dinv, const Block& R, Block& Z, const Mask& active) {
  const auto [n, m] = block_dims(R, Z, "apply_jacobi");
  upload_mask(active, m);
  if (layout_ == Layout::rows) {
    rows_scale(1, R, *dinv.data, Z, active);
    return;
  }
  auto& k = kernels_->jacobi;
  set_args(k, "cg_jacobi_columns", n, m, dinv.data->buffer, R.data->buffer, Z.data->buffer, mask_->buffer);
  launch_entries(device_, k, R.rows, R.pitch, "cg_jacobi_columns");
}

void OpenclPcgBackend::copy_columns(const Block& X, Block& Y, const Mask& active) {
  const auto [n, m] = block_dims(X, Y, "copy_columns");
  upload_mask(active, m);
  if (layout_ == Layout::rows) {
    // The rows kernel's copy: ten copies of 162 203 by 48 floats took 85 ms with the entries kernel (an index
    // division per value), 33 ms with this one.
    rows_scale(2, X, *mask_, Y, active);
    return;
  }
  auto& k = kernels_->copy;
  set_args(k, "cg_copy_columns", n, m, X.data->buffer, Y.data->buffer, mask_->buffer);
  launch_entries(device_, k, X.rows, X.pitch, "cg_copy_columns");
}

void OpenclPcgBackend::zero_columns(Block& X, const Mask& which) {
  const int n = checked_int(X.rows, "rows"), m = checked_int(X.pitch, "columns");
  checked_int(X.rows * X.pitch, "entries");
  upload_mask(which, m);
  auto& k = kernels_->zero;
  set_args(k, "cg_zero_columns", n, m, X.data->buffer, mask_->buffer);
  launch_entries(device_, k, X.rows, X.pitch, "cg_zero_columns");
}

OpenclPcgBackend::Vector OpenclPcgBackend::upload_vector(const std::vector<double>& v) const {
  Vector out;
  out.host = v;
  out.data = upload_reals(v);
  return out;
}

void OpenclPcgBackend::write_block(const HostBlock& X, Block& Y) const {
  if (X.rows() != Y.rows || X.cols() != Y.cols)
    throw Error(Exit::software, "OpenclPcgBackend::write_block: " + std::to_string(X.rows()) + " by " +
                                    std::to_string(X.cols()) + " into " + std::to_string(Y.rows) + " by " +
                                    std::to_string(Y.cols));
  write_rows(X, nullptr, Y);
}

namespace {

// Checks Y = f(A X, B) for a CSR product: X has A's columns as rows, Y (and B) A's rows, all the same columns;
// returns (rows, pitch) of Y, which fit the kernels' int indices.
std::pair<int, int> csr_dims(const OpenclPcgBackend::Matrix& A, const OpenclPcgBackend::Block& X,
                             const OpenclPcgBackend::Block* B, const OpenclPcgBackend::Block& Y, const char* op) {
  if (X.rows != A.cols || Y.rows != A.rows || X.cols != Y.cols || X.pitch != Y.pitch ||
      (B && (B->rows != Y.rows || B->cols != Y.cols || B->pitch != Y.pitch)))
    throw Error(Exit::software, std::string("OpenclPcgBackend::") + op + ": A is " + std::to_string(A.rows) +
                                    " by " + std::to_string(A.cols) + ", X " + std::to_string(X.rows) + " by " +
                                    std::to_string(X.cols) + ", Y " + std::to_string(Y.rows) + " by " +
                                    std::to_string(Y.cols));
  const int n = checked_int(Y.rows, "rows"), m = checked_int(Y.pitch, "columns");
  checked_int(Y.rows * Y.pitch, "entries");
  checked_int(X.rows * X.pitch, "entries");
  return {n, m};
}

}  // namespace

void OpenclPcgBackend::csr_columns(int mode, const Matrix& A, const Block& X, const Block* B, const Vector* w,
                                   Block& Y, const Mask& active, const char* op) {
  const auto [n, m] = csr_dims(A, X, B, Y, op);
  if (n == 0 || m == 0) return;
  upload_mask(active, m);
  // Modes that do not read B or w get another buffer in their place: the kernel never touches it.
  const cl::Buffer& b = B ? B->data->buffer : X.data->buffer;
  const cl::Buffer& wv = w ? w->data->buffer : A.values->buffer;
  if (layout_ == Layout::entries) {
    auto& k = kernels_->csr;
    set_args(k, "cg_csr_columns", n, m, mode, A.row_ptr->buffer, A.col_idx->buffer, A.values->buffer,
             X.data->buffer, b, wv, Y.data->buffer, mask_->buffer);
    launch_entries(device_, k, Y.rows, Y.pitch, "cg_csr_columns");
    return;
  }
  const Slabs plan = slabs(device_, Y.rows);
  auto& k = kernels_->rows_csr;
  set_args(k, "cg_rows_csr", n, m, plan.rows_per_item, mode, A.row_ptr->buffer, A.col_idx->buffer,
           A.values->buffer, X.data->buffer, b, wv, Y.data->buffer, mask_->buffer);
  run_rows(device_, precision_, k, op, plan, Y.cols, Y.pitch, 0, nullptr, {}, active);
}

void OpenclPcgBackend::residual_columns(const Matrix& A, const Block& B, const Block& X, Block& R,
                                        const Mask& active) {
  csr_columns(kCsrResidual, A, X, &B, nullptr, R, active, "residual_columns");
}

void OpenclPcgBackend::jacobi_sweep(const Matrix& A, const Vector& w, const Block& B, const Block& X, Block& Y,
                                    const Mask& active) {
  if (X.data == Y.data) throw Error(Exit::software, "OpenclPcgBackend::jacobi_sweep: X and Y are the same block");
  csr_columns(kCsrSweep, A, X, &B, &w, Y, active, "jacobi_sweep");
}

void OpenclPcgBackend::restrict_columns(const Matrix& R, const Block& X, Block& Y, const Mask& active) {
  csr_columns(kCsrProduct, R, X, nullptr, nullptr, Y, active, "restrict_columns");
}

void OpenclPcgBackend::prolong_add(const Matrix& P, const Block& Xc, Block& X, const Mask& active) {
  csr_columns(kCsrAdd, P, Xc, nullptr, nullptr, X, active, "prolong_add");
}

void OpenclPcgBackend::jacobi_residual(const Matrix& A, const Vector& w, const Block& B, Block& R,
                                       const Mask& active) {
  if (B.data == R.data) throw Error(Exit::software, "OpenclPcgBackend::jacobi_residual: B and R are the same block");
  csr_columns(kCsrJacobiResidual, A, B, &B, &w, R, active, "jacobi_residual");
}

void OpenclPcgBackend::prolong_jacobi(const Matrix& P, const Block& Xc, const Vector& w, const Block& B, Block& X,
                                      const Mask& active) {
  csr_columns(kCsrJacobiAdd, P, Xc, &B, &w, X, active, "prolong_jacobi");
}

void OpenclPcgBackend::jacobi_sweep_dots(const Matrix& A, const Vector& w, const Block& B, const Block& X, Block& Y,
                                         Columns& by, const Mask& active) {
  if (layout_ == Layout::entries) {
    jacobi_sweep(A, w, B, X, Y, active);
    dots(B, Y, by, active);
    return;
  }
  if (X.data == Y.data) throw Error(Exit::software, "OpenclPcgBackend::jacobi_sweep_dots: X and Y are the same block");
  const auto [n, m] = csr_dims(A, X, &B, Y, "jacobi_sweep_dots");
  if (n == 0 || m == 0) {
    by.assign(static_cast<std::size_t>(Y.cols), 0.0);
    return;
  }
  upload_mask(active, m);
  const Slabs plan = slabs(device_, Y.rows);
  auto& partial = partial_buffer(plan.items * static_cast<std::size_t>(m) * real_size());
  auto& k = kernels_->rows_sweep_dots;
  set_args(k, "cg_rows_sweep_dots", n, m, plan.rows_per_item, A.row_ptr->buffer, A.col_idx->buffer,
           A.values->buffer, X.data->buffer, B.data->buffer, w.data->buffer, Y.data->buffer, mask_->buffer);
  run_rows(device_, precision_, k, "cg_rows_sweep_dots", plan, Y.cols, Y.pitch, 11, &partial, {&by}, active);
}


// ---- Blocks kept in double on the device ----

namespace {

void require_double(Precision precision, const char* op) {
  if (precision != Precision::f64)
    throw Error(Exit::software, std::string("OpenclPcgBackend::") + op + ": a double backend's operation");
}

void check_pitch(Eigen::Index pitch, Eigen::Index cols, const char* op) {
  if (pitch < cols)
    throw Error(Exit::software, std::string("OpenclPcgBackend::") + op + ": rows of " + std::to_string(pitch) +
                                    " values for " + std::to_string(cols) + " columns");
}

}  // namespace

void OpenclPcgBackend::import_block(const Buffer& x, Precision from, Index x_pitch, const Vector* scale, Block& Y) {
  require_double(precision_, "import_block");
  check_pitch(x_pitch, Y.cols, "import_block");
  auto& k = from == Precision::f64 ? kernels_->convert_double_double : kernels_->convert_float_double;
  const int n = checked_int(Y.rows, "rows");
  checked_int(Y.rows * std::max(Y.pitch, x_pitch), "entries");
  set_args(k, "cg_convert_*_double", n, checked_int(Y.cols, "columns"), checked_int(x_pitch, "columns"), x.buffer,
           scale ? 1 : 0, scale ? scale->data->buffer : x.buffer, checked_int(Y.pitch, "columns"), Y.data->buffer);
  launch_entries(device_, k, Y.rows, Y.pitch, "cg_convert_*_double");
}

void OpenclPcgBackend::export_block(const Block& X, const Vector* scale, Precision to, const Buffer& y,
                                    Index y_pitch) {
  require_double(precision_, "export_block");
  check_pitch(y_pitch, X.cols, "export_block");
  auto& k = to == Precision::f64 ? kernels_->convert_double_double : kernels_->convert_double_float;
  const int n = checked_int(X.rows, "rows");
  checked_int(X.rows * std::max(X.pitch, y_pitch), "entries");
  set_args(k, "cg_convert_double_*", n, checked_int(X.cols, "columns"), checked_int(X.pitch, "columns"),
           X.data->buffer, scale ? 1 : 0, scale ? scale->data->buffer : X.data->buffer,
           checked_int(y_pitch, "columns"), y.buffer);
  launch_entries(device_, k, X.rows, y_pitch, "cg_convert_double_*");
}

void OpenclPcgBackend::add_scaled(const Buffer& d, Precision from, Index d_pitch, const Vector* scale, Block& dX,
                                  Block& X) {
  require_double(precision_, "add_scaled");
  check_same_shape(dX, X, "add_scaled");
  check_pitch(d_pitch, X.cols, "add_scaled");
  auto& k = from == Precision::f64 ? kernels_->add_scaled_double : kernels_->add_scaled_float;
  const int n = checked_int(X.rows, "rows");
  checked_int(X.rows * std::max(X.pitch, d_pitch), "entries");
  set_args(k, "cg_add_scaled_*", n, checked_int(X.cols, "columns"), checked_int(d_pitch, "columns"), d.buffer,
           scale ? 1 : 0, scale ? scale->data->buffer : d.buffer, checked_int(X.pitch, "columns"), dX.data->buffer,
           X.data->buffer);
  launch_entries(device_, k, X.rows, X.pitch, "cg_add_scaled_*");
}

Eigen::MatrixXd OpenclPcgBackend::basis_coefficients(const Buffer& W, const Buffer& V, Index k, const Block& B,
                                                     const Block& X) {
  require_double(precision_, "basis_coefficients");
  check_same_shape(B, X, "basis_coefficients");
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(k, B.cols);
  if (k == 0 || B.cols == 0 || B.rows == 0) return C;
  // Chunks of rows, enough work-items to fill the device; the chunks' sums are added on the device in chunk order.
  constexpr Index kChunkRows = 512;
  const Index chunks = (B.rows + kChunkRows - 1) / kChunkRows;
  const Index outputs = k * B.cols;
  const int n = checked_int(B.rows, "rows"), m = checked_int(B.cols, "columns");
  checked_int(chunks * outputs, "partial sums");
  checked_int(B.rows * B.pitch, "entries");
  auto& partial = partial_buffer(static_cast<std::size_t>(chunks * outputs) * sizeof(double));
  const auto sums = allocate(static_cast<std::size_t>(outputs) * sizeof(double));
  // C is row-major on the device: the k by #m sums.
  std::vector<double> values(static_cast<std::size_t>(outputs));
  auto& p = kernels_->basis_partials;
  set_args(p, "cg_basis_partials", n, m, checked_int(B.pitch, "columns"), checked_int(k, "vectors"),
           checked_int(kChunkRows, "rows"), checked_int(chunks, "chunks"), W.buffer, V.buffer, B.data->buffer,
           X.data->buffer, partial.buffer);
  launch_entries(device_, p, chunks * k, B.cols, "cg_basis_partials");
  auto& s = kernels_->basis_sum;
  set_args(s, "cg_basis_sum", m, checked_int(k, "vectors"), checked_int(chunks, "chunks"), partial.buffer,
           sums->buffer);
  launch_entries(device_, s, k, B.cols, "cg_basis_sum");
  with_cl_errors("reading the projection's coefficients from " + device_.info().name, [&] {
    device_.impl().queue.enqueueReadBuffer(sums->buffer, CL_TRUE, 0, values.size() * sizeof(double),
                                           values.data());
  });
  for (Index a = 0; a < k; ++a)
    for (Index j = 0; j < B.cols; ++j) C(a, j) = values[static_cast<std::size_t>(a * B.cols + j)];
  return C;
}

void OpenclPcgBackend::basis_add(const Buffer& W, const Eigen::MatrixXd& C, Block& X) {
  require_double(precision_, "basis_add");
  if (C.cols() != X.cols)
    throw Error(Exit::software, "OpenclPcgBackend::basis_add: " + std::to_string(C.cols()) + " coefficients for " +
                                    std::to_string(X.cols) + " columns");
  if (C.rows() == 0 || X.cols == 0 || X.rows == 0) return;
  const int n = checked_int(X.rows, "rows");
  checked_int(X.rows * X.pitch, "entries");
  // C row-major, as the kernel reads it.
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows = C;
  const std::vector<double> values(rows.data(), rows.data() + rows.size());
  const auto c = upload_reals(values);
  auto& k = kernels_->basis_add;
  set_args(k, "cg_basis_add", n, checked_int(X.cols, "columns"), checked_int(X.pitch, "columns"),
           checked_int(C.rows(), "vectors"), W.buffer, c->buffer, X.data->buffer);
  launch_entries(device_, k, X.rows, X.pitch, "cg_basis_add");
}

void OpenclPcgBackend::basis_times(const Matrix& A, const Buffer& W, Index first, Index count, const Buffer& V) {
  require_double(precision_, "basis_times");
  if (A.rows != A.cols) throw Error(Exit::software, "OpenclPcgBackend::basis_times: the matrix is not square");
  if (count <= 0 || A.rows == 0) return;
  checked_int(A.rows * (first + count), "basis entries");
  auto& k = kernels_->basis_times;
  set_args(k, "cg_basis_times", checked_int(A.rows, "rows"), checked_int(first, "columns"),
           checked_int(count, "columns"), A.row_ptr->buffer, A.col_idx->buffer, A.values->buffer, W.buffer,
           V.buffer);
  launch_entries(device_, k, A.rows, count, "cg_basis_times");
}

}  // namespace morphcl
