// Area-weighted vertex normals of every frame of a block: n_i = normalize(sum over the faces t around vertex i of
// (p1 - p0) x (p2 - p0)), whose length is twice the face's area. Each work-item gathers its own vertex's faces from a
// vertex -> face CSR list, so no two work-items write the same value and no atomics are needed.
#ifndef MORPHCL_COMMON_CLH
#include "common.clh"
#endif

// Work-item g = frame * n_vertices + vertex.
//   positions     n_frames by n_vertices by 3
//   faces         n_faces by 3 vertex indices
//   face_start    n_vertices + 1 offsets into vertex_faces
//   vertex_faces  the faces of vertex i at [face_start[i], face_start[i + 1]), in increasing order
//   normals       n_frames by n_vertices by 3; zero where the faces' sum is zero (no faces, or they cancel)
__kernel void vertex_normals(__global const real* restrict positions, __global const int* restrict faces,
                             __global const int* restrict face_start, __global const int* restrict vertex_faces,
                             __global real* restrict normals, const uint n_vertices, const uint n_frames) {
  const size_t g = get_global_id(0);
  if (g >= (size_t)n_vertices * n_frames) return;
  const size_t frame = g / n_vertices;
  const uint vertex = (uint)(g - frame * n_vertices);
  __global const real* p = positions + frame * n_vertices * 3;
  // Scalars, not real3: a 3-vector of doubles is wider than an SSE register, and passing one to a builtin
  // (vload3, cross) changes the x86 calling convention on targets without AVX (clang's -Wpsabi).
  real sx = 0, sy = 0, sz = 0;
  const int end = face_start[vertex + 1];
  for (int k = face_start[vertex]; k < end; ++k) {
    const int t = vertex_faces[k];
    __global const real* a = p + 3 * (size_t)faces[3 * t];
    __global const real* b = p + 3 * (size_t)faces[3 * t + 1];
    __global const real* c = p + 3 * (size_t)faces[3 * t + 2];
    const real ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
    const real vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
    sx += uy * vz - uz * vy;
    sy += uz * vx - ux * vz;
    sz += ux * vy - uy * vx;
  }
  const real norm = sqrt(sx * sx + sy * sy + sz * sz);
  const bool some = norm > (real)0;
  __global real* out = normals + 3 * g;
  out[0] = some ? sx / norm : (real)0;
  out[1] = some ? sy / norm : (real)0;
  out[2] = some ? sz / norm : (real)0;
}

// On CPU devices a work-item takes a vertex and a vector of REALV_WIDTH frames (lanes): the loads of a face's
// corners are shared by its lanes, and the arithmetic runs in vector registers (the scalar kernel above runs one
// value at a time on PoCL, whose work-group vectoriser leaves loops in a work-item alone). The lanes read the
// positions transposed by frames_to_lanes:
//   lanes  chunks by n_vertices by 3 by REALV_WIDTH: value (c, v, k, l) is coordinate k of vertex v in frame
//          c * REALV_WIDTH + l, zero past the block's last frame.

