#pragma once
// The OpenCL backend of batched_pcg (solvers/morphcl/batched_pcg.hpp): A in CSR and the #n by #m blocks live in
// device buffers; the per-column scalars and masks stay on the host and go up as small buffers per call.
// The OpenCL headers stay out of this file, as in device.hpp: the buffers hide behind an opaque handle.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "morphcl/runtime/device.hpp"
#include "morphcl/frames.hpp"

namespace morphcl {

/// A buffer of a device's pool (defined in runtime/cl_runtime.hpp).
struct PooledBuffer;

class OpenclPcgBackend {
 public:
  /// One device buffer, from the device's pool of free buffers (Device::kept_bytes).
  using Buffer = PooledBuffer;

  using Index = Eigen::Index;
  using Columns = std::vector<double>;
  using Mask = std::vector<unsigned char>;
  using HostMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;
  using HostBlock = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  /// #n by #n in CSR on the device, in the backend's precision; the diagonal is kept on the host too.
  struct Matrix {
    Index rows = 0, cols = 0;
    std::shared_ptr<Buffer> row_ptr, col_idx, values;
    std::vector<double> diagonal;
  };
  /// #n by #m row-major on the device, each row `pitch` values apart. Copies share the buffer (the solver only
  /// moves and assigns them).
  struct Block {
    Index rows = 0, cols = 0;
    /// Values stored per row: in the rows layout #m rounded up to whole vectors of the kernels (every kernel treats
    /// the padding as inactive columns), so that no row ends in a scalar tail, unless #m is at most a quarter of a
    /// vector; #m otherwise.
    Index pitch = 0;
    std::shared_ptr<Buffer> data;
  };
  /// #n inverse diagonal: on the device for the kernels, on the host for first_bad_diagonal.
  struct Vector {
    std::vector<double> host;
    std::shared_ptr<Buffer> data;
  };

  /// How work-items map to a block's entries. rows: a work-item per slab of consecutive rows, every column, read and
  /// written as 64-byte vectors front to back with no barriers (CPU devices: each core streams through memory);
  /// entries: a work-item per entry, reductions by work-groups (GPUs: neighbouring work-items touch neighbouring
  /// values). automatic: rows on CPU devices, entries elsewhere.
  enum class Layout { automatic, rows, entries };

  /// Works in `precision` on `device`; Error(unavailable) for f64 on a device without fp64. automatic takes
  /// $MORPHCL_PCG_LAYOUT (rows or entries) where it is set: the GPUs' layout runs on a CPU device, and the reverse.
  OpenclPcgBackend(const Device& device, Precision precision, Layout layout = Layout::automatic);
  /// $MORPHCL_PCG_LAYOUT's layout (automatic where unset); Error(usage) for a value other than rows or entries.
  static Layout layout_named_by_environment();
  /// Works in double where the device has fp64, in float otherwise.
  explicit OpenclPcgBackend(const Device& device);

  Precision precision() const { return precision_; }
  /// rows or entries (never automatic).
  Layout layout() const { return layout_; }
  /// "double" or "float".
  std::string precision_name() const { return precision_ == Precision::f64 ? "double" : "float"; }

  /// A (rows need not be sorted: Eigen keeps each compressed row's indices in order) in CSR on the device.
  Matrix upload_matrix(const HostMatrix& A) const;
  Block upload_block(const Eigen::Ref<const HostBlock>& X) const;
  /// diag(row_scale) X on the device, scaled as it is converted (no host block of its own).
  Block upload_block(const Eigen::Ref<const HostBlock>& X, const Eigen::VectorXd& row_scale) const;
  HostBlock download_block(const Block& X) const;
  /// X into `out`, which has X's shape, with no new host memory.
  void download_into(const Block& X, Eigen::Ref<HostBlock> out) const;
  /// Makes `count` blocks of #n by #m and frees them: the blocks a solve makes later, up to that size, reuse their
  /// buffers (freed buffers stay in the device's pool, up to a quarter of its memory, for every later solve on the
  /// device), whose pages are then touched already.
  void reserve_blocks(Index n, Index m, int count) const;
  /// The values stored per row of a block of m columns (Block::pitch).
  Index pitch_of(Index m) const;

