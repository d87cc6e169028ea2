// The host's choices for a GPU, on the test device: MORPHCL_DEVICE_KIND=gpu makes the host choose as it does for a
// GPU (the solver's entries layout, blocks resident on the device, host blocks in host memory rather than the
// device's pool) while the kernels run on the device there is. The methods must give the reference's frames.
#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/methods/arap.hpp"
#include "morphcl/methods/differential.hpp"
#include "morphcl/runtime/pcg_device.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

TEST_CASE("gpu kind: a device taken as a GPU takes the GPU's paths and gives the reference's frames",
          "[kernel][arap][differential]") {
  const ScopedEnv kind("MORPHCL_DEVICE_KIND", "gpu");
  const Device device = Device::open(device_spec(""));
  REQUIRE(device.info().type == "gpu");
  REQUIRE(!device.is_cpu());
  CHECK(OpenclPcgBackend(device, Precision::f32).layout() == OpenclPcgBackend::Layout::entries);

  const Shape sphere = icosphere(2), bumpy = bumpy_copy(sphere, 2.8);
  for (const int n_frames : {1, 3, 17}) {
    INFO(n_frames << " frames");
    // ARAP: by default the blocks stay on a GPU with fp64.
    const ArapPlan plan = make_arap_plan(sphere, bumpy);
    const auto ts = mid_frame_times(n_frames);
    const auto reference = arap_frames_reference(plan, ts);
    std::vector<double> frames;
    ArapSolveStats stats;
    arap(
        Backend{device, Precision::f32}, plan, ts,
        [&](const FrameBlock& b) {
          for (int f = 0; f < b.n_frames; ++f)
            for (int i = 0; i < b.n_vertices; ++i)
              for (int c = 0; c < b.dim; ++c) frames.push_back(b.at(f, i, c));
        },
        &stats);
    CHECK(stats.resident == device.info().fp64);
    CHECK(max_relative_difference(frames, reference) <= 5e-4);
    CHECK(stats.worst_residual <= 1e-5 * 1.0001);

    // Differential: a wave, every frame solved in the entries layout from host blocks in host memory.
    const Shape a = icosphere(3), b = bumpy_copy(a, 0.5);
    Eigen::VectorXd onset(a.n_vertices());
    for (int i = 0; i < a.n_vertices(); ++i) onset(i) = 0.5 * (a.V(i, 0) + 1) * 0.7;
    const Eigen::MatrixXd state = onset_state(onset, 0.3, n_frames);
    const DifferentialPlan dplan = make_differential_plan(a, b, state);
    for (const WarmStart warm : {WarmStart::bisection, WarmStart::projection}) {
      DifferentialSolveStats dstats;
      const auto device_frames = differential_frames_device(device, Precision::f32, dplan, state, 1e-5, &dstats, warm);
      const double difference = max_relative_difference(device_frames, differential_frames_reference(dplan, state));
      INFO("differential, warm start " << static_cast<int>(warm) << ": difference " << difference);
      CHECK(difference <= 1e-3);
      CHECK(dstats.worst_residual <= 1e-5 * 1.0001);
    }
  }
}

TEST_CASE("gpu kind: MORPHCL_DEVICE_KIND other than cpu or gpu is refused as the devices are found", "[device]") {
  for (const char* bad : {"GPU", "accelerator", "x"}) {
    const ScopedEnv kind("MORPHCL_DEVICE_KIND", bad);
    require_error([] { Device::open(device_spec("")); }, Exit::usage,
                  {std::string("MORPHCL_DEVICE_KIND=") + bad + ": expected cpu or gpu"});
  }
  const ScopedEnv kind("MORPHCL_DEVICE_KIND", "cpu");
  CHECK(Device::open(device_spec("")).info().type == "cpu");
}
