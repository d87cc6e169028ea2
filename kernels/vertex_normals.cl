// Area-weighted vertex normals of every frame of a block: n_i = normalize(sum over the faces t around vertex i of
// (p1 - p0) x (p2 - p0)), whose length is twice the face's area. Each work-item gathers its own vertex's faces from a
// vertex -> face CSR list, so no two work-items write the same value and no atomics are needed.
#ifndef MORPHCL_COMMON_CLH
#include "common.clh"
#endif

#ifdef MORPHCL_DOUBLE
typedef double3 real3;
#else
typedef float3 real3;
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
  real3 sum = (real3)(0);
  const int end = face_start[vertex + 1];
  for (int k = face_start[vertex]; k < end; ++k) {
    const int t = vertex_faces[k];
    const real3 a = vload3(faces[3 * t], p);
    const real3 b = vload3(faces[3 * t + 1], p);
    const real3 c = vload3(faces[3 * t + 2], p);
    sum += cross(b - a, c - a);
  }
  const real norm = sqrt(dot(sum, sum));
  vstore3(norm > (real)0 ? sum / norm : (real3)(0), g, normals);
}
