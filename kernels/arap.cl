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
// A work-item takes one row (or face) and REALV_WIDTH consecutive frames, a lane each (a chunk; the last chunk's
// lanes past #frames compute values nobody reads): a CPU device then runs the trigonometry and the gather in its
// vector registers, where a work-item per frame ran them one value at a time.
//   corner_ptr   #rows + 1: row r's corners are [corner_ptr[r], corner_ptr[r + 1])
//   corner_face  #corners face index
//   corner_g     #corners by dim: area_T times the gradient of the corner's hat function
//   faces        #faces by 4 (2-D: angle, S00, S01, S11) or by 10 (3-D: angle, axis xyz, S00 S01 S02 S11 S12 S22)
//   turns        #faces by 2 * wp, wp = #frames rounded up to REALV_WIDTH: cos t_f angle_T for f < wp, then
//                sin t_f angle_T (from arap_turns)
//   ts           wp (the values past #frames are read, not used)
//   start0/1     #rows by dim
//   rhs, guess   #rows by #frames * dim
// Global size: #rows * chunks rounded up to the work-group size, chunks = wp / REALV_WIDTH (one dimension, item q
// is chunk q % chunks of row q / chunks; items past the end do nothing).

// The chunks #frames take (wp = chunks * REALV_WIDTH).
#define ARAP_CHUNKS(n_frames) (((n_frames) + REALV_WIDTH - 1) / REALV_WIDTH)

// Chunk k of face `face`'s turns. Global size #faces * chunks rounded up, as the right-hand sides'.
__kernel void arap_turns(__global const real* restrict faces, const int stride, __global const real* restrict ts,
                         __global real* restrict turns, const int n_faces, const int n_frames) {
  const size_t q = get_global_id(0), chunks = (size_t)ARAP_CHUNKS(n_frames);
  if (q >= (size_t)n_faces * chunks) return;
  const size_t face = q / chunks, k = q - face * chunks, wp = chunks * REALV_WIDTH;
  realv c;
  const realv s = sin_cos_realv(vload_realv(k, ts) * faces[face * (size_t)stride], &c);
  __global real* row = turns + face * 2 * wp;
  vstore_realv(c, k, row);
  vstore_realv(s, k, row + wp);
}

// The chunk's values of frames f0 + j, j < count, out of lane vectors (rhs and guess rows of `dim` values).
#define ARAP_STORE_CHUNK(dim, b, rhs, guess, start0, start1, ts, r, f0, count, n_frames)                            \
  {                                                                                                                 \
    real lanes[dim][REALV_WIDTH];                                                                                   \
    for (int d = 0; d < dim; ++d) vstore_realv(b[d], 0, lanes[d]);                                                  \
    for (int j = 0; j < (count); ++j) {                                                                             \
      const real t = ts[(f0) + j], u = (real)1 - t;                                                                 \
      const size_t o = ((size_t)(r) * (size_t)(n_frames) + (size_t)((f0) + j)) * dim;                              \
      for (int d = 0; d < dim; ++d) {                                                                               \
        rhs[o + d] = lanes[d][j];                                                                                   \
        guess[o + d] = u * start0[dim * (r) + d] + t * start1[dim * (r) + d];                                       \
      }                                                                                                             \
    }                                                                                                               \
  }

__kernel void arap_rhs_2d(__global const int* restrict corner_ptr, __global const int* restrict corner_face,
                          __global const real* restrict corner_g, __global const real* restrict faces,
                          __global const real* restrict turns, __global const real* restrict ts,
                          __global const real* restrict start0, __global const real* restrict start1,
                          __global real* restrict rhs, __global real* restrict guess, const int n_rows,
                          const int n_frames) {
  const size_t q = get_global_id(0), chunks = (size_t)ARAP_CHUNKS(n_frames);
  if (q >= (size_t)n_rows * chunks) return;
  const size_t r = q / chunks, k = q - r * chunks, wp = chunks * REALV_WIDTH;
  const realv t = vload_realv(k, ts), u = (real)1 - t;
  realv b[2] = {(realv)0, (realv)0};
  const int end = corner_ptr[r + 1];
  for (int i = corner_ptr[r]; i < end; ++i) {
    const size_t face = (size_t)corner_face[i];
    __global const real* p = faces + face * 4;
    const real gx = corner_g[2 * i], gy = corner_g[2 * i + 1];
    const realv hx = u * gx + t * (p[1] * gx + p[2] * gy);
    const realv hy = u * gy + t * (p[2] * gx + p[3] * gy);
    __global const real* turn = turns + face * 2 * wp;
    const realv c = vload_realv(k, turn), s = vload_realv(k, turn + wp);
    b[0] += c * hx - s * hy;
    b[1] += s * hx + c * hy;
  }
  const int f0 = (int)k * REALV_WIDTH;
  ARAP_STORE_CHUNK(2, b, rhs, guess, start0, start1, ts, r, f0, min(REALV_WIDTH, n_frames - f0), n_frames)
}

__kernel void arap_rhs_3d(__global const int* restrict corner_ptr, __global const int* restrict corner_face,
                          __global const real* restrict corner_g, __global const real* restrict faces,
                          __global const real* restrict turns, __global const real* restrict ts,
                          __global const real* restrict start0, __global const real* restrict start1,
                          __global real* restrict rhs, __global real* restrict guess, const int n_rows,
                          const int n_frames) {
  const size_t q = get_global_id(0), chunks = (size_t)ARAP_CHUNKS(n_frames);
  if (q >= (size_t)n_rows * chunks) return;
  const size_t r = q / chunks, k = q - r * chunks, wp = chunks * REALV_WIDTH;
  const realv t = vload_realv(k, ts), u = (real)1 - t;
  realv b[3] = {(realv)0, (realv)0, (realv)0};
  const int end = corner_ptr[r + 1];
  for (int i = corner_ptr[r]; i < end; ++i) {
    const size_t face = (size_t)corner_face[i];
    __global const real* p = faces + face * 10;
    const real gx = corner_g[3 * i], gy = corner_g[3 * i + 1], gz = corner_g[3 * i + 2];
    const real ax = p[1], ay = p[2], az = p[3];
    // S is symmetric: rows (S00 S01 S02), (S01 S11 S12), (S02 S12 S22); h = (1 - t) g + t S g.
    const realv hx = u * gx + t * (p[4] * gx + p[5] * gy + p[6] * gz);
    const realv hy = u * gy + t * (p[5] * gx + p[7] * gy + p[8] * gz);
    const realv hz = u * gz + t * (p[6] * gx + p[8] * gy + p[9] * gz);
    // Rodrigues: h cos + (axis x h) sin + axis (axis . h)(1 - cos).
    __global const real* turn = turns + face * 2 * wp;
    const realv c = vload_realv(k, turn), s = vload_realv(k, turn + wp);
    const realv along = (ax * hx + ay * hy + az * hz) * ((real)1 - c);
    b[0] += hx * c + (ay * hz - az * hy) * s + ax * along;
    b[1] += hy * c + (az * hx - ax * hz) * s + ay * along;
    b[2] += hz * c + (ax * hy - ay * hx) * s + az * along;
  }
  const int f0 = (int)k * REALV_WIDTH;
  ARAP_STORE_CHUNK(3, b, rhs, guess, start0, start1, ts, r, f0, min(REALV_WIDTH, n_frames - f0), n_frames)
}
