// Intrinsic interpolation of closed polygons (section 4.2): edge lengths and headings interpolated, the polygon
// closed by the smallest weighted length changes (eq. 4.10-4.15), vertices by a prefix sum of the edges.
//
// Every sum along the polygon (the closure sums, each work-item's run of edges, the anchor, the vertex walk) is
// compensated: `sum` carries the rounded running total and `comp` the rounding errors of its additions, each
// found exactly by Knuth's two-sum, so sum + comp is the exact sum up to a few roundings of the result whatever
// the number of terms. A plain running sum drifts by up to n ulps of the polygon's size along n edges.
#ifndef MORPHCL_COMMON_CLH
#include "common.clh"
#endif

// (*sum, *comp) += *x. Branch-free (Knuth's two-sum needs no ordering of |sum| and |x|), so it vectorises; the
// additions are separate statements, so no contraction into a fused multiply-add can change them. Vectors pass by
// pointer: a double4 by value changes the calling convention on x86 without AVX (-Wpsabi).
#define MORPHCL_COMPENSATED_ADD(T)                                      \
  inline void add_compensated_##T(T* sum, T* comp, const T* x) {        \
    const T s = *sum + *x;                                              \
    const T x_part = s - *sum;                                          \
    const T sum_part = s - x_part;                                      \
    const T error = (*sum - sum_part) + (*x - x_part);                  \
    *comp += error;                                                     \
    *sum = s;                                                           \
  }
MORPHCL_COMPENSATED_ADD(real)
MORPHCL_COMPENSATED_ADD(real2)
MORPHCL_COMPENSATED_ADD(real4)

// cos_sin (common.clh): (cos x, sin x) rounded about once, without the float built-in's bias.

