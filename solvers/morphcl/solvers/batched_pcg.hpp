#pragma once
// Batched preconditioned conjugate gradient: A X = B for many right-hand sides at once, with Jacobi (fused into
// the updates) or a preconditioner object such as the AMG V-cycle of amg.hpp.
//
// The solver is written once over a Backend (AMGCL style); eigen_backend.hpp is the reference
// instantiation. A Backend is an object (it may own a queue) with these members:
//
//   using Index   = ...;  // signed integer of sizes and row numbers
//   using Matrix  = ...;  // #n by #n sparse symmetric positive definite
//   using Block   = ...;  // #n by #m dense, row-major: each row's #m values contiguous
//   using Vector  = ...;  // #n dense (the inverse diagonal)
//   using Columns = std::vector<double>;         // #m per-column scalars, on the host
//   using Mask    = std::vector<unsigned char>;  // #m flags, 1 = column still iterating
//
//   Index rows(const Matrix& A) const;                 // #n (A must be square)
//   Index rows(const Block& X) const;                  // #n
//   Index cols(const Block& X) const;                  // #m
//   Block make_block(Index n, Index m) const;          // zero-filled #n by #m
//   Block scratch_block(Index n, Index m) const;       // #n by #m, its values unspecified (written before read)
//   Vector inverse_diagonal(const Matrix& A) const;    // 1 / A(i,i); inf or negative where A(i,i) <= 0
//   Index first_bad_diagonal(const Vector& dinv) const;  // first i where dinv(i) is not finite and positive, or -1
//   void spmm(const Matrix& A, const Block& X, Block& Y, const Mask& active);       // Y_j = A X_j
//   void residual(const Matrix& A, const Block& B, const Block& X, Block& R);      // R = B - A X, all columns
//   void dots(const Block& X, const Block& Y, Columns& out, const Mask& active);   // out_j = X_jᵀ Y_j
//   void axpy_columns(const Columns& alpha, const Block& X, Block& Y, const Mask& active);  // Y_j += alpha_j X_j
//   void xpay_columns(const Block& X, const Columns& beta, Block& Y, const Mask& active);   // Y_j = X_j + beta_j Y_j
//   void apply_jacobi(const Vector& dinv, const Block& R, Block& Z, const Mask& active);    // Z_j = dinv ∘ R_j
//   void copy_columns(const Block& X, Block& Y, const Mask& active);                        // Y_j = X_j
//   void zero_columns(Block& X, const Mask& which);                                         // X_j = 0
//
// Optional fused operations, one pass over the block each instead of two or three; the solver
// composes them from the operations above when a backend lacks them (see pcg_ops below):
//
//   void spmm_dots(const Matrix& A, const Block& P, Block& Q, Columns& pq, const Mask& active);
//       // Q_j = A P_j, pq_j = P_jᵀ Q_j
//   void update_solution(const Columns& alpha, const Block& P, const Block& Q, Block& X, Block& R,
//                        Columns& rr, const Mask& active);
//       // X_j += alpha_j P_j, R_j -= alpha_j Q_j, rr_j = R_jᵀ R_j
//   void precondition_dots(const Vector& dinv, const Block& R, Block& Z, Columns& rz, const Mask& active);
//       // Z_j = dinv ∘ R_j, rz_j = R_jᵀ Z_j
//
// A backend with both of these runs the Jacobi PCG without a Z block (two passes per iteration after the
// product instead of three):
//
//   void update_precondition(const Columns& alpha, const Block& P, const Block& Q, Block& X, Block& R,
//                            const Vector& dinv, Columns& rr, Columns& rz, const Mask& active);
//       // X_j += alpha_j P_j, R_j -= alpha_j Q_j, rr_j = R_jᵀ R_j, rz_j = R_jᵀ (dinv ∘ R_j)
//   void precondition_xpay(const Vector& dinv, const Block& R, const Columns& beta, Block& P, const Mask& active);
//       // P_j = dinv ∘ R_j + beta_j P_j
//
// Every operation with a Mask must leave the columns with active_j == 0 untouched, and may skip
// their work; the Columns outputs are unspecified for them. Results needed on the host (Columns)
// are complete when the call returns.
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "morphcl/error.hpp"

