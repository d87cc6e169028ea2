// Column-batched operations of the Jacobi PCG (solvers/morphcl/batched_pcg.hpp) on #n by #m row-major blocks.
// Every kernel skips the columns whose mask byte is 0, leaving them untouched.
#ifndef MORPHCL_COMMON_CLH
#include "common.clh"
#endif

// The work-group size of cg_dot_columns; the host launches it with exactly this many work-items per group.
#define CG_DOT_GROUP 128

// Rows each work-item of cg_dot_columns sums before the group reduces: fewer groups, fewer barriers (the barriers,
// not the arithmetic, dominate on CPU devices).
#define CG_DOT_ROWS 16

// Group g takes rows [g * CG_DOT_GROUP * CG_DOT_ROWS, (g + 1) * CG_DOT_GROUP * CG_DOT_ROWS), work-item l of it the
// rows l, l + CG_DOT_GROUP, ... of those (neighbours read neighbouring rows); each group writes the sums of
// X(i, j) Y(i, j) over its rows, one per column j, to partial[g * m + j] (the host adds the groups). Inactive
// columns get no partial sums.
//   X and Y  n by m, mask  m, partial  (number of groups) by m
__kernel void cg_dot_columns(const int n, const int m, __global const real* restrict X,
                             __global const real* restrict Y, __global const uchar* restrict mask,
                             __global real* restrict partial) {
  __local real scratch[CG_DOT_GROUP];
  const int lid = (int)get_local_id(0);
  const int group = (int)get_group_id(0);
  const int first = group * CG_DOT_GROUP * CG_DOT_ROWS + lid;
  for (int j = 0; j < m; ++j) {
    // The mask is the same for the whole group, so every work-item meets the same barriers.
    if (!mask[j]) continue;
    real sum = 0;
    for (int r = 0; r < CG_DOT_ROWS; ++r) {
      const int i = first + r * CG_DOT_GROUP;
      if (i < n) sum += X[(size_t)i * m + j] * Y[(size_t)i * m + j];
    }
    scratch[lid] = sum;
    barrier(CLK_LOCAL_MEM_FENCE);
    for (int stride = CG_DOT_GROUP / 2; stride > 0; stride /= 2) {
      if (lid < stride) scratch[lid] += scratch[lid + stride];
      barrier(CLK_LOCAL_MEM_FENCE);
    }
    if (lid == 0) partial[(size_t)group * m + j] = scratch[0];
    // The next column overwrites scratch: every work-item must be done reading this one's.
    barrier(CLK_LOCAL_MEM_FENCE);
  }
}

// Y(i, j) += alpha(j) X(i, j).
__kernel void cg_axpy_columns(const int n, const int m, __global const real* restrict alpha,
                              __global const real* restrict X, __global real* restrict Y,
                              __global const uchar* restrict mask) {
  const int q = (int)get_global_id(0);
  if (q >= n * m) return;
  const int j = q % m;
  if (mask[j]) Y[q] += alpha[j] * X[q];
}

// Y(i, j) = X(i, j) + beta(j) Y(i, j).
__kernel void cg_xpay_columns(const int n, const int m, __global const real* restrict X,
                              __global const real* restrict beta, __global real* restrict Y,
                              __global const uchar* restrict mask) {
  const int q = (int)get_global_id(0);
  if (q >= n * m) return;
  const int j = q % m;
  if (mask[j]) Y[q] = X[q] + beta[j] * Y[q];
}

// Z(i, j) = dinv(i) R(i, j).
__kernel void cg_jacobi_columns(const int n, const int m, __global const real* restrict dinv,
                                __global const real* restrict R, __global real* restrict Z,
                                __global const uchar* restrict mask) {
  const int q = (int)get_global_id(0);
  if (q >= n * m) return;
  const int i = q / m, j = q - i * m;
  if (mask[j]) Z[q] = dinv[i] * R[q];
}

// Y(i, j) = X(i, j).
__kernel void cg_copy_columns(const int n, const int m, __global const real* restrict X, __global real* restrict Y,
                              __global const uchar* restrict mask) {
  const int q = (int)get_global_id(0);
  if (q >= n * m) return;
  if (mask[q % m]) Y[q] = X[q];
}

// X(i, j) = 0 where mask(j) is set.
__kernel void cg_zero_columns(const int n, const int m, __global real* restrict X,
                              __global const uchar* restrict mask) {
  const int q = (int)get_global_id(0);
  if (q >= n * m) return;
  if (mask[q % m]) X[q] = 0;
}

