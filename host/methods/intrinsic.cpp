// Intrinsic polygon frames on a device: the wrapper of kernels/intrinsic.cl.
#include "morphcl/methods/intrinsic.hpp"

#include <algorithm>
#include <cmath>

#include "runtime/device_frames.hpp"

namespace morphcl {
namespace {

// Edges per work-item below which a smaller work-group serves better (small polygons, many frames).
constexpr int kEdgesPerItem = 8;
constexpr int kMaxGroup = 256;

// On a CPU device one work-group runs on one core, so more work-items only add barriers: one per frame is
// fastest there (measured on PoCL: 2x at 1000 edges); a GPU needs many.
int work_group_size(int n_edges, std::size_t kernel_limit, bool cpu) {
  int size = 1;
  if (cpu) return size;
  while (size < kMaxGroup && size * kEdgesPerItem < n_edges && static_cast<std::size_t>(size) * 2 <= kernel_limit)
    size *= 2;
  return size;
}

std::vector<double> to_vector(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

}  // namespace

void intrinsic(const Backend& backend, const IntrinsicPlan& plan, const std::vector<double>& ts, const FrameSink& sink,
               int work_group) {
  if (work_group < 0 || (work_group & (work_group - 1)) != 0)
    throw Error(Exit::usage, "the work-group size must be 0 (automatic) or a power of two");
  if (ts.empty()) throw Error(Exit::usage, "no frames to compute");
  for (double t : ts)
    if (!std::isfinite(t)) throw Error(Exit::data, "a transition parameter is not finite");
  const int n_frames = static_cast<int>(ts.size());
  if (backend.is_reference()) {
    reference_blocks(
        n_frames, plan.n, 2,
        [&](int first, int count) {
          return intrinsic_frames_reference(plan, std::vector<double>(ts.begin() + first, ts.begin() + first + count));
        },
        sink);
    return;
  }
  DeviceFrames frames(backend.device, backend.precision, plan.n, 2, n_frames, 0);
  const auto& device = backend.device;
  cl::Kernel kernel = with_cl_errors("preparing the intrinsic frames on " + device.info().name, [&] {
    return cl::Kernel(device.impl().program("intrinsic.cl", backend.precision), "intrinsic_frames");
  });
  const std::size_t kernel_limit = with_cl_errors("querying the intrinsic kernel", [&] {
    return kernel.getWorkGroupInfo<CL_KERNEL_WORK_GROUP_SIZE>(device.impl().device);
  });
  const int group = work_group > 0 ? work_group : work_group_size(plan.n_edges(), kernel_limit, device.is_cpu());
  if (static_cast<std::size_t>(group) > kernel_limit)
    throw Error(Exit::unavailable, "work-groups of " + std::to_string(group) + " exceed the device's limit of " +
                                       std::to_string(kernel_limit) + " for intrinsic_frames");
  cl::Buffer LP = frames.upload(to_vector(plan.LP)), LQ = frames.upload(to_vector(plan.LQ));
  cl::Buffer alphaP = frames.upload(to_vector(plan.alphaP)), alphaQ = frames.upload(to_vector(plan.alphaQ));
  cl::Buffer weights = frames.upload(to_vector(plan.w));
  cl::Buffer block_ts = frames.allocate(static_cast<std::size_t>(frames.block_frames()));
  cl::Buffer anchors = frames.allocate(static_cast<std::size_t>(frames.block_frames()) * 2);
  for (int first = 0; first < n_frames; first += frames.block_frames()) {
    const int count = std::min(frames.block_frames(), n_frames - first);
    const std::vector<double> t(ts.begin() + first, ts.begin() + first + count);
    std::vector<double> anchor_points;
    for (double x : t) {
      const Eigen::RowVector2d a = (1 - x) * plan.anchorP + x * plan.anchorQ;
      anchor_points.push_back(a.x());
      anchor_points.push_back(a.y());
    }
    frames.write(block_ts, t);
    frames.write(anchors, anchor_points);
    with_cl_errors("setting the intrinsic kernel's arguments", [&] {
      int arg = 0;
      for (cl::Buffer* b : {&LP, &LQ, &alphaP, &alphaQ, &weights, &block_ts, &anchors, &frames.out()})
        kernel.setArg(arg++, *b);
      kernel.setArg(arg++, plan.n_edges());
      kernel.setArg(arg++, plan.n);
      kernel.setArg(arg++, plan.anchor == Anchor::vertex ? plan.anchor_vertex : -1);
      // Two real4 per work-item: a compensated pair of the reductions and scans.
      kernel.setArg(arg++, cl::Local(static_cast<std::size_t>(group) * 8 * frames.real_size()));
    });
    frames.launch(kernel, first, count, cl::NDRange(static_cast<std::size_t>(group) * count), cl::NDRange(group));
    frames.deliver(sink);
  }
}

}  // namespace morphcl