namespace morphcl {

enum class PcgStatus {
  converged,       // ‖r_j‖ ≤ tolerance · ‖b_j‖
  max_iterations,  // still above the tolerance after max_iterations
  breakdown,  // pᵀAp ≤ 0, rᵀz ≤ 0, or a NaN/Inf: A (or the preconditioner) is not SPD, or the data is not finite
  stagnated,  // the best residual did not drop by stagnation_decrease over stagnation_window iterations
  zero_rhs,   // b_j = 0, so x_j = 0 exactly, at iteration 0
};

struct PcgOptions {
  double tolerance = 1e-8;  // relative: stop column j at ‖r_j‖ ≤ tolerance · ‖b_j‖
  int max_iterations = 1000;
  bool jacobi = true;                 // false: no preconditioner (plain CG), for comparisons
  int stagnation_window = 50;         // iterations; 0 disables the check
  double stagnation_decrease = 0.99;  // the best ‖r_j‖ must fall below this factor of itself within a window
  bool zero_start = false;            // X is zero on entry: the first residual is B itself, with no product
};

struct PcgColumnResult {
  int iterations = 0;
  double relative_residual = 0;  // ‖r_j‖ / ‖b_j‖ of the recurrence (not recomputed); 0 for zero_rhs
  PcgStatus status = PcgStatus::max_iterations;
  std::string reason;  // empty unless breakdown or stagnated
};

struct PcgResult {
  std::vector<PcgColumnResult> columns;  // #m, one per column of B
  int iterations = 0;                    // the largest iteration count of any column
  long spmm_count = 0;                   // block products, the residual of the start included
  long spmm_columns = 0;                 // columns multiplied over all products (inactive ones skipped)

