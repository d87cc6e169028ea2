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
// values per row.

#ifndef MORPHCL_COMMON_CLH
#include "common.clh"
#endif

// Work-item g owns the rows [g * rows_per_item, ...) (dim 2 or 3) and their pass frames k one after another: B = d
// (delta0 + (delta1 - delta0) t) - K_fa a(t), and X = 0 (zero_start) or the linear blend plus the weighted
// departures of up to two solved frames (sources[2 k + s], -1 for none; weights[2 k + s]) from their linear blends.
// It writes its rows of B and X front to back (launched a work-item per work-group, as pcg.cl's rows kernels).
__kernel void differential_pass(const int n_rows, const int rows_per_item, const int n_pass, const int dim,
                                const int n_frames, const int n_anchors, const int pitch, const int solved_pitch,
                                const int zero_start, __global const int* restrict frames,
                                __global const int* restrict sources, __global const real* restrict weights,
                                __global const real* restrict coef, __global const real* restrict state,
                                __global const int* restrict fa_ptr, __global const int* restrict fa_anchor,
                                __global const real* restrict fa_value, __global const real* restrict anchor,
                                __global const real* restrict anchor_state, __global const real* restrict solved,
                                __global real* restrict B, __global real* restrict X) {
  const int r0 = (int)get_global_id(0) * rows_per_item, r1 = min(n_rows, r0 + rows_per_item);
  for (int r = r0; r < r1; ++r) {
    real c0[12];
    for (int j = 0; j < 4 * dim; ++j) c0[j] = coef[(size_t)r * 4 * dim + j];
    __global const real* t_row = state + (size_t)r * n_frames;
    __global const real* solved_row = solved + (size_t)r * solved_pitch;
    const int e0 = fa_ptr[r], e1 = fa_ptr[r + 1];
    for (int k = 0; k < n_pass; ++k) {
      const int f = frames[k];
      const real t = t_row[f];
      __global real* b = B + (size_t)r * pitch + k * dim;
      __global real* x = X + (size_t)r * pitch + k * dim;
      real value[3], start[3];
      for (int c = 0; c < dim; ++c) value[c] = c0[c] + c0[dim + c] * t;
      for (int e = e0; e < e1; ++e) {
        const int a = fa_anchor[e];
        __global const real* p = anchor + (size_t)a * 2 * dim;
        const real w = fa_value[e], ta = anchor_state[(size_t)f * n_anchors + a];
        for (int c = 0; c < dim; ++c) value[c] -= w * (p[c] + p[dim + c] * ta);
      }
      for (int c = 0; c < dim; ++c) start[c] = zero_start ? (real)0 : c0[2 * dim + c] + c0[3 * dim + c] * t;
      for (int s = 0; s < 2 && !zero_start; ++s) {
        const int g = sources[2 * k + s];
        if (g < 0) continue;
        const real w = weights[2 * k + s], tg = t_row[g];
        for (int c = 0; c < dim; ++c)
          start[c] += w * (solved_row[g * dim + c] - (c0[2 * dim + c] + c0[3 * dim + c] * tg));
      }
      for (int c = 0; c < dim; ++c) {
        b[c] = value[c];
        x[c] = start[c];
      }
    }
  }
}

// solved's columns of the pass's frames from the pass's solutions X, by slabs of rows as above.
__kernel void differential_keep(const int n_rows, const int rows_per_item, const int n_pass, const int dim,
                                const int pitch, const int solved_pitch, __global const int* restrict frames,
                                __global const real* restrict X, __global real* restrict solved) {
  const int r0 = (int)get_global_id(0) * rows_per_item, r1 = min(n_rows, r0 + rows_per_item);
  for (int r = r0; r < r1; ++r)
    for (int k = 0; k < n_pass; ++k)
      for (int c = 0; c < dim; ++c)
        solved[(size_t)r * solved_pitch + frames[k] * dim + c] = X[(size_t)r * pitch + k * dim + c];
}
