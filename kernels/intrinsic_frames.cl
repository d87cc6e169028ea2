// Intrinsic interpolation of closed polygons (section 4.2): edge lengths and headings interpolated, the polygon
// closed by the smallest weighted length changes (eq. 4.10-4.15), vertices by a prefix sum of the edges.
#ifndef MORPHCL_COMMON_CLH
#include "common.clh"
#endif

// Sums `value` over the work-group (a power of two in size) through `scratch`; every work-item gets the total.
inline real4 reduce_real4(real4 value, __local real4* scratch) {
  const int l = (int)get_local_id(0), size = (int)get_local_size(0);
  scratch[l] = value;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (int stride = size / 2; stride > 0; stride /= 2) {
    if (l < stride) scratch[l] += scratch[l + stride];
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  const real4 total = scratch[0];
  barrier(CLK_LOCAL_MEM_FENCE);
  return total;
}

// The exclusive prefix sum of `value` over the work-group's items in order (Hillis-Steele through `scratch`).
inline real2 exclusive_scan_real2(real2 value, __local real2* scratch) {
  const int l = (int)get_local_id(0), size = (int)get_local_size(0);
  scratch[l] = value;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (int offset = 1; offset < size; offset *= 2) {
    const real2 add = l >= offset ? scratch[l - offset] : (real2)(0);
    barrier(CLK_LOCAL_MEM_FENCE);
    scratch[l] += add;
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  const real2 inclusive = scratch[l];
  barrier(CLK_LOCAL_MEM_FENCE);
  return inclusive - value;
}

// One work-group per frame; work-item l owns the contiguous edges [l * chunk, (l + 1) * chunk) of the polygon, so
// any number of edges fits one work-group. Edge i runs from vertex i to vertex i + 1.
//   LP, LQ          n_edges edge lengths of the ends
//   alphaP, alphaQ  n_edges unwrapped edge headings of the ends
//   weights         n_edges closure weights w_i
//   ts              n_frames transition parameters of the block
//   anchors         n_frames by 2: where each frame's anchor goes, (1 - t) anchorP + t anchorQ
//   out             n_frames by n_edges by 2 vertex positions (first used for each edge's (cos, sin), then its vector)
// anchor_vertex < 0 anchors the vertex centroid, else that vertex. scratch: local size real4, a power of two.
__kernel void intrinsic_frames(__global const real* restrict LP, __global const real* restrict LQ,
                               __global const real* restrict alphaP, __global const real* restrict alphaQ,
                               __global const real* restrict weights, __global const real* restrict ts,
                               __global const real* restrict anchors, __global real* restrict out, const int n_edges,
                               const int anchor_vertex, __local real4* scratch) {
  const int frame = (int)get_group_id(0);
  const int l = (int)get_local_id(0), size = (int)get_local_size(0);
  const int chunk = (n_edges + size - 1) / size;
  const int begin = min(l * chunk, n_edges), end = min(begin + chunk, n_edges);
  const real t = ts[frame];

  // The closure system: sums of w c^2, w s c, w s^2 and of L c, L s over the interpolated edges. Each heading's
  // (cos, sin) is computed once and parked in the frame's own output slot of that edge, which later passes
  // overwrite with the edge vector and then the vertex.
  __global real* frame_out = out + (size_t)frame * (size_t)n_edges * 2;
  real4 a = (real4)(0);
  real2 b = (real2)(0);
  for (int i = begin; i < end; ++i) {
    const real L = ((real)1 - t) * LP[i] + t * LQ[i];
    const real alpha = ((real)1 - t) * alphaP[i] + t * alphaQ[i];
    real c;
    const real s = sincos(alpha, &c);
    vstore2((real2)(c, s), i, frame_out);
    const real w = weights[i];
    a += (real4)(w * c * c, w * s * c, w * s * s, L * c);
    b.x += L * s;
  }
  const real4 sums = reduce_real4(a, scratch);
  const real Lsin = reduce_real4((real4)(b.x, 0, 0, 0), scratch).x;
  // (lambda1, lambda2) from [a b; b d] lambda = 2 (sum L c, sum L s); a singular system takes the
  // least-squares solution along its one nonzero direction (all headings parallel).
  const real m00 = sums.x, m01 = sums.y, m11 = sums.z;
  const real det = m00 * m11 - m01 * m01, trace = m00 + m11;
  real2 lambda;
  if (fabs(det) > (real)1e-14 * trace * trace) {
    lambda = (real)2 * (real2)(m11 * sums.w - m01 * Lsin, m00 * Lsin - m01 * sums.w) / det;
  } else {
    // The matrix is trace * u u^T with u its unit column of larger norm; the pseudo-inverse solution is
    // 2 (u . r) u / trace.
    const real2 column = m00 >= m11 ? (real2)(m00, m01) : (real2)(m01, m11);
    const real norm = length(column);
    const real2 u = norm > (real)0 ? column / norm : (real2)(1, 0);
    lambda = trace > (real)0 ? (real)2 * dot(u, (real2)(sums.w, Lsin)) * u / trace : (real2)(0);
  }

  // Edge vectors with the length changes S_i = -1/2 w_i (lambda1 c + lambda2 s); this item's sum of them, and its
  // part of where the anchor is relative to vertex 0 (the centroid: sum_k (n - 1 - k) e_k / n; a vertex K:
  // sum_{k < K} e_k).
  real2 own = (real2)(0), anchor = (real2)(0);
  for (int i = begin; i < end; ++i) {
    const real L = ((real)1 - t) * LP[i] + t * LQ[i];
    const real2 cs = vload2(i, frame_out);
    const real S = (real)-0.5 * weights[i] * (lambda.x * cs.x + lambda.y * cs.y);
    const real2 e = (L + S) * cs;
    vstore2(e, i, frame_out);
    own += e;
    if (anchor_vertex < 0) anchor += (real)(n_edges - 1 - i) / (real)n_edges * e;
    else if (i < anchor_vertex) anchor += e;
  }
  const real2 offset = exclusive_scan_real2(own, (__local real2*)scratch);
  const real4 anchor_sum = reduce_real4((real4)(anchor.x, anchor.y, 0, 0), scratch);
  const real2 shift = vload2(frame, anchors) - anchor_sum.xy;

  // Vertex i is the sum of the edges before it, moved so the anchor lands where it should.
  real2 v = offset + shift;
  for (int i = begin; i < end; ++i) {
    const real2 e = vload2(i, frame_out);
    vstore2(v, i, frame_out);
    v += e;
  }
}