// Sums the compensated pairs (*sum, *comp) over the work-group (a power of two in size) through `scratch` (two
// real4 per work-item), pairwise with two-sums; every work-item gets the total in *sum, rounded once.
inline void reduce_real4(real4* sum, const real4* comp, __local real4* scratch) {
  const int l = (int)get_local_id(0), size = (int)get_local_size(0);
  scratch[2 * l] = *sum;
  scratch[2 * l + 1] = *comp;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (int stride = size / 2; stride > 0; stride /= 2) {
    if (l < stride) {
      real4 s = scratch[2 * l], c = scratch[2 * l + 1];
      const real4 other = scratch[2 * (l + stride)];
      add_compensated_real4(&s, &c, &other);
      scratch[2 * l] = s;
      scratch[2 * l + 1] = c + scratch[2 * (l + stride) + 1];
    }
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  *sum = scratch[0] + scratch[1];
  barrier(CLK_LOCAL_MEM_FENCE);
}

// The exclusive prefix sum over the work-group's items in order of the compensated pairs (sum, comp), as the pair
// (*offset, *offset_comp): Hillis-Steele through `scratch` (one real4 per work-item: the sum in .xy, its
// compensation in .zw), with two-sums.
inline void exclusive_scan_real2(real2 sum, real2 comp, __local real4* scratch, real2* offset, real2* offset_comp) {
  const int l = (int)get_local_id(0), size = (int)get_local_size(0);
  scratch[l] = (real4)(sum, comp);
  barrier(CLK_LOCAL_MEM_FENCE);
  for (int step = 1; step < size; step *= 2) {
    const real4 mine = scratch[l];
    const real4 add = l >= step ? scratch[l - step] : (real4)(0);
    barrier(CLK_LOCAL_MEM_FENCE);
    real2 s = mine.xy, c = mine.zw;
    const real2 add_sum = add.xy;
    add_compensated_real2(&s, &c, &add_sum);
    scratch[l] = (real4)(s, c + add.zw);
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  const real4 inclusive = scratch[l];
  barrier(CLK_LOCAL_MEM_FENCE);
  real2 s = inclusive.xy, c = inclusive.zw;
  const real2 minus_own = -sum;
  add_compensated_real2(&s, &c, &minus_own);
  *offset = s;
  *offset_comp = c - comp;
}

// One work-group per frame; work-item l owns the contiguous edges [l * chunk, (l + 1) * chunk) of the polygon, so
// any number of edges fits one work-group. Edge i runs from vertex i to vertex i + 1. A closed polygon has
// n_vertices == n_edges (its last edge returns to vertex 0); an open polyline n_vertices == n_edges + 1, weights of
// 0 (so its closure system is zero, lambda = 0 and no edge changes length) and a last vertex after its last edge.
//   LP, LQ          n_edges edge lengths of the ends
//   alphaP, alphaQ  n_edges unwrapped edge headings of the ends
//   weights         n_edges closure weights w_i
//   ts              n_frames transition parameters of the block
//   anchors         n_frames by 2: where each frame's anchor goes, (1 - t) anchorP + t anchorQ
//   out             n_frames by n_vertices by 2 vertex positions (first used for each edge's (cos, sin), then its
//                   vector)
// anchor_vertex < 0 anchors the vertex centroid, else that vertex. scratch: local size 2 real4 per work-item, a
// power of two of them.
__kernel void intrinsic_frames(__global const real* restrict LP, __global const real* restrict LQ,
                               __global const real* restrict alphaP, __global const real* restrict alphaQ,
                               __global const real* restrict weights, __global const real* restrict ts,
                               __global const real* restrict anchors, __global real* restrict out, const int n_edges,
                               const int n_vertices, const int anchor_vertex, __local real4* scratch) {
  const int frame = (int)get_group_id(0);
  const int l = (int)get_local_id(0), size = (int)get_local_size(0);
  const int chunk = (n_edges + size - 1) / size;
  const int begin = min(l * chunk, n_edges), end = min(begin + chunk, n_edges);
  const real t = ts[frame];

  // The closure system: sums of w c^2, w s c, w s^2 and of L c, L s over the interpolated edges. Each heading's
  // (cos, sin) is computed once, straight from the interpolated headings, and parked in the frame's own output
  // slot of that edge, which later passes overwrite with the edge vector and then the vertex.
  __global real* frame_out = out + (size_t)frame * (size_t)n_vertices * 2;
  real4 a = (real4)(0), a_comp = (real4)(0);
  real b = 0, b_comp = 0;
  for (int i = begin; i < end; ++i) {
    const real L = ((real)1 - t) * LP[i] + t * LQ[i];
    const real alpha = ((real)1 - t) * alphaP[i] + t * alphaQ[i];
    const real2 cs = cos_sin(alpha);
    const real c = cs.x, s = cs.y;
    vstore2(cs, i, frame_out);
    const real w = weights[i];
    const real4 terms = (real4)(w * c * c, w * s * c, w * s * s, L * c);
    const real Ls = L * s;
    add_compensated_real4(&a, &a_comp, &terms);
    add_compensated_real(&b, &b_comp, &Ls);
  }
  reduce_real4(&a, &a_comp, scratch);
  const real4 sums = a;
  real4 Lsin_sum = (real4)(b, 0, 0, 0);
  const real4 Lsin_comp = (real4)(b_comp, 0, 0, 0);
  reduce_real4(&Lsin_sum, &Lsin_comp, scratch);
  const real Lsin = Lsin_sum.x;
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
  // part of where the anchor is relative to vertex 0 (the centroid: sum_k (n - 1 - k) e_k / n over n vertices,
  // summed here without the 1 / n; a vertex K: sum_{k < K} e_k).
  real2 own = (real2)(0), own_comp = (real2)(0), anchor = (real2)(0), anchor_comp = (real2)(0);
  for (int i = begin; i < end; ++i) {
    const real L = ((real)1 - t) * LP[i] + t * LQ[i];
    const real2 cs = vload2(i, frame_out);
    const real S = (real)-0.5 * weights[i] * (lambda.x * cs.x + lambda.y * cs.y);
    const real2 e = (L + S) * cs;
    vstore2(e, i, frame_out);
    add_compensated_real2(&own, &own_comp, &e);
    if (anchor_vertex < 0) {
      const real2 weighted = (real)(n_vertices - 1 - i) * e;
      add_compensated_real2(&anchor, &anchor_comp, &weighted);
    } else if (i < anchor_vertex) {
      add_compensated_real2(&anchor, &anchor_comp, &e);
    }
  }
  real2 offset, offset_comp;
  exclusive_scan_real2(own, own_comp, scratch, &offset, &offset_comp);
  real4 anchor_sum = (real4)(anchor, 0, 0);
  const real4 anchor_sum_comp = (real4)(anchor_comp, 0, 0);
  reduce_real4(&anchor_sum, &anchor_sum_comp, scratch);
  const real2 anchor_at = anchor_vertex < 0 ? anchor_sum.xy / (real)n_vertices : anchor_sum.xy;

  // Vertex i is the sum of the edges before it, moved so the anchor lands where it should: the walk starts at
  // this item's offset plus that shift, as a compensated pair, and each vertex is its pair rounded once.
  real2 v = vload2(frame, anchors), v_comp = (real2)(0);
  const real2 minus_anchor = -anchor_at;
  add_compensated_real2(&v, &v_comp, &minus_anchor);
  add_compensated_real2(&v, &v_comp, &offset);
  v_comp += offset_comp;
  for (int i = begin; i < end; ++i) {
    const real2 e = vload2(i, frame_out);
    vstore2(v + v_comp, i, frame_out);
    add_compensated_real2(&v, &v_comp, &e);
  }
  // An open polyline's last vertex follows its last edge, written by the item that owns that edge.
  if (n_vertices > n_edges && begin < end && end == n_edges) vstore2(v + v_comp, n_edges, frame_out);
}
