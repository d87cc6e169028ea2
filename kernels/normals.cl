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