  /// True when every column is converged or zero_rhs.
  bool all_converged() const {
    for (const auto& c : columns)
      if (c.status != PcgStatus::converged && c.status != PcgStatus::zero_rhs) return false;
    return true;
  }
};

inline const char* to_string(PcgStatus status) {
  switch (status) {
    case PcgStatus::converged:
      return "converged";
    case PcgStatus::max_iterations:
      return "max_iterations";
    case PcgStatus::breakdown:
      return "breakdown";
    case PcgStatus::stagnated:
      return "stagnated";
    case PcgStatus::zero_rhs:
      return "zero_rhs";
  }
  return "unknown";
}

namespace pcg_ops {

/// A number for a message: std::to_string's fixed six decimals would print a small residual as 0.000000.
inline std::string number(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", x);
  return text;
}

template <class B, class = void>
struct HasSpmmDots : std::false_type {};
template <class B>
struct HasSpmmDots<B, std::void_t<decltype(std::declval<B&>().spmm_dots(
                          std::declval<const typename B::Matrix&>(), std::declval<const typename B::Block&>(),
                          std::declval<typename B::Block&>(), std::declval<typename B::Columns&>(),
                          std::declval<const typename B::Mask&>()))>> : std::true_type {};

template <class B, class = void>
struct HasUpdateSolution : std::false_type {};
template <class B>
struct HasUpdateSolution<B, std::void_t<decltype(std::declval<B&>().update_solution(
                                std::declval<const typename B::Columns&>(), std::declval<const typename B::Block&>(),
                                std::declval<const typename B::Block&>(), std::declval<typename B::Block&>(),
                                std::declval<typename B::Block&>(), std::declval<typename B::Columns&>(),
                                std::declval<const typename B::Mask&>()))>> : std::true_type {};

template <class B, class = void>
struct HasPreconditionDots : std::false_type {};
template <class B>
struct HasPreconditionDots<B, std::void_t<decltype(std::declval<B&>().precondition_dots(
                                  std::declval<const typename B::Vector&>(), std::declval<const typename B::Block&>(),
                                  std::declval<typename B::Block&>(), std::declval<typename B::Columns&>(),
                                  std::declval<const typename B::Mask&>()))>> : std::true_type {};

/// Backends that fuse the Jacobi step into the update (rz without a Z block) and into the new direction.
template <class B, class = void>
struct HasFusedJacobi : std::false_type {};
template <class B>
struct HasFusedJacobi<B, std::void_t<decltype(std::declval<B&>().update_precondition(
                             std::declval<const typename B::Columns&>(), std::declval<const typename B::Block&>(),
                             std::declval<const typename B::Block&>(), std::declval<typename B::Block&>(),
                             std::declval<typename B::Block&>(), std::declval<const typename B::Vector&>(),
                             std::declval<typename B::Columns&>(), std::declval<typename B::Columns&>(),
                             std::declval<const typename B::Mask&>())),
                         decltype(std::declval<B&>().precondition_xpay(
                             std::declval<const typename B::Vector&>(), std::declval<const typename B::Block&>(),
                             std::declval<const typename B::Columns&>(), std::declval<typename B::Block&>(),
                             std::declval<const typename B::Mask&>()))>> : std::true_type {};

// A preconditioner M with apply_dots(R, Z, rz, active): Z = M^-1 R and rz_j = R_jᵀ Z_j in one call.
template <class M, class B, class = void>
struct HasApplyDots : std::false_type {};
template <class M, class B>
struct HasApplyDots<M, B, std::void_t<decltype(std::declval<M&>().apply_dots(
                              std::declval<const typename B::Block&>(), std::declval<typename B::Block&>(),
                              std::declval<typename B::Columns&>(), std::declval<const typename B::Mask&>()))>>
    : std::true_type {};

/// Q_j = A P_j and pq_j = P_jᵀ Q_j.
template <class B>
void spmm_dots(B& b, const typename B::Matrix& A, const typename B::Block& P, typename B::Block& Q,
               typename B::Columns& pq, const typename B::Mask& active) {
  if constexpr (HasSpmmDots<B>::value) {
    b.spmm_dots(A, P, Q, pq, active);
  } else {
    b.spmm(A, P, Q, active);
    b.dots(P, Q, pq, active);
  }
}

/// X_j += alpha_j P_j, R_j -= alpha_j Q_j and rr_j = R_jᵀ R_j.
template <class B>
void update_solution(B& b, const typename B::Columns& alpha, const typename B::Block& P, const typename B::Block& Q,
                     typename B::Block& X, typename B::Block& R, typename B::Columns& rr,
                     const typename B::Mask& active) {
  if constexpr (HasUpdateSolution<B>::value) {
    b.update_solution(alpha, P, Q, X, R, rr, active);
  } else {
    b.axpy_columns(alpha, P, X, active);
    typename B::Columns minus_alpha = alpha;
    for (auto& a : minus_alpha) a = -a;
    b.axpy_columns(minus_alpha, Q, R, active);
    b.dots(R, R, rr, active);
  }
}

/// Z_j = dinv ∘ R_j and rz_j = R_jᵀ Z_j.
template <class B>
void precondition_dots(B& b, const typename B::Vector& dinv, const typename B::Block& R, typename B::Block& Z,
                       typename B::Columns& rz, const typename B::Mask& active) {
  if constexpr (HasPreconditionDots<B>::value) {
    b.precondition_dots(dinv, R, Z, rz, active);
  } else {
    b.apply_jacobi(dinv, R, Z, active);
    b.dots(R, Z, rz, active);
  }
}

}  // namespace pcg_ops

/// Solves A X = B column by column with one shared Jacobi-preconditioned CG iteration.
///   @param[in] backend  the operations (see the top of this file)
///   @param[in] A  #n by #n sparse symmetric positive definite matrix
///   @param[in] B  #n by #m right-hand sides, one per column
///   @param[in,out] X  #n by #m: on entry the initial guess (zero for a cold start), on exit the solution
///   @param[in] options  tolerance, iteration limits, preconditioner
///   @return per-column status, iterations and residual, plus product counts
/// Throws morphcl::Error (Exit::data) when the shapes do not correspond.
namespace pcg_ops {
/// The preconditioner of batched_pcg's first form: Jacobi (or none, with PcgOptions::jacobi false).
struct DiagonalOnly {};
}  // namespace pcg_ops

template <class Backend, class Preconditioner = pcg_ops::DiagonalOnly>
PcgResult batched_pcg(Backend& backend, const typename Backend::Matrix& A, const typename Backend::Block& B,
                      typename Backend::Block& X, const PcgOptions& options = {},
                      Preconditioner* preconditioner = nullptr) {
  // A preconditioner object M has `void apply(const Block& R, Block& Z, const Mask& active)`: Z_j = M^-1 R_j for
  // the active columns, M symmetric positive definite (e.g. AmgPreconditioner of amg.hpp). It replaces Jacobi;
  // PcgOptions::jacobi then only decides whether A's diagonal is checked for non-positive entries first.
  constexpr bool kCustom = !std::is_same_v<Preconditioner, pcg_ops::DiagonalOnly>;
  if constexpr (kCustom)
    if (!preconditioner) throw Error(Exit::software, "batched_pcg: no preconditioner given");
  using Columns = typename Backend::Columns;
  using Mask = typename Backend::Mask;

  const auto n = backend.rows(A);
  const auto m = backend.cols(B);
  if (backend.rows(B) != n || backend.rows(X) != n || backend.cols(X) != m)
    throw Error(Exit::data, "batched_pcg: A is " + std::to_string(n) + " by " + std::to_string(n) + ", B is " +
                                std::to_string(backend.rows(B)) + " by " + std::to_string(m) + ", X is " +
                                std::to_string(backend.rows(X)) + " by " + std::to_string(backend.cols(X)));
  if (!(options.tolerance >= 0) || options.max_iterations < 0 || options.stagnation_window < 0)
    throw Error(Exit::usage, "batched_pcg: tolerance, max_iterations and stagnation_window must be non-negative");

  const auto mc = static_cast<std::size_t>(m);
  PcgResult result;
  result.columns.resize(mc);
  Mask active(mc, 1);
  std::size_t n_active = mc;

  auto stop = [&](std::size_t j, PcgStatus status, int iteration, std::string reason) {
    auto& c = result.columns[j];
    c.status = status;
    c.iterations = iteration;
    c.reason = std::move(reason);
    active[j] = 0;
    --n_active;
  };
  auto count_product = [&]() {
    ++result.spmm_count;
    result.spmm_columns += static_cast<long>(n_active);
  };

  Columns b_norm(mc), rr(mc), rz(mc), rz_old(mc), pq(mc), alpha(mc), beta(mc), best(mc);
  std::vector<int> best_at(mc, 0);
  // Work blocks whose columns are written before they are read (an inactive column's values are never used).
  auto R = backend.scratch_block(n, m);
  backend.dots(B, B, b_norm, active);
  for (std::size_t j = 0; j < mc; ++j) b_norm[j] = std::sqrt(b_norm[j]);

  // A zero right-hand side has the exact answer zero, whatever the guess or the matrix.
  Mask zero(mc, 0);
  bool any_zero = false;
  for (std::size_t j = 0; j < mc; ++j) {
    if (b_norm[j] == 0) {
      zero[j] = 1;
      any_zero = true;
      result.columns[j].relative_residual = 0;
      stop(j, PcgStatus::zero_rhs, 0, "");
    } else if (!std::isfinite(b_norm[j])) {
      result.columns[j].relative_residual = std::numeric_limits<double>::quiet_NaN();
      stop(j, PcgStatus::breakdown, 0, "the right-hand side is not finite (NaN or Inf)");
    }
  }
  if (any_zero) backend.zero_columns(X, zero);

  typename Backend::Vector dinv;
  if (options.jacobi) {
    dinv = backend.inverse_diagonal(A);
    const auto bad = backend.first_bad_diagonal(dinv);
    // A non-positive diagonal entry proves A is not SPD; iterating would only hide it.
    if (bad >= 0)
      for (std::size_t j = 0; j < mc; ++j)
        if (active[j])
          stop(j, PcgStatus::breakdown, 0,
               "diagonal entry " + std::to_string(bad) + " is not positive: the matrix is not SPD");
  }
  if (n_active == 0) return result;

  if (options.zero_start) {
    // R = B - A 0: B's columns, whose norms are known.
    backend.copy_columns(B, R, active);
    for (std::size_t j = 0; j < mc; ++j) rr[j] = active[j] ? b_norm[j] * b_norm[j] : 0.0;
  } else {
    backend.residual(A, B, X, R);
    count_product();
    backend.dots(R, R, rr, active);
  }
  for (std::size_t j = 0; j < mc; ++j) {
    if (!active[j]) continue;
    const double rel = std::sqrt(rr[j]) / b_norm[j];
    result.columns[j].relative_residual = rel;
    best[j] = rel;
    if (!std::isfinite(rel))
      stop(j, PcgStatus::breakdown, 0, "the initial residual is not finite (NaN or Inf in A or X)");
    else if (rel <= options.tolerance)
      stop(j, PcgStatus::converged, 0, "");
  }
  if (n_active == 0) return result;

  // Without a preconditioner Z is R itself, and r^T z is the r^T r already known. A backend with the fused
  // Jacobi operations never forms Z: rz comes with the update, dinv ∘ R goes straight into P.
  constexpr bool kFusable = pcg_ops::HasFusedJacobi<Backend>::value && !kCustom;
  const bool fused = kFusable && options.jacobi;
  const bool has_z = kCustom || (options.jacobi && !fused);
  auto Z = has_z ? backend.scratch_block(n, m) : backend.scratch_block(0, m);
  const auto& Zr = kCustom || options.jacobi ? Z : R;
  // Zero: the fused Jacobi start below multiplies them by alpha = 0.
  auto P = backend.make_block(n, m);
  auto Q = backend.make_block(n, m);
  Columns rz_next(mc), zeros(mc, 0.0);
  auto precondition = [&]() {
    if constexpr (kCustom) {
      if constexpr (pcg_ops::HasApplyDots<Preconditioner, Backend>::value) {
        preconditioner->apply_dots(R, Z, rz, active);
      } else {
        preconditioner->apply(R, Z, active);
        backend.dots(R, Z, rz, active);
      }
      return;
    }
    if (fused)
      rz = rz_next;
    else if (options.jacobi)
      pcg_ops::precondition_dots(backend, dinv, R, Z, rz, active);
    else
      rz = rr;
  };
  // P_j = Z_j + beta_j P_j.
  auto next_direction = [&](const Columns& b) {
    if constexpr (kFusable)
      if (fused) return backend.precondition_xpay(dinv, R, b, P, active);
    backend.xpay_columns(Zr, b, P, active);
  };
  if constexpr (kFusable)
    if (fused) {
      // X and R unchanged (alpha = 0, Q = 0): only rr and rz = R^T (dinv ∘ R) come back.
      backend.update_precondition(zeros, P, Q, X, R, dinv, rr, rz_next, active);
    }
  auto check_rz = [&](int k) {
    for (std::size_t j = 0; j < mc; ++j)
      if (active[j] && !(rz[j] > 0 && std::isfinite(rz[j])))
        stop(j, PcgStatus::breakdown, k,
             "r^T z = " + pcg_ops::number(rz[j]) + " is not positive: the preconditioner is not SPD");
  };
  precondition();
  if (fused)
    next_direction(zeros);
  else
    backend.copy_columns(Zr, P, active);
  check_rz(0);

  for (int k = 1; k <= options.max_iterations && n_active > 0; ++k) {
    pcg_ops::spmm_dots(backend, A, P, Q, pq, active);
    count_product();
    for (std::size_t j = 0; j < mc; ++j) {
      alpha[j] = 0;
      if (!active[j]) continue;
      // A positive definite A has pᵀAp > 0 for every p ≠ 0; anything else is a proof it is not.
      if (!(pq[j] > 0) || !std::isfinite(pq[j])) {
        stop(j, PcgStatus::breakdown, k,
             "p^T A p = " + pcg_ops::number(pq[j]) + " is not positive: the matrix is not SPD");
        continue;
      }
      alpha[j] = rz[j] / pq[j];
    }
    if (n_active == 0) break;
    if constexpr (kFusable) {
      if (fused)
        backend.update_precondition(alpha, P, Q, X, R, dinv, rr, rz_next, active);
      else
        pcg_ops::update_solution(backend, alpha, P, Q, X, R, rr, active);
    } else {
      pcg_ops::update_solution(backend, alpha, P, Q, X, R, rr, active);
    }

    for (std::size_t j = 0; j < mc; ++j) {
      if (!active[j]) continue;
      const double rel = std::sqrt(rr[j]) / b_norm[j];
      result.columns[j].relative_residual = rel;
      if (!std::isfinite(rel)) {
        stop(j, PcgStatus::breakdown, k, "the residual is not finite (NaN or Inf)");
      } else if (rel <= options.tolerance) {
        stop(j, PcgStatus::converged, k, "");
      } else if (rel < options.stagnation_decrease * best[j]) {
        best[j] = rel;
        best_at[j] = k;
      } else if (options.stagnation_window > 0 && k - best_at[j] >= options.stagnation_window) {
        stop(j, PcgStatus::stagnated, k,
             "the residual did not fall below " + pcg_ops::number(options.stagnation_decrease) + " times " +
                 pcg_ops::number(best[j]) + " in " + std::to_string(options.stagnation_window) + " iterations");
      }
    }
    if (n_active == 0) break;

    rz_old = rz;
    precondition();
    check_rz(k);
    for (std::size_t j = 0; j < mc; ++j) beta[j] = active[j] ? rz[j] / rz_old[j] : 0;
    next_direction(beta);
  }
  for (std::size_t j = 0; j < mc; ++j)
    if (active[j]) stop(j, PcgStatus::max_iterations, options.max_iterations, "");
  for (const auto& c : result.columns)
    if (c.iterations > result.iterations) result.iterations = c.iterations;
  return result;
}

}  // namespace morphcl
