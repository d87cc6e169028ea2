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

// intrinsic_frames_lanes walks a vector of frames in about the time intrinsic_frames takes for 2.5 frames in one
// work-item (measured on PoCL with AVX-512: 1 000 000 vertices, blocks of 2 frames), so it pays where a block
// fills whole vectors, one or more a core. Its blocks may grow past kMaxBlockBytes to kMaxLaneBlockBytes to hold a
// vector of frames for every core.
constexpr double kLaneWalkCost = 2.5;
constexpr std::size_t kMaxLaneBlockBytes = std::size_t(64) << 20;

struct LaneBlocks {
  bool lanes = false;
  std::size_t block_bytes = kMaxBlockBytes;
};

// Whether blocks of the lanes kernel are faster than intrinsic_frames's work-group per frame, and their size.
LaneBlocks lane_blocks(int n_frames, std::size_t frame_bytes, int width, int units) {
  units = std::max(1, units);
  width = std::max(1, width);
  const std::size_t wanted = static_cast<std::size_t>(width) * static_cast<std::size_t>(units);
  const std::size_t fit = std::max<std::size_t>(1, kMaxBlockBytes / std::max<std::size_t>(1, frame_bytes));
  const std::size_t fit_lanes = std::max<std::size_t>(1, kMaxLaneBlockBytes / std::max<std::size_t>(1, frame_bytes));
  const std::size_t block =
      std::min<std::size_t>(static_cast<std::size_t>(n_frames), std::max(fit, std::min(wanted, fit_lanes)));
  const auto rounds = [units](std::size_t items) { return static_cast<double>((items + units - 1) / units); };
  const std::size_t chunks = realv_chunks(static_cast<int>(block), width);
  LaneBlocks out;
  out.lanes = kLaneWalkCost * rounds(chunks) < rounds(block);
  out.block_bytes = std::max(kMaxBlockBytes, block * frame_bytes);
  return out;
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
  const auto& device = backend.device;
  // A vector of frames per work-item on a CPU device (see kernels/intrinsic.cl) where the blocks have frames
  // enough, unless a work-group is asked for.
  const int width = realv_width(device, backend.precision);
  const std::size_t frame_bytes = static_cast<std::size_t>(plan.n) * 2 * real_bytes(backend.precision);
  const int units = static_cast<int>(device.info().compute_units);
  const LaneBlocks choice =
      work_group == 0 && device.is_cpu() ? lane_blocks(n_frames, frame_bytes, width, units) : LaneBlocks{};
  const bool lanes = choice.lanes;
  DeviceFrames frames(backend.device, backend.precision, plan.n, 2, n_frames, 0,
                      lanes ? choice.block_bytes : kMaxBlockBytes);
  cl::Kernel kernel = with_cl_errors("preparing the intrinsic frames on " + device.info().name, [&] {
    return cl::Kernel(device.impl().program("intrinsic.cl", backend.precision),
                      lanes ? "intrinsic_frames_lanes" : "intrinsic_frames");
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
  const auto chunks = [width](int count) { return realv_chunks(count, width); };
  cl::Buffer block_ts = frames.allocate(chunks(frames.block_frames()) * static_cast<std::size_t>(width));
  cl::Buffer anchors = frames.allocate(static_cast<std::size_t>(frames.block_frames()) * 2);
  for (int first = 0; first < n_frames; first += frames.block_frames()) {
    const int count = std::min(frames.block_frames(), n_frames - first);
    std::vector<double> t(ts.begin() + first, ts.begin() + first + count);
    std::vector<double> anchor_points;
    for (double x : t) {
      const Eigen::RowVector2d a = (1 - x) * plan.anchorP + x * plan.anchorQ;
      anchor_points.push_back(a.x());
      anchor_points.push_back(a.y());
    }
    frames.write(anchors, anchor_points);
    t.resize(chunks(count) * static_cast<std::size_t>(width), 0.0);
    frames.write(block_ts, t);
    with_cl_errors("setting the intrinsic kernel's arguments", [&] {
      int arg = 0;
      for (cl::Buffer* b : {&LP, &LQ, &alphaP, &alphaQ, &weights, &block_ts, &anchors, &frames.out()})
        kernel.setArg(arg++, *b);
      kernel.setArg(arg++, plan.n_edges());
      kernel.setArg(arg++, plan.n);
      kernel.setArg(arg++, plan.anchor == Anchor::vertex ? plan.anchor_vertex : -1);
      if (lanes) {
        kernel.setArg(arg++, count);
      } else {
        // Two real4 per work-item: a compensated pair of the reductions and scans.
        kernel.setArg(arg++, cl::Local(static_cast<std::size_t>(group) * 8 * frames.real_size()));
      }
    });
    if (lanes)
      frames.launch(kernel, first, count, cl::NDRange(chunks(count)), cl::NDRange(1));
    else
      frames.launch(kernel, first, count, cl::NDRange(static_cast<std::size_t>(group) * count), cl::NDRange(group));
    frames.deliver(sink);
  }
}

}  // namespace morphcl
