// Orientation-aware interpolation (section 4.1.1): one affine matrix per frame applied to every vertex.
#ifndef MORPHCL_COMMON_CLH
#include "common.clh"
#endif

// Frame f of the block, value j (vertex i = j / dim, coordinate c = j % dim):
//   out[f][j] = sum_d M_f[c][d] * source[i][d] + M_f[c][dim] + t_f * residual[j]
// where M_f = [A(t_f) | c(t_f) - A(t_f) c0] is dim by (dim + 1), row-major, and residual is the non-affine
// remainder E = V1 - (A V0 + translation), so t = 1 lands on the target exactly.
// As in blend_frames, a work-item owns one value and walks the frames.
//   source    n_values (#V by dim)
//   residual  n_values
//   matrices  n_frames by dim by (dim + 1)
//   ts        n_frames
//   out       n_frames by n_values
__kernel void apply_affine_frames(__global const real* restrict source, __global const real* restrict residual,
                                  __global const real* restrict matrices, __global const real* restrict ts,
                                  __global real* restrict out, const int n_values, const int dim,
                                  const int n_frames) {
  const int j = (int)get_global_id(0);
  if (j >= n_values) return;
  const int c = j % dim;
  __global const real* v = source + (j - c);
  const real e = residual[j];
  const int row = dim + 1;
  for (int f = 0; f < n_frames; ++f) {
    __global const real* m = matrices + ((size_t)f * (size_t)dim + (size_t)c) * (size_t)row;
    real acc = m[dim] + ts[f] * e;
    for (int d = 0; d < dim; ++d) acc += m[d] * v[d];
    out[(size_t)f * (size_t)n_values + (size_t)j] = acc;
  }
}
