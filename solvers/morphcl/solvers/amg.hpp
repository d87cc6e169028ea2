#pragma once
// Smoothed-aggregation algebraic multigrid (Vaněk, Mandel and Brezina 1996) as the preconditioner of batched_pcg.
//
// The hierarchy is built once on the host in double (amg_setup, solvers/amg.cpp): K is the same for every frame of
// a run. Per level: strength of connection |a_ij| >= theta sqrt(a_ii a_jj), greedy aggregation of strong
// neighbourhoods, the tentative prolongator from the constant near-null space (columns normalised), one damped
// Jacobi smoothing of it, P = (I - omega D^-1 A) T with omega = 4/3 / rho(D^-1 A), and the Galerkin operator
// A_c = P^T A P, down to at most AmgOptions::coarse_rows rows, factored densely (Cholesky) on the host.
//
// AmgPreconditioner<Backend> applies one V-cycle to a whole block of columns with the backend's operations, so the
// same code runs on the Eigen reference and on the OpenCL device (restriction and prolongation are block sparse
// products in the backend's layout; the coarsest level goes to the host and back). The cycle is symmetric, so CG's
// theory holds: a pre-smoothing of damped Jacobi sweeps from zero, the coarse correction, and as many post-sweeps
// of the same (self-adjoint) Jacobi. A backend adds these operations to those of batched_pcg.hpp:
//
//   Matrix upload_matrix(const HostMatrix& A);              // any shape
//   Vector upload_vector(const std::vector<double>& v);     // a per-row scale (the smoother's omega / a_ii)
//   HostBlock download_block(const Block& X);
//   void write_block(const HostBlock& X, Block& Y);         // same shape
//   void residual_columns(const Matrix& A, const Block& B, const Block& X, Block& R, const Mask& active);
//       // R_j = B_j - A X_j
//   void jacobi_sweep(const Matrix& A, const Vector& w, const Block& B, const Block& X, Block& Y,
//                     const Mask& active);                  // Y_j = X_j + w ∘ (B_j - A X_j)
//   void restrict_columns(const Matrix& R, const Block& X, Block& Y, const Mask& active);
//       // Y_j = R X_j, R rectangular (#coarse by #fine)
//   void prolong_add(const Matrix& P, const Block& Xc, Block& X, const Mask& active);
//       // X_j += P Xc_j, P rectangular (#fine by #coarse)
// and, for the cycle of one sweep a side, the same operations fused so that fewer blocks pass through memory:
//   void jacobi_residual(const Matrix& A, const Vector& w, const Block& B, Block& R, const Mask& active);
//       // R_j = B_j - A (w ∘ B_j): the residual of the first sweep from zero, without that sweep's iterate
//   void prolong_jacobi(const Matrix& P, const Block& Xc, const Vector& w, const Block& B, Block& X,
//                       const Mask& active);            // X_j = w ∘ B_j + P Xc_j: that iterate, corrected
//   void jacobi_sweep_dots(const Matrix& A, const Vector& w, const Block& B, const Block& X, Block& Y,
//                          Columns& by, const Mask& active);  // jacobi_sweep, and by_j = B_jᵀ Y_j
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "morphcl/solvers/batched_pcg.hpp"

namespace morphcl {

struct AmgOptions {
  double strength = 0.08;       ///< theta of the strength of connection (PyAMG's symmetric measure)
  int coarse_rows = 300;        ///< coarsen until a level has at most this many rows, then factor it
  int max_levels = 16;
  double smoother_weight = 4.0 / 3.0;     ///< omega rho(D^-1 A) of the V-cycle's damped Jacobi
  double prolongator_weight = 4.0 / 3.0;  ///< the same for the prolongator's smoothing
  int sweeps = 1;  ///< Jacobi sweeps before and after the coarse correction (the same number: symmetric)
};

struct AmgLevel {
  using Matrix = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;
  Matrix A;                      ///< #n_l by #n_l
  Matrix P;                      ///< #n_l by #n_l+1; empty on the coarsest level
  Matrix R;                      ///< P^T
  std::vector<double> smoother;  ///< #n_l: omega / a_ii
  std::vector<int> aggregate;    ///< #n_l: the aggregate (row of level l + 1) of each row; empty on the coarsest
  Eigen::VectorXd near_null;     ///< #n_l: what the tentative prolongator reproduces (level 0: the constant)
  double rho = 0;                ///< the estimate of rho(D^-1 A) the weights were taken from
};

/// The coarsest level's dense Cholesky factor (solvers/amg.cpp).
struct AmgCoarseSolver;

struct AmgHierarchy {
  std::vector<AmgLevel> levels;  ///< levels[0].A is the system itself
  std::shared_ptr<const AmgCoarseSolver> coarse;
  double setup_seconds = 0;

