// n-way linear blending (eq. 4.1 of the chapter) with per-vertex transition states.
#ifndef MORPHCL_COMMON_CLH
#include "common.clh"
#endif

// Value j of frame f (vertex j / dim, coordinate j % dim), with w = weights[f]:
//   acc = sum_k w[k] * shapes[k][j]
//   out[f][j] = acc                                          without a mask
//   out[f][j] = shapes[0][j] + mask[j] * (acc - shapes[0][j])   with one (mask 0 keeps the source exactly)
// The mask is per value (each vertex's factor repeated dim times) so that it loads like a shape.
inline real blend_value(__global const real* shapes, __global const real* w, __global const real* mask,
                        int n_shapes, int n_values, int has_mask, int j) {
  const real source = shapes[j];
  real acc = w[0] * source;
  for (int k = 1; k < n_shapes; ++k) acc += w[k] * shapes[(size_t)k * (size_t)n_values + (size_t)j];
  return has_mask ? source + mask[j] * (acc - source) : acc;
}

// Frames per work-item; the host sets it with -DBLEND_FRAMES_PER_ITEM, a constant so the frame loop unrolls.
#ifndef BLEND_FRAMES_PER_ITEM
#define BLEND_FRAMES_PER_ITEM 8
#endif

// The shape count, when the host fixes it at build time (-DBLEND_N_SHAPES), unrolls the loop over shapes.
#ifdef BLEND_N_SHAPES
#define N_SHAPES BLEND_N_SHAPES
#else
#define N_SHAPES n_shapes
#endif

// Whether a mask applies, fixed at build time (-DBLEND_MASKED=0 or 1) so the frame loop has no branch on it.
#ifdef BLEND_MASKED
#define HAS_MASK BLEND_MASKED
#else
#define HAS_MASK has_mask
#endif

// Work-item (q, tile) writes the q-th 64-byte-aligned vector of each frame of its tile of BLEND_FRAMES_PER_ITEM frames,
// so every store is a whole cache line; the inputs it reads stay in L1 across the tile. The work-item just past
// a frame's last whole vector writes that frame's unaligned head and tail value by value.
//   shapes   n_shapes by n_values       (n_values = n_vertices * dim)
//   weights  n_frames by n_shapes       (the block's frames only)
//   mask     n_values, read only when has_mask != 0
//   out      n_frames by n_values
// Global size: (at least n_values / REALV_WIDTH + 1, ceil(n_frames / BLEND_FRAMES_PER_ITEM)).
// Indices are unsigned: PoCL vectorises the frame loop of this form about 1.5x better than with int indices.
__kernel void blend_frames(__global const real* restrict shapes, __global const real* restrict weights,
                           __global const real* restrict mask, __global real* restrict out, const int n_shapes,
                           const int n_values, const int n_frames, const int has_mask) {
  const uint q = (uint)get_global_id(0);
  const uint n = (uint)n_values;
  if (q > n / REALV_WIDTH) return;
  const int f0 = (int)get_global_id(1) * BLEND_FRAMES_PER_ITEM;
  const int f1 = min(f0 + BLEND_FRAMES_PER_ITEM, n_frames);
  for (int f = f0; f < f1; ++f) {
    __global const real* w = weights + (size_t)f * (size_t)n_shapes;
    __global real* frame = out + (size_t)f * n;
    const uint pad = min((uint)aligned_offset((size_t)f * n), n);
    const uint n_whole = (n - pad) / REALV_WIDTH;
    if (q < n_whole) {
      const uint j = pad + q * REALV_WIDTH;
      const realv source = vload_realv(0, shapes + j);
      realv acc = w[0] * source;
      for (int k = 1; k < N_SHAPES; ++k) acc += w[k] * vload_realv(0, shapes + (size_t)k * n + j);
      if (HAS_MASK) acc = source + vload_realv(0, mask + j) * (acc - source);
      store_realv_streaming(acc, frame + j);
    } else if (q == n_whole) {
      for (uint j = 0; j < pad; ++j) frame[j] = blend_value(shapes, w, mask, N_SHAPES, n_values, HAS_MASK, (int)j);
      for (uint j = pad + n_whole * REALV_WIDTH; j < n; ++j)
        frame[j] = blend_value(shapes, w, mask, N_SHAPES, n_values, HAS_MASK, (int)j);
    }
  }
}

// The full transition state: every vertex of every frame has its own weights.
//   vertex_weights  n_frames by n_vertices by n_shapes
//   out             n_frames by n_values
// One work-item per value, walking the block's frames.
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
