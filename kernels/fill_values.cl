// The device's own write ceiling: every value set to one constant, with the stores the frame kernels use.
// The benchmarks compare the frame kernels' write rates with it.
#ifndef MORPHCL_COMMON_CLH
#include "common.clh"
#endif

// Work-item q writes the q-th whole vector; the last one also writes the values past the last whole vector.
//   out  n_values, 64-byte aligned
__kernel void fill_values(__global real* restrict out, const int n_values, const real value) {
  const int q = (int)get_global_id(0);
  const int n_whole = n_values / REALV_WIDTH;
  if (q < n_whole) {
    store_realv_streaming((realv)(value), out + (size_t)q * REALV_WIDTH);
  } else if (q == n_whole) {
    for (int j = n_whole * REALV_WIDTH; j < n_values; ++j) out[j] = value;
  }
}
