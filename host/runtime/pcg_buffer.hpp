#pragma once
// The OpenCL buffer under a batched PCG block, for the kernels of the methods that fill the blocks the solver then
// solves (kernels/differential.cl). Only the runtime's and the methods' sources include it.
#include "morphcl/runtime/pcg_device.hpp"
#include "runtime/cl_runtime.hpp"

namespace morphcl {

/// The buffer holding `block` (rows of block.pitch values in the backend's precision).
const cl::Buffer& device_buffer(const OpenclPcgBackend::Block& block);

}  // namespace morphcl
