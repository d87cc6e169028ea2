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

MORPHCL_COMPENSATED_ADD(realv)

// The same frames with a vector of frames per work-item, for CPU devices: work-item k takes the block's frames
// k * REALV_WIDTH + j, a lane each, and walks every edge itself, so there is nothing to reduce or scan across
// work-items and no barrier, and the trigonometry and the compensated sums run in the device's vector registers
// (the kernel above ran one value at a time there). Each lane's sums are one work-item's sums of the kernel above
// in a work-group of one. An edge's (cos, sin) and vector are recomputed in each walk rather than parked in the
// output. ts: the block's frames, padded to whole vectors (lanes past n_frames compute values nobody writes).
// Global size: the block's chunks, n_frames / REALV_WIDTH rounded up, rounded up to the work-group size.
__kernel void intrinsic_frames_lanes(__global const real* restrict LP, __global const real* restrict LQ,
                                     __global const real* restrict alphaP, __global const real* restrict alphaQ,
                                     __global const real* restrict weights, __global const real* restrict ts,
                                     __global const real* restrict anchors, __global real* restrict out,
                                     const int n_edges, const int n_vertices, const int anchor_vertex,
                                     const int n_frames) {
  const int k = (int)get_global_id(0);
  const int f0 = k * REALV_WIDTH;
  if (f0 >= n_frames) return;
  const int count = min(REALV_WIDTH, n_frames - f0);
  const realv t = vload_realv(k, ts), u = (real)1 - t;

  // The closure system's sums, per lane.
  realv a0 = 0, a1 = 0, a2 = 0, a3 = 0, b = 0, a0_comp = 0, a1_comp = 0, a2_comp = 0, a3_comp = 0, b_comp = 0;
  for (int i = 0; i < n_edges; ++i) {
    const realv L = u * LP[i] + t * LQ[i];
    realv c;
    const realv s = sin_cos_realv(u * alphaP[i] + t * alphaQ[i], &c);
    const real w = weights[i];
    const realv wcc = w * c * c, wsc = w * s * c, wss = w * s * s, Lc = L * c, Ls = L * s;
    add_compensated_realv(&a0, &a0_comp, &wcc);
    add_compensated_realv(&a1, &a1_comp, &wsc);
    add_compensated_realv(&a2, &a2_comp, &wss);
    add_compensated_realv(&a3, &a3_comp, &Lc);
    add_compensated_realv(&b, &b_comp, &Ls);
  }
  // Each sum rounded once, as reduce_real4 leaves it.
  const realv m00 = a0 + a0_comp, m01 = a1 + a1_comp, m11 = a2 + a2_comp, Lcos = a3 + a3_comp, Lsin = b + b_comp;
  const realv det = m00 * m11 - m01 * m01, trace = m00 + m11;
  // Both branches of the kernel above, each lane taking its own.
  const realv regular_x = (real)2 * (m11 * Lcos - m01 * Lsin) / det;
  const realv regular_y = (real)2 * (m00 * Lsin - m01 * Lcos) / det;
  const realv_mask first_column = m00 >= m11;
  const realv col_x = select(m01, m00, first_column), col_y = select(m11, m01, first_column);
  const realv norm = sqrt(col_x * col_x + col_y * col_y);
  const realv_mask has_norm = norm > (real)0;
  const realv ux = select((realv)1, col_x / norm, has_norm), uy = select((realv)0, col_y / norm, has_norm);
  const realv along = select((realv)0, (real)2 * (ux * Lcos + uy * Lsin) / trace, trace > (real)0);
  const realv_mask regular = fabs(det) > (real)1e-14 * trace * trace;
  const realv lambda_x = select(along * ux, regular_x, regular), lambda_y = select(along * uy, regular_y, regular);

  // Where the anchor lies relative to vertex 0 (the centroid's sum without the 1 / n, or the edges before K).
  realv ax = 0, ay = 0, ax_comp = 0, ay_comp = 0;
  const int anchor_edges = anchor_vertex < 0 ? n_edges : min(anchor_vertex, n_edges);
  for (int i = 0; i < anchor_edges; ++i) {
    const realv L = u * LP[i] + t * LQ[i];
    realv c;
    const realv s = sin_cos_realv(u * alphaP[i] + t * alphaQ[i], &c);
    const realv S = (real)-0.5 * weights[i] * (lambda_x * c + lambda_y * s);
    const real weight = anchor_vertex < 0 ? (real)(n_vertices - 1 - i) : (real)1;
    const realv ex = weight * ((L + S) * c), ey = weight * ((L + S) * s);
    add_compensated_realv(&ax, &ax_comp, &ex);
    add_compensated_realv(&ay, &ay_comp, &ey);
  }
  realv anchor_x = ax + ax_comp, anchor_y = ay + ay_comp;
  if (anchor_vertex < 0) {
    anchor_x /= (real)n_vertices;
    anchor_y /= (real)n_vertices;
  }

  // The walk from where each frame's anchor goes, minus the anchor's place.
  real lane_x[REALV_WIDTH], lane_y[REALV_WIDTH];
  for (int j = 0; j < REALV_WIDTH; ++j) {
    lane_x[j] = j < count ? anchors[2 * (f0 + j)] : (real)0;
    lane_y[j] = j < count ? anchors[2 * (f0 + j) + 1] : (real)0;
  }
  realv vx = vload_realv(0, lane_x), vy = vload_realv(0, lane_y), vx_comp = 0, vy_comp = 0;
  const realv minus_x = -anchor_x, minus_y = -anchor_y;
  add_compensated_realv(&vx, &vx_comp, &minus_x);
  add_compensated_realv(&vy, &vy_comp, &minus_y);
  const size_t frame_values = (size_t)n_vertices * 2;
  __global real* frame0 = out + (size_t)f0 * frame_values;
  for (int i = 0; i < n_edges; ++i) {
    vstore_realv(vx + vx_comp, 0, lane_x);
    vstore_realv(vy + vy_comp, 0, lane_y);
    for (int j = 0; j < count; ++j) {
      frame0[(size_t)j * frame_values + 2 * (size_t)i] = lane_x[j];
      frame0[(size_t)j * frame_values + 2 * (size_t)i + 1] = lane_y[j];
    }
    const realv L = u * LP[i] + t * LQ[i];
    realv c;
    const realv s = sin_cos_realv(u * alphaP[i] + t * alphaQ[i], &c);
    const realv S = (real)-0.5 * weights[i] * (lambda_x * c + lambda_y * s);
    const realv ex = (L + S) * c, ey = (L + S) * s;
    add_compensated_realv(&vx, &vx_comp, &ex);
    add_compensated_realv(&vy, &vy_comp, &ey);
  }
  // An open polyline's last vertex follows its last edge.
  if (n_vertices > n_edges) {
    vstore_realv(vx + vx_comp, 0, lane_x);
    vstore_realv(vy + vy_comp, 0, lane_y);
    for (int j = 0; j < count; ++j) {
      frame0[(size_t)j * frame_values + 2 * (size_t)n_edges] = lane_x[j];
      frame0[(size_t)j * frame_values + 2 * (size_t)n_edges + 1] = lane_y[j];
    }
  }
}
