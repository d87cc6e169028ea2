// Column-batched operations of the Jacobi PCG (solvers/morphcl/batched_pcg.hpp) on #n by #m row-major blocks.
// Every kernel skips the columns whose mask byte is 0, leaving them untouched.
#ifndef MORPHCL_COMMON_CLH
#include "common.clh"
#endif

// The work-group size of cg_dot_columns; the host launches it with exactly this many work-items per group.
#define CG_DOT_GROUP 128

// Work-item q = i * m + j computes Y(i, j) = sum_k A(i, k) X(k, j) for CSR A.
//   row_ptr  n + 1, col_idx and values  nnz, X and Y  n by m, mask  m
__kernel void cg_spmm_columns(const int n, const int m, __global const int* restrict row_ptr,
                              __global const int* restrict col_idx, __global const real* restrict values,
                              __global const real* restrict X, __global real* restrict Y,
                              __global const uchar* restrict mask) {
  const int q = (int)get_global_id(0);
  if (q >= n * m) return;
  const int i = q / m, j = q - i * m;
  if (!mask[j]) return;
  real sum = 0;
  for (int k = row_ptr[i]; k < row_ptr[i + 1]; ++k) sum += values[k] * X[(size_t)col_idx[k] * m + j];
  Y[q] = sum;
}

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