  Index rows(const Matrix& A) const;
  Index rows(const Block& X) const { return X.rows; }
  Index cols(const Block& X) const { return X.cols; }
  Block make_block(Index n, Index m) const;
  /// A block whose values are unspecified (a recycled buffer as it was): for blocks that are written before they
  /// are read, which then cost no fill (a pass over the block each).
  Block scratch_block(Index n, Index m) const;
  Vector inverse_diagonal(const Matrix& A) const;
  Index first_bad_diagonal(const Vector& dinv) const;

  void spmm(const Matrix& A, const Block& X, Block& Y, const Mask& active);
  void residual(const Matrix& A, const Block& B, const Block& X, Block& R);
  void dots(const Block& X, const Block& Y, Columns& out, const Mask& active);
  void axpy_columns(const Columns& alpha, const Block& X, Block& Y, const Mask& active);
  void xpay_columns(const Block& X, const Columns& beta, Block& Y, const Mask& active);
  void apply_jacobi(const Vector& dinv, const Block& R, Block& Z, const Mask& active);
  void copy_columns(const Block& X, Block& Y, const Mask& active);
  void zero_columns(Block& X, const Mask& which);

  /// Fused: X_j += alpha_j P_j, R_j -= alpha_j Q_j, rr_j = R_jᵀ R_j in one kernel.
  void update_solution(const Columns& alpha, const Block& P, const Block& Q, Block& X, Block& R, Columns& rr,
                       const Mask& active);
  /// Fused: Z_j = dinv ∘ R_j, rz_j = R_jᵀ Z_j in one kernel.
  void precondition_dots(const Vector& dinv, const Block& R, Block& Z, Columns& rz, const Mask& active);
  /// Fused: Q_j = A P_j and pq_j = P_jᵀ Q_j (one kernel in the rows layout).
  void spmm_dots(const Matrix& A, const Block& P, Block& Q, Columns& pq, const Mask& active);
  /// Fused Jacobi step without a Z block: X_j += alpha_j P_j, R_j -= alpha_j Q_j, rr_j = R_jᵀ R_j and
  /// rz_j = R_jᵀ (dinv ∘ R_j) in one kernel.
  void update_precondition(const Columns& alpha, const Block& P, const Block& Q, Block& X, Block& R,
                           const Vector& dinv, Columns& rr, Columns& rz, const Mask& active);
  /// Fused: P_j = dinv ∘ R_j + beta_j P_j in one kernel.
  void precondition_xpay(const Vector& dinv, const Block& R, const Columns& beta, Block& P, const Mask& active);

  // ---- The operations of the multigrid cycle (solvers/morphcl/amg.hpp), one kernel each ----

  /// A per-row scale in the device precision.
  Vector upload_vector(const std::vector<double>& v) const;
  /// X into Y (same shape), converted to the device precision.
  void write_block(const HostBlock& X, Block& Y) const;
  /// R_j = B_j - A X_j.
  void residual_columns(const Matrix& A, const Block& B, const Block& X, Block& R, const Mask& active);
  /// Y_j = X_j + w ∘ (B_j - A X_j) (Y must not be X).
  void jacobi_sweep(const Matrix& A, const Vector& w, const Block& B, const Block& X, Block& Y, const Mask& active);
  /// Y_j = R X_j, R rectangular.
  void restrict_columns(const Matrix& R, const Block& X, Block& Y, const Mask& active);
  /// X_j += P Xc_j, P rectangular.
  void prolong_add(const Matrix& P, const Block& Xc, Block& X, const Mask& active);
  /// R_j = B_j - A (w ∘ B_j): the residual of a Jacobi sweep from zero.
  void jacobi_residual(const Matrix& A, const Vector& w, const Block& B, Block& R, const Mask& active);
  /// X_j = w ∘ B_j + P Xc_j, P rectangular.
  void prolong_jacobi(const Matrix& P, const Block& Xc, const Vector& w, const Block& B, Block& X,
                      const Mask& active);
  /// jacobi_sweep, and by_j = B_jᵀ Y_j (one pass in the rows layout).
  void jacobi_sweep_dots(const Matrix& A, const Vector& w, const Block& B, const Block& X, Block& Y, Columns& by,
                         const Mask& active);