  int n_levels() const { return static_cast<int>(levels.size()); }
  /// sum of the levels' nonzeros over the finest level's.
  double operator_complexity() const;
  /// X = A_coarsest^-1 B on the host, in double.
  Eigen::MatrixXd coarse_solve(const Eigen::MatrixXd& B) const;
  /// One line: levels, rows per level, operator complexity, setup time.
  std::string describe() const;
};

/// Builds the hierarchy of A (#n by #n, symmetric positive definite, nonnegative diagonal). near_null: the vector
/// the tentative prolongators reproduce (#n; empty: the constant, the near-null space of a Laplacian; a system
/// scaled as S K S has S^-1 1); each coarse level's is its aggregates' norms of it. Throws Error(Exit::data) for a
/// matrix that is not square, a non-positive diagonal entry or a near-null vector of the wrong size,
/// Error(Exit::software) when the coarsest operator is not positive definite.
AmgHierarchy amg_setup(const AmgLevel::Matrix& A, const AmgOptions& options = {},
                       const Eigen::VectorXd& near_null = Eigen::VectorXd());

/// One V-cycle of an AmgHierarchy on a Backend (see the top of this file), with its per-level blocks kept between
/// calls for the current number of columns.
template <class Backend>
class AmgPreconditioner {
 public:
  AmgPreconditioner(Backend& backend, const AmgHierarchy& hierarchy, const AmgOptions& options = {})
      : backend_(backend), hierarchy_(hierarchy), sweeps_(options.sweeps < 1 ? 1 : options.sweeps) {
    for (const AmgLevel& l : hierarchy.levels) {
      Level d;
      d.A = backend.upload_matrix(l.A);
      if (l.P.size() > 0) {
        d.P = backend.upload_matrix(l.P);
        d.R = backend.upload_matrix(l.R);
      }
      d.w = backend.upload_vector(l.smoother);
      d.rows = l.A.rows();
      levels_.push_back(std::move(d));
    }
  }

  const AmgHierarchy& hierarchy() const { return hierarchy_; }

  /// Z_j = M^-1 R_j for the active columns (Z's inactive columns are left unspecified). Z may be exchanged with a
  /// block of the same shape (cheap for both backends), so callers must not hold other handles on it.
  void apply(const typename Backend::Block& R, typename Backend::Block& Z, const typename Backend::Mask& active) {
    const auto m = backend_.cols(R);
    prepare(m);
    cycle(0, R, Z, active, nullptr);
  }
  /// apply, and rz_j = R_jᵀ Z_j (CG's r^T z) from the cycle's last sweep, which reads R and writes Z anyway.
  void apply_dots(const typename Backend::Block& R, typename Backend::Block& Z, typename Backend::Columns& rz,
                  const typename Backend::Mask& active) {
    const auto m = backend_.cols(R);
    prepare(m);
    cycle(0, R, Z, active, &rz);
  }

 private:
  struct Level {
    typename Backend::Matrix A, P, R;
    typename Backend::Vector w;
    Eigen::Index rows = 0;
    typename Backend::Block b, x, t;  // this level's right-hand side and iterate (below the finest), and a scratch
  };

  void prepare(Eigen::Index m) {
    if (m == columns_) return;
    columns_ = m;
    // The old blocks go first, so that a backend that recycles buffers can hand theirs to the new ones.
    for (Level& d : levels_) d.t = d.b = d.x = typename Backend::Block();
    for (std::size_t l = 0; l < levels_.size(); ++l) {
      Level& d = levels_[l];
      // Every cycle writes a level's blocks before it reads them.
      d.t = backend_.scratch_block(d.rows, m);
      if (l > 0) {
        d.b = backend_.scratch_block(d.rows, m);
        d.x = backend_.scratch_block(d.rows, m);
      }
    }
  }

  // x = V-cycle(level l) applied to b; bx_j = b_jᵀ x_j when bx is given.
  void cycle(std::size_t l, const typename Backend::Block& b, typename Backend::Block& x,
             const typename Backend::Mask& active, typename Backend::Columns* bx) {
    Level& d = levels_[l];
    if (l + 1 == levels_.size()) {
      const auto B = backend_.download_block(b);
      const Eigen::MatrixXd X = hierarchy_.coarse_solve(B);
      backend_.write_block(typename Backend::HostBlock(X), x);
      if (bx) backend_.dots(b, x, *bx, active);
      return;
    }
    Level& c = levels_[l + 1];
    // Pre-smoothing from zero: the first sweep is x = w ∘ b. With one sweep a side that iterate is never stored
    // before the correction: the residual takes w ∘ b at each neighbour, the prolongation adds P x_c to it (three
    // passes of the level's blocks fewer: 8 instead of 11, and at the finest level 19 instead of 24 with CG's own).
    if (sweeps_ == 1) {
      backend_.jacobi_residual(d.A, d.w, b, d.t, active);
    } else {
      backend_.apply_jacobi(d.w, b, x, active);
      for (int s = 1; s < sweeps_; ++s) sweep(d, b, x, active, nullptr);
      backend_.residual_columns(d.A, b, x, d.t, active);
    }
    backend_.restrict_columns(d.R, d.t, c.b, active);
    cycle(l + 1, c.b, c.x, active, nullptr);
    if (sweeps_ == 1)
      backend_.prolong_jacobi(d.P, c.x, d.w, b, x, active);
    else
      backend_.prolong_add(d.P, c.x, x, active);
    for (int s = 0; s < sweeps_; ++s) sweep(d, b, x, active, s + 1 == sweeps_ ? bx : nullptr);
  }

  void sweep(Level& d, const typename Backend::Block& b, typename Backend::Block& x,
             const typename Backend::Mask& active, typename Backend::Columns* bx) {
    if (bx)
      backend_.jacobi_sweep_dots(d.A, d.w, b, x, d.t, *bx, active);
    else
      backend_.jacobi_sweep(d.A, d.w, b, x, d.t, active);
    // The scratch now holds the new iterate; the old one becomes the scratch (the inactive columns move along
    // with it, which the contract allows).
    std::swap(x, d.t);
  }

  Backend& backend_;
  const AmgHierarchy& hierarchy_;
  int sweeps_;
  std::vector<Level> levels_;
  Eigen::Index columns_ = -1;
};

}  // namespace morphcl
