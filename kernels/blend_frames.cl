// n-way linear blending (eq. 4.1 of the chapter) with per-vertex transition states.
#ifndef MORPHCL_COMMON_CLH
#include "common.clh"
#endif

// Frame f of the block, value j (vertex j / dim, coordinate j % dim):
//   acc = sum_k weights[f][k] * shapes[k][j]
//   out[f][j] = acc                                    without a mask
//   out[f][j] = shapes[0][j] + mask[i] * (acc - shapes[0][j])   with one (mask 0 keeps the source exactly)
// Each work-item owns one value j and walks the frames, so its inputs stay in registers or L1 while the
// frames are written as n_frames sequential streams.
//   shapes   n_shapes by n_values       (n_values = n_vertices * dim)
//   weights  n_frames by n_shapes       (the block's frames only)
//   mask     n_vertices, read only when has_mask != 0
//   out      n_frames by n_values
__kernel void blend_frames(__global const real* restrict shapes, __global const real* restrict weights,
                           __global const real* restrict mask, __global real* restrict out, const int n_shapes,
                           const int n_values, const int dim, const int n_frames, const int has_mask) {
  const int j = (int)get_global_id(0);
  if (j >= n_values) return;
  const real source = shapes[j];
  const real m = has_mask ? mask[j / dim] : (real)1;
  for (int f = 0; f < n_frames; ++f) {
    __global const real* w = weights + (size_t)f * (size_t)n_shapes;
    real acc = w[0] * source;
    for (int k = 1; k < n_shapes; ++k) acc += w[k] * shapes[(size_t)k * (size_t)n_values + (size_t)j];
    out[(size_t)f * (size_t)n_values + (size_t)j] = has_mask ? source + m * (acc - source) : acc;
  }
}

// The full transition state: every vertex of every frame has its own weights.
//   vertex_weights  n_frames by n_vertices by n_shapes
__kernel void blend_frames_per_vertex(__global const real* restrict shapes,
                                      __global const real* restrict vertex_weights, __global real* restrict out,
                                      const int n_shapes, const int n_values, const int dim, const int n_frames) {
  const int j = (int)get_global_id(0);
  if (j >= n_values) return;
  const size_t n_vertices = (size_t)(n_values / dim);
  const size_t i = (size_t)(j / dim);
  for (int f = 0; f < n_frames; ++f) {
    __global const real* w = vertex_weights + ((size_t)f * n_vertices + i) * (size_t)n_shapes;
    real acc = (real)0;
    for (int k = 0; k < n_shapes; ++k) acc += w[k] * shapes[(size_t)k * (size_t)n_values + (size_t)j];
    out[(size_t)f * (size_t)n_values + (size_t)j] = acc;
  }
}
