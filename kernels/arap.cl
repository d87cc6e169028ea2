// As-rigid-as-possible interpolation: every frame's right-hand side of K x = b and its warm start.
#ifndef MORPHCL_COMMON_CLH
#include "common.clh"
#endif

// Row r (free vertex r), frame f, coordinate c of the block, #rows by #frames * dim row-major, so one solver
// product reads K once for every frame:
//   rhs[r][f * dim + c] = sum over the corners k of r of (A_T(t_f) g_k)_c,
//   A_T(t) g = R(t angle_T) ((1 - t) g + t S_T g),
// a gather over the vertex's corners (no atomics: each work-item owns its values), with A_T(t) made in place from
// the face's parameters and the cosine and sine of its turn t angle_T, which arap_turns computes once per face and
// frame beforehand (a face has three corners, a tetrahedron four, and the trigonometry was most of the gather's
// work). The warm start is the linear blend of the vertex relative to its component's pin:
// guess[r][f * dim + c] = (1 - t) start0[r][c] + t start1[r][c].
//   corner_ptr   #rows + 1: row r's corners are [corner_ptr[r], corner_ptr[r + 1])
//   corner_face  #corners face index
//   corner_g     #corners by dim: area_T times the gradient of the corner's hat function
//   faces        #faces by 4 (2-D: angle, S00, S01, S11) or by 10 (3-D: angle, axis xyz, S00 S01 S02 S11 S12 S22)
//   turns        #faces by #frames by 2: (cos, sin) of t_f angle_T, from arap_turns
//   ts           #frames
//   start0/1     #rows by dim
//   rhs, guess   #rows by #frames * dim
// Global size: #rows * #frames rounded up to the work-group size (one dimension, item q is frame q % #frames of
// row q / #frames; items past the end do nothing); frames vary fastest, so neighbouring work-items write
// neighbouring values.

// turns[face][f] = (cos, sin) of t_f angle_face; `stride` is a face's row length in `faces` (4 or 10). Global size
// #faces * #frames rounded up, as the right-hand sides' (item q is frame q % #frames of face q / #frames).
__kernel void arap_turns(__global const real* restrict faces, const int stride, __global const real* restrict ts,
                         __global real* restrict turns, const int n_faces, const int n_frames) {
  const size_t q = get_global_id(0);
  if (q >= (size_t)n_faces * (size_t)n_frames) return;
  const size_t face = q / (size_t)n_frames, f = q - face * (size_t)n_frames;
  vstore2(cos_sin(ts[f] * faces[face * (size_t)stride]), q, turns);
}

__kernel void arap_rhs_2d(__global const int* restrict corner_ptr, __global const int* restrict corner_face,
                          __global const real* restrict corner_g, __global const real* restrict faces,
                          __global const real* restrict turns, __global const real* restrict ts,
                          __global const real* restrict start0, __global const real* restrict start1,
                          __global real* restrict rhs, __global real* restrict guess, const int n_rows,
                          const int n_frames) {
  const size_t q = get_global_id(0);
  if (q >= (size_t)n_rows * (size_t)n_frames) return;
  const size_t r = q / (size_t)n_frames, f = q - r * (size_t)n_frames;
  const real t = ts[f], u = (real)1 - t;
  real bx = 0, by = 0;
  const int end = corner_ptr[r + 1];
  for (int k = corner_ptr[r]; k < end; ++k) {
    const size_t face = (size_t)corner_face[k];
    __global const real* p = faces + face * 4;
    const real gx = corner_g[2 * k], gy = corner_g[2 * k + 1];
    const real hx = u * gx + t * (p[1] * gx + p[2] * gy);
    const real hy = u * gy + t * (p[2] * gx + p[3] * gy);
    const real2 cs = vload2(face * (size_t)n_frames + f, turns);
    const real c = cs.x, s = cs.y;
    bx += c * hx - s * hy;
    by += s * hx + c * hy;
  }
  const size_t o = ((size_t)r * (size_t)n_frames + f) * 2;
  rhs[o] = bx;
  rhs[o + 1] = by;
  guess[o] = u * start0[2 * r] + t * start1[2 * r];
  guess[o + 1] = u * start0[2 * r + 1] + t * start1[2 * r + 1];
}

__kernel void arap_rhs_3d(__global const int* restrict corner_ptr, __global const int* restrict corner_face,
                          __global const real* restrict corner_g, __global const real* restrict faces,
                          __global const real* restrict turns, __global const real* restrict ts,
                          __global const real* restrict start0, __global const real* restrict start1,
                          __global real* restrict rhs, __global real* restrict guess, const int n_rows,
                          const int n_frames) {
  const size_t q = get_global_id(0);
  if (q >= (size_t)n_rows * (size_t)n_frames) return;
  const size_t r = q / (size_t)n_frames, f = q - r * (size_t)n_frames;
  const real t = ts[f], u = (real)1 - t;
  // Scalars, not real3: a 3-vector of doubles is wider than an SSE register, and passing one to a builtin
  // (vload3, cross, dot) changes the x86 calling convention on targets without AVX (clang's -Wpsabi).
  real bx = 0, by = 0, bz = 0;
  const int end = corner_ptr[r + 1];
  for (int k = corner_ptr[r]; k < end; ++k) {
    const size_t face = (size_t)corner_face[k];
    __global const real* p = faces + face * 10;
    const real gx = corner_g[3 * k], gy = corner_g[3 * k + 1], gz = corner_g[3 * k + 2];
    const real ax = p[1], ay = p[2], az = p[3];
    // S is symmetric: rows (S00 S01 S02), (S01 S11 S12), (S02 S12 S22); h = (1 - t) g + t S g.
    const real hx = u * gx + t * (p[4] * gx + p[5] * gy + p[6] * gz);
    const real hy = u * gy + t * (p[5] * gx + p[7] * gy + p[8] * gz);
    const real hz = u * gz + t * (p[6] * gx + p[8] * gy + p[9] * gz);
    // Rodrigues: h cos + (axis x h) sin + axis (axis . h)(1 - cos).
    const real2 cs = vload2(face * (size_t)n_frames + f, turns);
    const real c = cs.x, s = cs.y;
    const real along = (ax * hx + ay * hy + az * hz) * ((real)1 - c);
    bx += hx * c + (ay * hz - az * hy) * s + ax * along;
    by += hy * c + (az * hx - ax * hz) * s + ay * along;
    bz += hz * c + (ax * hy - ay * hx) * s + az * along;
  }
  const size_t o = ((size_t)r * (size_t)n_frames + f) * 3;
  rhs[o] = bx;
  rhs[o + 1] = by;
  rhs[o + 2] = bz;
  for (int d = 0; d < 3; ++d) guess[o + d] = u * start0[3 * r + d] + t * start1[3 * r + d];
}
