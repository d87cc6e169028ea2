// Differential frames on the device: each pass's right-hand sides and starts are assembled where the batched PCG
// solves them, and its solutions kept there for the passes after it (host/methods/differential_device.cpp).
//
// Rows are the solved system's (the free vertices, renumbered); the block's frames are numbered from 0. Per row r,
// in the device precision:
//   coef[r * 4 dim + ...]   d delta0, d (delta1 - delta0), V0, V1 - V0 (each dim values; d the row's degree)
//   state[r * n_frames + f] the transition state of row r's vertex in frame f
//   fa_ptr / fa_anchor / fa_value: row r's couplings to anchors (K_fa in compressed rows, anchor numbers)
//   anchor[a * 2 dim + ...] V0 and V1 - V0 of anchor a; anchor_state[f * n_anchors + a] its state in frame f
// B (the right-hand sides) and X (the starts) are the pass's blocks, `pitch` values per row, columns k * dim + c for
// the pass's frame frames[k]; `solved` holds every solved frame of the block, columns f * dim + c, solved_pitch
// values per row (all of a row's frames together, as the host reads them: it places the frames in mesh order, a row
// at a time).

#ifndef MORPHCL_COMMON_CLH
#include "common.clh"
#endif

// Rows a work-item takes together, each pass frame over all of them before the next, while the tile's rows of B, X
// and solved stay in cache.
#define DIFFERENTIAL_TILE 64

// One pass frame k (frame f, sources g[0..1] with weights w[0..1], -1 for none) of the rows [t0, t1), dim a
// constant where it is inlined.
__attribute__((always_inline)) inline void differential_pass_frame(
    const int dim, const int t0, const int t1, const int k, const int f, const int n_frames, const int n_anchors,
    const int pitch, const int solved_pitch, const int zero_start, const int g0, const int g1, const real w0,
    const real w1, __global const real* restrict coef, __global const real* restrict state,
    __global const int* restrict fa_ptr, __global const int* restrict fa_anchor, __global const real* restrict fa_value,
    __global const real* restrict anchor, __global const real* restrict anchor_state,
    __global const real* restrict solved, __global real* restrict B, __global real* restrict X) {
  for (int r = t0; r < t1; ++r) {
    __global const real* c0 = coef + (size_t)r * 4 * dim;
    __global const real* t_row = state + (size_t)r * n_frames;
    const real t = t_row[f];
    real value[3], start[3];
    for (int c = 0; c < dim; ++c) {
      value[c] = c0[c] + c0[dim + c] * t;
      start[c] = zero_start ? (real)0 : c0[2 * dim + c] + c0[3 * dim + c] * t;
    }
    for (int e = fa_ptr[r]; e < fa_ptr[r + 1]; ++e) {
      const int a = fa_anchor[e];
      __global const real* p = anchor + (size_t)a * 2 * dim;
      const real w = fa_value[e], ta = anchor_state[(size_t)f * n_anchors + a];
      for (int c = 0; c < dim; ++c) value[c] -= w * (p[c] + p[dim + c] * ta);
    }
    if (g0 >= 0) {
      const real tg = t_row[g0];
      for (int c = 0; c < dim; ++c)
        start[c] += w0 * (solved[(size_t)r * solved_pitch + g0 * dim + c] - (c0[2 * dim + c] + c0[3 * dim + c] * tg));
    }
    if (g1 >= 0) {
      const real tg = t_row[g1];
      for (int c = 0; c < dim; ++c)
        start[c] += w1 * (solved[(size_t)r * solved_pitch + g1 * dim + c] - (c0[2 * dim + c] + c0[3 * dim + c] * tg));
    }
    __global real* b = B + (size_t)r * pitch + k * dim;
    __global real* x = X + (size_t)r * pitch + k * dim;
    for (int c = 0; c < dim; ++c) {
      b[c] = value[c];
      x[c] = start[c];
    }
  }
}

// Work-item g owns the rows [g * rows_per_item, ...) (dim 2 or 3), by tiles of DIFFERENTIAL_TILE rows: B = d
// (delta0 + (delta1 - delta0) t) - K_fa a(t), and X = 0 (zero_start) or the linear blend plus the weighted
// departures of up to two solved frames (sources[2 k + s], -1 for none; weights[2 k + s]) from their linear blends
// (launched a work-item per work-group, as pcg.cl's rows kernels).
__kernel void differential_pass(const int n_rows, const int rows_per_item, const int n_pass, const int dim,
                                const int n_frames, const int n_anchors, const int pitch, const int solved_pitch,
                                const int zero_start, __global const int* restrict frames,
                                __global const int* restrict sources, __global const real* restrict weights,
                                __global const real* restrict coef,
                                __global const real* restrict state, __global const int* restrict fa_ptr,
                                __global const int* restrict fa_anchor, __global const real* restrict fa_value,
                                __global const real* restrict anchor, __global const real* restrict anchor_state,
                                __global const real* restrict solved, __global real* restrict B,
                                __global real* restrict X) {
  const int r0 = (int)get_global_id(0) * rows_per_item, r1 = min(n_rows, r0 + rows_per_item);
  for (int t0 = r0; t0 < r1; t0 += DIFFERENTIAL_TILE) {
    const int t1 = min(r1, t0 + DIFFERENTIAL_TILE);
    for (int k = 0; k < n_pass; ++k) {
      const int g0 = zero_start ? -1 : sources[2 * k], g1 = zero_start ? -1 : sources[2 * k + 1];
      const real w0 = g0 >= 0 ? weights[2 * k] : (real)0, w1 = g1 >= 0 ? weights[2 * k + 1] : (real)0;
      if (dim == 3)
        differential_pass_frame(3, t0, t1, k, frames[k], n_frames, n_anchors, pitch, solved_pitch, zero_start, g0, g1,
                                w0, w1, coef, state, fa_ptr, fa_anchor, fa_value, anchor, anchor_state, solved, B, X);
      else
        differential_pass_frame(2, t0, t1, k, frames[k], n_frames, n_anchors, pitch, solved_pitch, zero_start, g0, g1,
                                w0, w1, coef, state, fa_ptr, fa_anchor, fa_value, anchor, anchor_state, solved, B, X);
    }
  }
}

// The pass's frames into solved from the pass's solutions X, a row at a time (all of a row's writes together: by
// tiles, as differential_pass, each row's lines of solved were fetched for every pass frame).
__kernel void differential_keep(const int n_rows, const int rows_per_item, const int n_pass, const int dim,
                                const int pitch, const int solved_pitch, __global const int* restrict frames,
                                __global const real* restrict X, __global real* restrict solved) {
  const int r0 = (int)get_global_id(0) * rows_per_item, r1 = min(n_rows, r0 + rows_per_item);
  for (int r = r0; r < r1; ++r)
    for (int k = 0; k < n_pass; ++k)
      for (int c = 0; c < dim; ++c)
        solved[(size_t)r * solved_pitch + frames[k] * dim + c] = X[(size_t)r * pitch + k * dim + c];
}