// Sums value over the group into partial[group * m + j]; every work-item of the group must call it.
inline void cg_group_sum(real value, __local real* scratch, __global real* partial, const int m, const int j) {
  const int lid = (int)get_local_id(0);
  scratch[lid] = value;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (int stride = CG_DOT_GROUP / 2; stride > 0; stride /= 2) {
    if (lid < stride) scratch[lid] += scratch[lid + stride];
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  if (lid == 0) partial[(size_t)get_group_id(0) * m + j] = scratch[0];
  // The next column overwrites scratch: every work-item must be done reading this one's.
  barrier(CLK_LOCAL_MEM_FENCE);
}

// X(i, j) += alpha(j) P(i, j), R(i, j) -= alpha(j) Q(i, j), and the partial sums of R(i, j)^2 (rows as in
// cg_dot_columns), in one pass instead of two updates and a dot product.
__kernel void cg_update_columns(const int n, const int m, __global const real* restrict alpha,
                                __global const real* restrict P, __global const real* restrict Q,
                                __global real* restrict X, __global real* restrict R,
                                __global const uchar* restrict mask, __global real* restrict partial) {
  __local real scratch[CG_DOT_GROUP];
  const int first = (int)get_group_id(0) * CG_DOT_GROUP * CG_DOT_ROWS + (int)get_local_id(0);
  for (int j = 0; j < m; ++j) {
    if (!mask[j]) continue;
    const real a = alpha[j];
    real sum = 0;
    for (int rr = 0; rr < CG_DOT_ROWS; ++rr) {
      const int i = first + rr * CG_DOT_GROUP;
      if (i < n) {
        const size_t q = (size_t)i * m + j;
        X[q] += a * P[q];
        const real r = R[q] - a * Q[q];
        R[q] = r;
        sum += r * r;
      }
    }
    cg_group_sum(sum, scratch, partial, m, j);
  }
}

// Z(i, j) = dinv(i) R(i, j) and the partial sums of R(i, j) Z(i, j) (rows as in cg_dot_columns).
__kernel void cg_precondition_columns(const int n, const int m, __global const real* restrict dinv,
                                      __global const real* restrict R, __global real* restrict Z,
                                      __global const uchar* restrict mask, __global real* restrict partial) {
  __local real scratch[CG_DOT_GROUP];
  const int first = (int)get_group_id(0) * CG_DOT_GROUP * CG_DOT_ROWS + (int)get_local_id(0);
  for (int j = 0; j < m; ++j) {
    if (!mask[j]) continue;
    real sum = 0;
    for (int rr = 0; rr < CG_DOT_ROWS; ++rr) {
      const int i = first + rr * CG_DOT_GROUP;
      if (i < n) {
        const size_t q = (size_t)i * m + j;
        const real z = dinv[i] * R[q];
        Z[q] = z;
        sum += R[q] * z;
      }
    }
    cg_group_sum(sum, scratch, partial, m, j);
  }
}

// ---- The row-slab layout (for CPU devices) -------------------------------------------------------------------
// Work-item g owns the rows [g * rows_per_item, min(n, (g + 1) * rows_per_item)) and every column: it reads each
// row's m values as whole vectors (realv), front to back, and keeps its per-column sums in its own row of
// `partial` (no barriers, no local memory). Masked columns are left untouched, as in the kernels above.

typedef realv_mask maskv;
#define mask_tile(mask, j0) (-convert_realv_mask(vload_realv(0, (mask) + (j0))))

// The sum over the entries k0 .. k1 - 1 of a row of values[k] X(col_idx[k], j0 .. j0 + REALV_WIDTH - 1): a row's
// product with one whole vector of X's columns (m values per row of X).
inline realv cg_row_sum(const int k0, const int k1, __global const int* restrict col_idx,
                        __global const real* restrict values, __global const real* restrict X, const int m,
                        const int j0) {
  realv s = 0;
  for (int k = k0; k < k1; ++k) s += values[k] * vload_realv(0, X + (size_t)col_idx[k] * m + j0);
  return s;
}

// tail[j - whole] = sum over the entries k0 .. k1 - 1 of a row of values[k] X(col_idx[k], j), for the columns
// [whole, m) past the last whole vector: each entry read once for all of them, not once per column.
inline void cg_tail_sums(const int k0, const int k1, __global const int* restrict col_idx,
                         __global const real* restrict values, __global const real* restrict X, const int m,
                         const int whole, real* tail) {
  for (int j = whole; j < m; ++j) tail[j - whole] = 0;
  for (int k = k0; k < k1; ++k) {
    __global const real* xk = X + (size_t)col_idx[k] * m;
    for (int j = whole; j < m; ++j) tail[j - whole] += values[k] * xk[j];
  }
}

// Q = A P and pq(j) = sum_i P(i, j) Q(i, j) over the work-item's rows, into partial[g * m + j].
__kernel void cg_rows_spmm_dots(const int n, const int m, const int rows_per_item,
                                __global const int* restrict row_ptr, __global const int* restrict col_idx,
                                __global const real* restrict values, __global const real* restrict P,
                                __global real* restrict Q, __global const uchar* restrict mask,
                                __global real* restrict partial) {
  const int g = (int)get_global_id(0);
  const int i0 = g * rows_per_item, i1 = min(n, i0 + rows_per_item);
  __global real* acc = partial + (size_t)g * m;
  const int whole = m - m % REALV_WIDTH;
  for (int j = 0; j < m; ++j) acc[j] = 0;
  for (int i = i0; i < i1; ++i) {
    const int k0 = row_ptr[i], k1 = row_ptr[i + 1];
    __global const real* p_i = P + (size_t)i * m;
    __global real* q_i = Q + (size_t)i * m;
    for (int j0 = 0; j0 < whole; j0 += REALV_WIDTH) {
      const realv q = cg_row_sum(k0, k1, col_idx, values, P, m, j0);
      const maskv on = mask_tile(mask, j0);
      vstore_realv(select(vload_realv(0, q_i + j0), q, on), 0, q_i + j0);
      vstore_realv(vload_realv(0, acc + j0) + select((realv)0, vload_realv(0, p_i + j0) * q, on), 0, acc + j0);
    }
    if (whole == m) continue;
    real tail[REALV_WIDTH];
    cg_tail_sums(k0, k1, col_idx, values, P, m, whole, tail);
    for (int j = whole; j < m; ++j) {
      if (!mask[j]) continue;
      const real q = tail[j - whole];
      q_i[j] = q;
      acc[j] += p_i[j] * q;
    }
  }
}

// X += alpha P, R -= alpha Q per column, with rr(j) = sum R(i, j)^2 into partial[g * 2m + j] and
// rz(j) = sum dinv(i) R(i, j)^2 (the Jacobi-preconditioned r^T z) into partial[g * 2m + m + j].
__kernel void cg_rows_update_precondition(const int n, const int m, const int rows_per_item,
                                          __global const real* restrict alpha, __global const real* restrict P,
                                          __global const real* restrict Q, __global real* restrict X,
                                          __global real* restrict R, __global const real* restrict dinv,
                                          __global const uchar* restrict mask, __global real* restrict partial) {
  const int g = (int)get_global_id(0);
  const int i0 = g * rows_per_item, i1 = min(n, i0 + rows_per_item);
  __global real* rr = partial + (size_t)g * 2 * m;
  __global real* rz = rr + m;
  const int whole = m - m % REALV_WIDTH;
  for (int j = 0; j < 2 * m; ++j) rr[j] = 0;
  for (int i = i0; i < i1; ++i) {
    const size_t row = (size_t)i * m;
    const real d = dinv[i];
    for (int j0 = 0; j0 < whole; j0 += REALV_WIDTH) {
      const maskv on = mask_tile(mask, j0);
      const realv a = vload_realv(0, alpha + j0);
      const realv x = vload_realv(0, X + row + j0);
      vstore_realv(select(x, x + a * vload_realv(0, P + row + j0), on), 0, X + row + j0);
      const realv r0 = vload_realv(0, R + row + j0);
      const realv r = select(r0, r0 - a * vload_realv(0, Q + row + j0), on);
      vstore_realv(r, 0, R + row + j0);
      const realv r2 = select((realv)0, r * r, on);
      vstore_realv(vload_realv(0, rr + j0) + r2, 0, rr + j0);
      vstore_realv(vload_realv(0, rz + j0) + d * r2, 0, rz + j0);
    }
    for (int j = whole; j < m; ++j) {
      if (!mask[j]) continue;
      X[row + j] += alpha[j] * P[row + j];
      const real r = R[row + j] - alpha[j] * Q[row + j];
      R[row + j] = r;
      rr[j] += r * r;
      rz[j] += d * r * r;
    }
  }
}

// P = dinv R + beta P per column: the Jacobi step and the new search direction in one pass, with no Z block.
__kernel void cg_rows_precondition_xpay(const int n, const int m, const int rows_per_item,
                                        __global const real* restrict dinv, __global const real* restrict R,
                                        __global const real* restrict beta, __global real* restrict P,
                                        __global const uchar* restrict mask) {
  const int g = (int)get_global_id(0);
  const int i0 = g * rows_per_item, i1 = min(n, i0 + rows_per_item);
  const int whole = m - m % REALV_WIDTH;
  for (int i = i0; i < i1; ++i) {
    const size_t row = (size_t)i * m;
    const real d = dinv[i];
    for (int j0 = 0; j0 < whole; j0 += REALV_WIDTH) {
      const realv p = vload_realv(0, P + row + j0);
      const realv next = d * vload_realv(0, R + row + j0) + vload_realv(0, beta + j0) * p;
      vstore_realv(select(p, next, mask_tile(mask, j0)), 0, P + row + j0);
    }
    for (int j = whole; j < m; ++j)
      if (mask[j]) P[row + j] = d * R[row + j] + beta[j] * P[row + j];
  }
}

// The same two fused steps in the one-work-item-per-entry layout of the kernels above (for GPUs): rr and rz
// partial sums per group, at partial[group * 2m + j] and partial[group * 2m + m + j].
__kernel void cg_update_precondition_columns(const int n, const int m, __global const real* restrict alpha,
                                             __global const real* restrict P, __global const real* restrict Q,
                                             __global real* restrict X, __global real* restrict R,
                                             __global const real* restrict dinv, __global const uchar* restrict mask,
                                             __global real* restrict partial) {
  __local real scratch[CG_DOT_GROUP];
  const int first = (int)get_group_id(0) * CG_DOT_GROUP * CG_DOT_ROWS + (int)get_local_id(0);
  // cg_group_sum writes partial[group * stride + j]: a stride of 2m interleaves the two sums per group.
  __global real* rr_part = partial;
  __global real* rz_part = partial + m;
  for (int j = 0; j < m; ++j) {
    if (!mask[j]) continue;
    const real a = alpha[j];
    real rr = 0, rz = 0;
    for (int k = 0; k < CG_DOT_ROWS; ++k) {
      const int i = first + k * CG_DOT_GROUP;
      if (i < n) {
        const size_t q = (size_t)i * m + j;
        X[q] += a * P[q];
        const real r = R[q] - a * Q[q];
        R[q] = r;
        rr += r * r;
        rz += dinv[i] * r * r;
      }
    }
    cg_group_sum(rr, scratch, rr_part, 2 * m, j);
    cg_group_sum(rz, scratch, rz_part, 2 * m, j);
  }
}

// P(i, j) = dinv(i) R(i, j) + beta(j) P(i, j).
__kernel void cg_precondition_xpay_columns(const int n, const int m, __global const real* restrict dinv,
                                           __global const real* restrict R, __global const real* restrict beta,
                                           __global real* restrict P, __global const uchar* restrict mask) {
  const int q = (int)get_global_id(0);
  if (q >= n * m) return;
  const int i = q / m, j = q - i * m;
  if (mask[j]) P[q] = dinv[i] * R[q] + beta[j] * P[q];
}

// ---- Sparse products of the multigrid cycle (solvers/morphcl/amg.hpp) -------------------------------------------
// One kernel for the four products of a V-cycle, by `mode` (the same for every work-item of a launch):
//   0: Y = A X (restriction, A rectangular)      1: Y = B - A X (residual)
//   2: Y += A X (prolongation and correction)    3: Y = X + w ∘ (B - A X) (a damped Jacobi sweep, A square)
// A is CSR with n rows; X has as many rows as A has columns, Y (and B) n. B and w are read only in the modes that
// use them (the host passes any buffer otherwise).
#define CG_CSR_PRODUCT 0
#define CG_CSR_RESIDUAL 1
#define CG_CSR_ADD 2
#define CG_CSR_SWEEP 3
// Y = B - A (w o X) with X = B: the residual of a Jacobi sweep from zero; Y = w o B + A X: that sweep, corrected.
#define CG_CSR_JACOBI_RESIDUAL 4
#define CG_CSR_JACOBI_ADD 5

// The rows layout: work-item g owns rows [g * rows_per_item, ...) and every column, as the kernels above.
__kernel void cg_rows_csr(const int n, const int m, const int rows_per_item, const int mode,
                          __global const int* restrict row_ptr, __global const int* restrict col_idx,
                          __global const real* restrict values, __global const real* restrict X,
                          __global const real* restrict B, __global const real* restrict w,
                          __global real* restrict Y, __global const uchar* restrict mask) {
  const int g = (int)get_global_id(0);
  const int i0 = g * rows_per_item, i1 = min(n, i0 + rows_per_item);
  const int whole = m - m % REALV_WIDTH;
  for (int i = i0; i < i1; ++i) {
    const int k0 = row_ptr[i], k1 = row_ptr[i + 1];
    const size_t row = (size_t)i * m;
    const real wi = mode == CG_CSR_SWEEP || mode == CG_CSR_JACOBI_ADD ? w[i] : (real)0;
    for (int j0 = 0; j0 < whole; j0 += REALV_WIDTH) {
      realv s = 0;
      if (mode == CG_CSR_JACOBI_RESIDUAL)
        for (int k = k0; k < k1; ++k)
          s += values[k] * w[col_idx[k]] * vload_realv(0, X + (size_t)col_idx[k] * m + j0);
      else
        s = cg_row_sum(k0, k1, col_idx, values, X, m, j0);
      const realv old = vload_realv(0, Y + row + j0);
      realv y = s;
      if (mode == CG_CSR_RESIDUAL || mode == CG_CSR_JACOBI_RESIDUAL) y = vload_realv(0, B + row + j0) - s;
      else if (mode == CG_CSR_ADD) y = old + s;
      else if (mode == CG_CSR_SWEEP) y = vload_realv(0, X + row + j0) + wi * (vload_realv(0, B + row + j0) - s);
      else if (mode == CG_CSR_JACOBI_ADD) y = wi * vload_realv(0, B + row + j0) + s;
      vstore_realv(select(old, y, mask_tile(mask, j0)), 0, Y + row + j0);
    }
    if (whole == m) continue;
    // The tail of fewer than REALV_WIDTH columns (all of a narrow block): each entry of the row read once for all of
    // them, not once per column.
    real tail[REALV_WIDTH];
    for (int j = whole; j < m; ++j) tail[j - whole] = 0;
    for (int k = k0; k < k1; ++k) {
      const real a = mode == CG_CSR_JACOBI_RESIDUAL ? values[k] * w[col_idx[k]] : values[k];
      __global const real* xk = X + (size_t)col_idx[k] * m;
      for (int j = whole; j < m; ++j) tail[j - whole] += a * xk[j];
    }
    for (int j = whole; j < m; ++j) {
      if (!mask[j]) continue;
      const real s = tail[j - whole];
      real y = s;
      if (mode == CG_CSR_RESIDUAL || mode == CG_CSR_JACOBI_RESIDUAL) y = B[row + j] - s;
      else if (mode == CG_CSR_ADD) y = Y[row + j] + s;
      else if (mode == CG_CSR_SWEEP) y = X[row + j] + wi * (B[row + j] - s);
      else if (mode == CG_CSR_JACOBI_ADD) y = wi * B[row + j] + s;
      Y[row + j] = y;
    }
  }
}

// The entries layout: work-item q = i * m + j computes Y(i, j).
__kernel void cg_csr_columns(const int n, const int m, const int mode, __global const int* restrict row_ptr,
                             __global const int* restrict col_idx, __global const real* restrict values,
                             __global const real* restrict X, __global const real* restrict B,
                             __global const real* restrict w, __global real* restrict Y,
                             __global const uchar* restrict mask) {
  const int q = (int)get_global_id(0);
  if (q >= n * m) return;
  const int i = q / m, j = q - i * m;
  if (!mask[j]) return;
  real s = 0;
  if (mode == CG_CSR_JACOBI_RESIDUAL)
    for (int k = row_ptr[i]; k < row_ptr[i + 1]; ++k) s += values[k] * w[col_idx[k]] * X[(size_t)col_idx[k] * m + j];
  else
    for (int k = row_ptr[i]; k < row_ptr[i + 1]; ++k) s += values[k] * X[(size_t)col_idx[k] * m + j];
  real y = s;
  if (mode == CG_CSR_RESIDUAL || mode == CG_CSR_JACOBI_RESIDUAL) y = B[q] - s;
  else if (mode == CG_CSR_ADD) y = Y[q] + s;
  else if (mode == CG_CSR_SWEEP) y = X[q] + w[i] * (B[q] - s);
  else if (mode == CG_CSR_JACOBI_ADD) y = w[i] * B[q] + s;
  Y[q] = y;
}

// The rows layout's Jacobi sweep Y = X + w o (B - A X) with by(j) = sum_i B(i, j) Y(i, j) over the work-item's rows
// into partial[g * m + j]: the V-cycle's last sweep, which yields CG's r^T z as it writes z.
__kernel void cg_rows_sweep_dots(const int n, const int m, const int rows_per_item,
                                 __global const int* restrict row_ptr, __global const int* restrict col_idx,
                                 __global const real* restrict values, __global const real* restrict X,
                                 __global const real* restrict B, __global const real* restrict w,
                                 __global real* restrict Y, __global const uchar* restrict mask,
                                 __global real* restrict partial) {
  const int g = (int)get_global_id(0);
  const int i0 = g * rows_per_item, i1 = min(n, i0 + rows_per_item);
  __global real* acc = partial + (size_t)g * m;
  const int whole = m - m % REALV_WIDTH;
  for (int j = 0; j < m; ++j) acc[j] = 0;
  for (int i = i0; i < i1; ++i) {
    const int k0 = row_ptr[i], k1 = row_ptr[i + 1];
    const size_t row = (size_t)i * m;
    const real wi = w[i];
    for (int j0 = 0; j0 < whole; j0 += REALV_WIDTH) {
      const realv s = cg_row_sum(k0, k1, col_idx, values, X, m, j0);
      const realv b = vload_realv(0, B + row + j0);
      const realv y = vload_realv(0, X + row + j0) + wi * (b - s);
      const maskv on = mask_tile(mask, j0);
      vstore_realv(select(vload_realv(0, Y + row + j0), y, on), 0, Y + row + j0);
      vstore_realv(vload_realv(0, acc + j0) + select((realv)0, b * y, on), 0, acc + j0);
    }
    if (whole == m) continue;
    real tail[REALV_WIDTH];
    cg_tail_sums(k0, k1, col_idx, values, X, m, whole, tail);
    for (int j = whole; j < m; ++j) {
      if (!mask[j]) continue;
      const real y = X[row + j] + wi * (B[row + j] - tail[j - whole]);
      Y[row + j] = y;
      acc[j] += B[row + j] * y;
    }
  }
}

// ---- The rows layout of the unfused operations (what a preconditioner other than Jacobi needs) -----------------

// X += alpha P, R -= alpha Q per column, with rr(j) = sum R(i, j)^2 over the work-item's rows into
// partial[g * m + j].
__kernel void cg_rows_update(const int n, const int m, const int rows_per_item, __global const real* restrict alpha,
                             __global const real* restrict P, __global const real* restrict Q,
                             __global real* restrict X, __global real* restrict R,
                             __global const uchar* restrict mask, __global real* restrict partial) {
  const int g = (int)get_global_id(0);
  const int i0 = g * rows_per_item, i1 = min(n, i0 + rows_per_item);
  __global real* rr = partial + (size_t)g * m;
  const int whole = m - m % REALV_WIDTH;
  for (int j = 0; j < m; ++j) rr[j] = 0;
  for (int i = i0; i < i1; ++i) {
    const size_t row = (size_t)i * m;
    for (int j0 = 0; j0 < whole; j0 += REALV_WIDTH) {
      const maskv on = mask_tile(mask, j0);
      const realv a = vload_realv(0, alpha + j0);
      const realv x = vload_realv(0, X + row + j0);
      vstore_realv(select(x, x + a * vload_realv(0, P + row + j0), on), 0, X + row + j0);
      const realv r0 = vload_realv(0, R + row + j0);
      const realv r = select(r0, r0 - a * vload_realv(0, Q + row + j0), on);
      vstore_realv(r, 0, R + row + j0);
      vstore_realv(vload_realv(0, rr + j0) + select((realv)0, r * r, on), 0, rr + j0);
    }
    for (int j = whole; j < m; ++j) {
      if (!mask[j]) continue;
      X[row + j] += alpha[j] * P[row + j];
      const real r = R[row + j] - alpha[j] * Q[row + j];
      R[row + j] = r;
      rr[j] += r * r;
    }
  }
}

// out(j) = sum X(i, j) Y(i, j) over the work-item's rows into partial[g * m + j].
__kernel void cg_rows_dots(const int n, const int m, const int rows_per_item, __global const real* restrict X,
                           __global const real* restrict Y, __global const uchar* restrict mask,
                           __global real* restrict partial) {
  const int g = (int)get_global_id(0);
  const int i0 = g * rows_per_item, i1 = min(n, i0 + rows_per_item);
  __global real* acc = partial + (size_t)g * m;
  const int whole = m - m % REALV_WIDTH;
  for (int j = 0; j < m; ++j) acc[j] = 0;
  for (int i = i0; i < i1; ++i) {
    const size_t row = (size_t)i * m;
    for (int j0 = 0; j0 < whole; j0 += REALV_WIDTH) {
      const realv xy = vload_realv(0, X + row + j0) * vload_realv(0, Y + row + j0);
      vstore_realv(vload_realv(0, acc + j0) + select((realv)0, xy, mask_tile(mask, j0)), 0, acc + j0);
    }
    for (int j = whole; j < m; ++j)
      if (mask[j]) acc[j] += X[row + j] * Y[row + j];
  }
}

// mode 0: Y = X + beta Y per column (the new search direction); mode 1: Y = w ∘ X (a diagonal scaling); mode 2:
// Y = X (a copy).
__kernel void cg_rows_scale(const int n, const int m, const int rows_per_item, const int mode,
                            __global const real* restrict X, __global const real* restrict beta,
                            __global const real* restrict w, __global real* restrict Y,
                            __global const uchar* restrict mask) {
  const int g = (int)get_global_id(0);
  const int i0 = g * rows_per_item, i1 = min(n, i0 + rows_per_item);
  const int whole = m - m % REALV_WIDTH;
  for (int i = i0; i < i1; ++i) {
    const size_t row = (size_t)i * m;
    const real wi = mode == 1 ? w[i] : (real)0;
    for (int j0 = 0; j0 < whole; j0 += REALV_WIDTH) {
      const realv y = vload_realv(0, Y + row + j0), x = vload_realv(0, X + row + j0);
      const realv next = mode == 1 ? wi * x : mode == 2 ? x : x + vload_realv(0, beta + j0) * y;
      vstore_realv(select(y, next, mask_tile(mask, j0)), 0, Y + row + j0);
    }
    for (int j = whole; j < m; ++j)
      if (mask[j])
        Y[row + j] = mode == 1 ? wi * X[row + j] : mode == 2 ? X[row + j] : X[row + j] + beta[j] * Y[row + j];
  }
}

#ifdef MORPHCL_DOUBLE
// ---- Blocks kept in double on the device (host/methods/frame_solve.hpp's resident solves) ----
// A float solve refined in double, and a double solve, that keep B, X and the residuals on the device: the blocks
// move between precisions and pitches here instead of through the host. Every kernel has a work-item per entry of
// its output, q = i * pitch + j (neighbouring work-items touch neighbouring values, in either layout).

// Y(i, j) = s_i X(i, j) for j < m and 0 in Y's padding (s_i = scale[i] if scaled, else 1); X's rows x_pitch apart.
#define CG_CONVERT_KERNEL(name, from_t, to_t)                                                                        \
  __kernel void name(const int n, const int m, const int x_pitch, __global const from_t* restrict X,               \
                     const int scaled, __global const double* restrict scale, const int y_pitch,                    \
                     __global to_t* restrict Y) {                                                                   \
    const size_t q = get_global_id(0);                                                                              \
    if (q >= (size_t)n * y_pitch) return;                                                                           \
    const int i = (int)(q / y_pitch), j = (int)(q - (size_t)i * y_pitch);                                         \
    const double s = scaled ? scale[i] : 1.0;                                                                       \
    Y[q] = j < m ? (to_t)(s * (double)X[(size_t)i * x_pitch + j]) : (to_t)0;                                       \
  }
CG_CONVERT_KERNEL(cg_convert_float_double, float, double)
CG_CONVERT_KERNEL(cg_convert_double_double, double, double)
CG_CONVERT_KERNEL(cg_convert_double_float, double, float)

// dX(i, j) = s_i D(i, j) and X(i, j) += dX(i, j) for j < m (a correction solved in D's precision, added in double);
// D's rows d_pitch apart, X's and dX's pitch apart.
#define CG_ADD_SCALED_KERNEL(name, from_t)                                                                           \
  __kernel void name(const int n, const int m, const int d_pitch, __global const from_t* restrict D,               \
                     const int scaled, __global const double* restrict scale, const int pitch,                      \
                     __global double* restrict dX, __global double* restrict X) {                                   \
    const size_t q = get_global_id(0);                                                                              \
    if (q >= (size_t)n * pitch) return;                                                                             \
    const int i = (int)(q / pitch), j = (int)(q - (size_t)i * pitch);                                             \
    if (j >= m) return;                                                                                             \
    const double d = (scaled ? scale[i] : 1.0) * (double)D[(size_t)i * d_pitch + j];                               \
    dX[q] = d;                                                                                                      \
    X[q] += d;                                                                                                      \
  }
CG_ADD_SCALED_KERNEL(cg_add_scaled_float, float)
CG_ADD_SCALED_KERNEL(cg_add_scaled_double, double)

// The projection onto a basis W with V = K W (solvers/morphcl/projection.hpp): W and V column-major, n rows
// each column, the first k columns used. cg_basis_partials: a work-item per (chunk c, basis vector a,
// column j), the sum over the chunk's rows [c * chunk_rows, (c + 1) * chunk_rows) of W(i, a) B(i, j) - V(i, a) X(i, j),
// into partial[(c * k + a) * m + j].
__kernel void cg_basis_partials(const int n, const int m, const int pitch, const int k, const int chunk_rows,
                                const int chunks, __global const double* restrict W,
                                __global const double* restrict V, __global const double* restrict B,
                                __global const double* restrict X, __global double* restrict partial) {
  const size_t q = get_global_id(0);
  if (q >= (size_t)chunks * k * m) return;
  const int j = (int)(q % m), a = (int)((q / m) % k), c = (int)(q / ((size_t)m * k));
  const int i0 = c * chunk_rows, i1 = min(n, i0 + chunk_rows);
  const size_t w = (size_t)a * n;
  double sum = 0;
  for (int i = i0; i < i1; ++i) {
    const size_t e = (size_t)i * pitch + j;
    sum += W[w + i] * B[e] - V[w + i] * X[e];
  }
  partial[q] = sum;
}

// C(a, j) = the sum of cg_basis_partials' chunks, in chunk order (the same result on every run).
__kernel void cg_basis_sum(const int m, const int k, const int chunks, __global const double* restrict partial,
                           __global double* restrict C) {
  const size_t q = get_global_id(0);
  if (q >= (size_t)k * m) return;
  double sum = 0;
  for (int c = 0; c < chunks; ++c) sum += partial[(size_t)c * k * m + q];
  C[q] = sum;
}

// X(i, j) += sum over a < k of W(i, a) C(a, j), for j < m (C k by m, row-major).
__kernel void cg_basis_add(const int n, const int m, const int pitch, const int k, __global const double* restrict W,
                           __global const double* restrict C, __global double* restrict X) {
  const size_t q = get_global_id(0);
  if (q >= (size_t)n * pitch) return;
  const int i = (int)(q / pitch), j = (int)(q - (size_t)i * pitch);
  if (j >= m) return;
  double sum = 0;
  for (int a = 0; a < k; ++a) sum += W[(size_t)a * n + i] * C[(size_t)a * m + j];
  X[q] += sum;
}

// V(:, a) = K W(:, a) for the columns first <= a < first + count (K in CSR, in double): the basis's K W made where
// it is kept instead of sent. A work-item per (a, i), rows fastest.
__kernel void cg_basis_times(const int n, const int first, const int count, __global const int* restrict row_ptr,
                             __global const int* restrict col_idx, __global const double* restrict values,
                             __global const double* restrict W, __global double* restrict V) {
  const size_t q = get_global_id(0);
  if (q >= (size_t)n * count) return;
  const int i = (int)(q % n), a = first + (int)(q / n);
  const size_t w = (size_t)a * n;
  double sum = 0;
  for (int k = row_ptr[i]; k < row_ptr[i + 1]; ++k) sum += values[k] * W[w + col_idx[k]];
  V[w + i] = sum;
}
#endif