// Work-item g = chunk * tiles + tile transposes a tile of REALV_WIDTH frames by REALV_WIDTH values: values
// j = tile * REALV_WIDTH + i (j = 3 vertex + k, tiles = ceil(3 n_vertices / REALV_WIDTH)). Whole rows come in and
// whole lane vectors go out; the turn happens in private memory (gathering each lane vector from the frames
// instead is several times slower on PoCL).
//   positions  whole chunks of frames: n_frames rounded up to a multiple of REALV_WIDTH, by n_vertices by 3
__kernel void frames_to_lanes(__global const real* restrict positions, __global real* restrict lanes,
                              const uint n_vertices, const uint n_frames) {
  const size_t g = get_global_id(0);
  const size_t frame_values = (size_t)n_vertices * 3;
  const size_t n_chunks = ((size_t)n_frames + REALV_WIDTH - 1) / REALV_WIDTH;
  const size_t tiles = (frame_values + REALV_WIDTH - 1) / REALV_WIDTH;
  if (g >= tiles * n_chunks) return;
  const size_t chunk = g / tiles, j0 = (g - chunk * tiles) * REALV_WIDTH;
  const uint count = (uint)min((size_t)REALV_WIDTH, frame_values - j0);
  __global const real* from = positions + chunk * REALV_WIDTH * frame_values + j0;
  __global real* to = lanes + (chunk * frame_values + j0) * REALV_WIDTH;
  real tile[REALV_WIDTH][REALV_WIDTH];
  if (count == REALV_WIDTH) {
    for (uint l = 0; l < REALV_WIDTH; ++l) vstore_realv(vload_realv(0, from + l * frame_values), 0, tile[l]);
  } else {
    for (uint l = 0; l < REALV_WIDTH; ++l)
      for (uint i = 0; i < REALV_WIDTH; ++i) tile[l][i] = i < count ? from[l * frame_values + i] : (real)0;
  }
  for (uint i = 0; i < count; ++i) {
    real lane[REALV_WIDTH];
    for (uint l = 0; l < REALV_WIDTH; ++l) lane[l] = tile[l][i];
    vstore_realv(vload_realv(0, lane), i, to);
  }
}

// Work-item g = chunk * n_vertices + vertex: the normals of the vertex in the chunk's frames, each lane's sums in
// the scalar kernel's order, written to the frames' layout (n_frames by n_vertices by 3).
__kernel void vertex_normals_lanes(__global const real* restrict lanes, __global const int* restrict faces,
                                   __global const int* restrict face_start, __global const int* restrict vertex_faces,
                                   __global real* restrict normals, const uint n_vertices, const uint n_frames) {
  const size_t g = get_global_id(0);
  const size_t n_chunks = ((size_t)n_frames + REALV_WIDTH - 1) / REALV_WIDTH;
  if (g >= (size_t)n_vertices * n_chunks) return;
  const size_t chunk = g / n_vertices;
  const uint vertex = (uint)(g - chunk * n_vertices);
  // Vector 3 v + k of the chunk is coordinate k of vertex v.
  __global const real* p = lanes + chunk * n_vertices * 3 * REALV_WIDTH;
  realv sx = 0, sy = 0, sz = 0;
  const int end = face_start[vertex + 1];
  for (int k = face_start[vertex]; k < end; ++k) {
    const int t = vertex_faces[k];
    const size_t a = 3 * (size_t)faces[3 * t], b = 3 * (size_t)faces[3 * t + 1], c = 3 * (size_t)faces[3 * t + 2];
    const realv ax = vload_realv(a, p), ay = vload_realv(a + 1, p), az = vload_realv(a + 2, p);
    const realv ux = vload_realv(b, p) - ax, uy = vload_realv(b + 1, p) - ay, uz = vload_realv(b + 2, p) - az;
    const realv vx = vload_realv(c, p) - ax, vy = vload_realv(c + 1, p) - ay, vz = vload_realv(c + 2, p) - az;
    sx += uy * vz - uz * vy;
    sy += uz * vx - ux * vz;
    sz += ux * vy - uy * vx;
  }
  const realv norm = sqrt(sx * sx + sy * sy + sz * sz);
  const realv_mask some = norm > (real)0;
  real nx[REALV_WIDTH], ny[REALV_WIDTH], nz[REALV_WIDTH];
  vstore_realv(select((realv)0, sx / norm, some), 0, nx);
  vstore_realv(select((realv)0, sy / norm, some), 0, ny);
  vstore_realv(select((realv)0, sz / norm, some), 0, nz);
  const size_t frame_values = (size_t)n_vertices * 3;
  const uint f0 = (uint)(chunk * REALV_WIDTH);
  const uint count = min((uint)REALV_WIDTH, n_frames - f0);
  __global real* out = normals + (size_t)f0 * frame_values + 3 * (size_t)vertex;
  for (uint l = 0; l < count; ++l) {
    out[l * frame_values] = nx[l];
    out[l * frame_values + 1] = ny[l];
    out[l * frame_values + 2] = nz[l];
  }
}
