// Orientation-aware interpolation (section 4.1.1): one affine matrix per frame applied to every vertex.
#ifndef MORPHCL_COMMON_CLH
#include "common.clh"
#endif

// Frames per work-item and the dimension (2 or 3); the host sets both with -D, so the loops unroll.
#ifndef AFFINE_FRAMES_PER_ITEM
#define AFFINE_FRAMES_PER_ITEM 8
#endif
#ifndef AFFINE_DIM
#define AFFINE_DIM 3
#endif

// Value j of frame f (vertex i = j / dim, coordinate c = j % dim):
//   out[f][j] = sum_d M_f[c][d] * v0[i][d] + M_f[c][dim] + t_f * residual[j]
// where M_f = [A(t_f) | c(t_f) - A(t_f) c0] is dim by (dim + 1), row-major, and the residual is the non-affine
// remainder, so t = 1 lands on the target exactly. The source comes as dim columns spread over the values,
// columns[d][j] = v0[j / dim][d], so that 64 consecutive bytes of output need 64 consecutive bytes of each input.
//   columns   dim by n_values
//   residual  n_values
//   matrices  n_frames by dim by (dim + 1)
//   ts        n_frames
//   out       n_frames by n_values
inline real affine_value(__global const real* columns, __global const real* residual, __global const real* m,
                         real t, int n_values, int dim, int j) {
  const int c = j % dim;
  real acc = m[c * (dim + 1) + dim] + t * residual[j];
  for (int d = 0; d < dim; ++d) acc += m[c * (dim + 1) + d] * columns[(size_t)d * (size_t)n_values + (size_t)j];
  return acc;
}

// As blend_frames: work-item (q, tile) writes the q-th 64-byte-aligned vector of each frame of its tile, and the
// work-item just past the last whole vector writes the frame's unaligned head and tail value by value. A vector
// starting at value j has lane l on coordinate (j + l) % dim: the host lays out M's entries per lane for each of
// the dim phases j % dim, so the kernel loads its coefficients as vectors instead of picking them lane by lane.
//   coefficients  n_frames by dim (phase) by (dim + 1) (entry) by REALV_WIDTH (lane):
//                 lane l of phase p, entry d is M_f[(p + l) % dim][d]
// Global size: (at least n_values / REALV_WIDTH + 1, ceil(n_frames / AFFINE_FRAMES_PER_ITEM)).
// Indices are unsigned, as in blend_frames (PoCL vectorises this form better).
__kernel void apply_affine_frames(__global const real* restrict columns, __global const real* restrict residual,
                                  __global const real* restrict matrices, __global const real* restrict coefficients,
                                  __global const real* restrict ts, __global real* restrict out, const int n_values,
                                  const int n_frames) {
  const uint q = (uint)get_global_id(0);
  const uint n = (uint)n_values;
  if (q > n / REALV_WIDTH) return;
  const int f0 = (int)get_global_id(1) * AFFINE_FRAMES_PER_ITEM;
  const int f1 = min(f0 + AFFINE_FRAMES_PER_ITEM, n_frames);
  for (int f = f0; f < f1; ++f) {
    const real t = ts[f];
    __global real* frame = out + (size_t)f * n;
    const uint pad = min((uint)aligned_offset((size_t)f * n), n);
    const uint n_whole = (n - pad) / REALV_WIDTH;
    if (q < n_whole) {
      const uint j = pad + q * REALV_WIDTH;
      __global const real* cf =
          coefficients + ((size_t)f * AFFINE_DIM + (size_t)(j % AFFINE_DIM)) * (size_t)(AFFINE_DIM + 1) * REALV_WIDTH;
      realv acc = vload_realv(AFFINE_DIM, cf) + t * vload_realv(0, residual + j);
      for (int d = 0; d < AFFINE_DIM; ++d) acc += vload_realv(d, cf) * vload_realv(0, columns + (size_t)d * n + j);
      store_realv_streaming(acc, frame + j);
    } else if (q == n_whole) {
      __global const real* m = matrices + (size_t)f * (size_t)(AFFINE_DIM * (AFFINE_DIM + 1));
      for (uint j = 0; j < pad; ++j) frame[j] = affine_value(columns, residual, m, t, n_values, AFFINE_DIM, (int)j);
      for (uint j = pad + n_whole * REALV_WIDTH; j < n; ++j)
        frame[j] = affine_value(columns, residual, m, t, n_values, AFFINE_DIM, (int)j);
    }
  }
}