  // ---- Blocks kept in double on the device (f64 backends only): the resident solves of methods/frame_solve.hpp ----

  /// Y = diag(scale) X (X itself where scale is null) in double: X is rows of x_pitch values of precision `from` in
  /// x (a block of another backend, or a method's buffer); Y's padding is zeroed.
  void import_block(const Buffer& x, Precision from, Index x_pitch, const Vector* scale, Block& Y);
  /// y = diag(scale) X converted to `to`, in rows y_pitch apart (y_pitch >= #m; the padding zeroed).
  void export_block(const Block& X, const Vector* scale, Precision to, const Buffer& y, Index y_pitch);
  /// dX = diag(scale) D (D: rows of d_pitch values of precision `from` in d), then X += dX.
  void add_scaled(const Buffer& d, Precision from, Index d_pitch, const Vector* scale, Block& dX, Block& X);
  /// C = Wᵀ B - Vᵀ X over the first k columns of W and V (column-major, #n values a column, double): k by #m, summed
  /// in a fixed order.
  Eigen::MatrixXd basis_coefficients(const Buffer& W, const Buffer& V, Index k, const Block& B, const Block& X);
  /// X += W C over the first C.rows() columns of W.
  void basis_add(const Buffer& W, const Eigen::MatrixXd& C, Block& X);
  /// V(:, a) = A W(:, a) for first <= a < first + count (W and V column-major, #n values a column, double).
  void basis_times(const Matrix& A, const Buffer& W, Index first, Index count, const Buffer& V);

 private:
  struct Kernels;
  /// kernels/pcg.cl's cg_rows_scale in `mode` (0: Y = X + scale ∘ Y per column, 1: Y = scale ∘ X per row, 2: Y = X)
  /// over blocks whose shapes and mask are checked and uploaded already.
  void rows_scale(int mode, const Block& X, const Buffer& scale, Block& Y, const Mask& active);
  /// One launch of kernels/pcg.cl's cg_rows_csr or cg_csr_columns (mode as there).
  void csr_columns(int mode, const Matrix& A, const Block& X, const Block* B, const Vector* w, Block& Y,
                   const Mask& active, const char* op);

  std::size_t real_size() const { return precision_ == Precision::f64 ? sizeof(double) : sizeof(float); }
  /// A device buffer of `bytes` (at least 1).
  std::shared_ptr<Buffer> allocate(std::size_t bytes) const;
  /// `values` converted to the device precision into a new buffer.
  std::shared_ptr<Buffer> upload_reals(const std::vector<double>& values) const;
  void write_reals(Buffer& buffer, const double* values, std::size_t count) const;
  /// The buffer of the column reductions' partial sums, grown to at least `bytes`.
  Buffer& partial_buffer(std::size_t bytes);
  /// The mask, its padding to `pitch` inactive, into mask_ (grown as needed).
  void upload_mask(const Mask& mask, Index pitch);
  /// The per-column scalars, their padding to `pitch` zero, into scalars_ (grown as needed).
  void upload_scalars(const Columns& values, Index pitch);
  /// X (diag(row_scale) X when row_scale is given) into Y's buffer, converted, each row at its pitch.
  void write_rows(const Eigen::Ref<const HostBlock>& X, const Eigen::VectorXd* row_scale, const Block& Y) const;

  Device device_;
  Precision precision_;
  Layout layout_ = Layout::rows;
  std::shared_ptr<Kernels> kernels_;
  std::shared_ptr<Buffer> mask_, scalars_, partial_;
  std::size_t mask_bytes_ = 0, scalars_bytes_ = 0, partial_bytes_ = 0;
  Mask last_mask_;    // what mask_ holds on the device; empty when unknown
  Mask padded_mask_;  // upload_mask's scratch
  Columns padded_scalars_;
  Index vector_width_ = 1;  // reals per vector of the rows kernels
};

}  // namespace morphcl
