// Differential frames on a device: every frame's Poisson system in one block for the batched PCG.
#include <morphcl/batched_pcg.hpp>

#include <algorithm>
#include <functional>
#include <optional>

#include "morphcl/differential.hpp"
#include "morphcl/pcg_device.hpp"

namespace morphcl {

namespace {

// Solves the frames `which` (their right-hand sides and warm starts as columns f * dim + c of one block) on the
// device; returns the free vertices' positions in the same layout and adds to the statistics.
OpenclPcgBackend::HostBlock solve_block(OpenclPcgBackend& backend, const OpenclPcgBackend::Matrix& K,
                                        const DifferentialPlan& plan, const std::vector<int>& which,
                                        const OpenclPcgBackend::HostBlock& B, const OpenclPcgBackend::HostBlock& X0,
                                        double tolerance, DifferentialSolveStats& stats, int& iterations) {
  const int dim = plan.dim;
  auto x = backend.upload_block(X0);
  PcgOptions options;
  options.tolerance = tolerance;
  options.max_iterations = std::max(1000, 4 * plan.n_free());
  const PcgResult result = batched_pcg(backend, K, backend.upload_block(B), x, options);
  for (std::size_t j = 0; j < result.columns.size(); ++j) {
    const auto& c = result.columns[j];
    if (c.status != PcgStatus::converged && c.status != PcgStatus::zero_rhs)
      throw Error(Exit::software, "the differential solve of frame " + std::to_string(which[j / dim] + 1) +
                                      ", coordinate " + std::string(1, "xyz"[j % dim]) + " stopped: " +
                                      to_string(c.status) + (c.reason.empty() ? "" : " (" + c.reason + ")"));
    stats.worst_residual = std::max(stats.worst_residual, c.relative_residual);
  }
  stats.columns += static_cast<int>(result.columns.size());
  stats.products += result.spmm_count;
  stats.column_iterations += result.spmm_columns;
  iterations = result.iterations;
  return backend.download_block(x);
}

}  // namespace

int differential_block_frames(const Device& device, Precision precision, const DifferentialPlan& plan) {
  // The solver holds five blocks (B, X, R, P, Q) of #free by 3 * frames; a quarter of the device's memory (at
  // most 2 GiB) for them, and no buffer past the device's allocation limit.
  const std::size_t real = precision == Precision::f64 ? sizeof(double) : sizeof(float);
  const std::size_t per_frame = std::max<std::size_t>(1, static_cast<std::size_t>(plan.n_free()) *
                                                             static_cast<std::size_t>(plan.dim) * real);
  const std::size_t budget = std::min<std::size_t>(device.info().global_mem_bytes / 4, std::size_t(2) << 30);
  const std::size_t by_total = budget / (5 * per_frame);
  const std::size_t by_buffer = device.info().max_alloc_bytes / per_frame;
  return static_cast<int>(std::clamp<std::size_t>(std::min(by_total, by_buffer), 1, 1 << 20));
}

void differential_frames_device(const Device& device, Precision precision, const DifferentialPlan& plan,
                                const Eigen::MatrixXd& state, double tolerance, const FrameSink& sink,
                                DifferentialSolveStats* stats, WarmStart warm_start, int max_block_frames) {
  const int n_frames = static_cast<int>(state.rows());
  const int dim = plan.dim, n_free = plan.n_free();
  const std::size_t per_frame = static_cast<std::size_t>(plan.n_vertices) * static_cast<std::size_t>(dim);
  DifferentialSolveStats local;
  DifferentialSolveStats& st = stats ? *stats : local;
  st = DifferentialSolveStats{};
  const int block = max_block_frames > 0 ? max_block_frames : differential_block_frames(device, precision, plan);
  std::optional<OpenclPcgBackend> backend;
  OpenclPcgBackend::Matrix K;
  if (n_free > 0) {
    backend.emplace(device, precision);
    K = backend->upload_matrix(plan.K);
  }
  using HostBlock = OpenclPcgBackend::HostBlock;
  std::vector<double> out;
  for (int first = 0; first < n_frames; first += block) {
    const int count = std::min(block, n_frames - first);
    std::vector<HostBlock> solved(static_cast<std::size_t>(count));
    // Column k * dim + c of a pass holds coordinate c of its k-th frame: one product reads K once for every frame.
    const auto pass = [&](const std::vector<int>& which, const std::function<Eigen::MatrixXd(int)>& start,
                          int& iterations) {
      if (which.empty() || n_free == 0) return;
      const auto m = static_cast<Eigen::Index>(which.size()) * dim;
      HostBlock B(n_free, m), X0(n_free, m);
      for (std::size_t k = 0; k < which.size(); ++k) {
        B.middleCols(static_cast<Eigen::Index>(k) * dim, dim) = differential_rhs(plan, state, which[k]);
        X0.middleCols(static_cast<Eigen::Index>(k) * dim, dim) = start(which[k]);
      }
      int pass_iterations = 0;
      const HostBlock X = solve_block(*backend, K, plan, which, B, X0, tolerance, st, pass_iterations);
      iterations = std::max(iterations, pass_iterations);
      for (std::size_t k = 0; k < which.size(); ++k)
        solved[static_cast<std::size_t>(which[k] - first)] = X.middleCols(static_cast<Eigen::Index>(k) * dim, dim);
    };
    const auto linear = [&](int f) -> Eigen::MatrixXd { return linear_warm_start(plan, state, f); };
    const auto zero = [&](int) -> Eigen::MatrixXd { return Eigen::MatrixXd::Zero(n_free, dim); };
    std::vector<int> all;
    for (int f = first; f < first + count; ++f) all.push_back(f);
    if (warm_start == WarmStart::neighbours && count >= 3) {
      // Every other frame (and the block's last) first; each frame between two solved ones starts from its
      // linear blend plus the mean of its neighbours' departures from theirs.
      std::vector<int> even, odd;
      for (int f = first; f < first + count; ++f) ((f - first) % 2 == 0 || f == first + count - 1 ? even : odd).push_back(f);
      pass(even, linear, st.iterations);
      pass(odd, [&](int f) -> Eigen::MatrixXd {
        const auto departure = [&](int g) -> Eigen::MatrixXd {
          return solved[static_cast<std::size_t>(g - first)] - linear(g);
        };
        return linear(f) + 0.5 * (departure(f - 1) + departure(f + 1));
      }, st.second_pass_iterations);
    } else if (warm_start == WarmStart::bisection && count >= 3) {
      // Frames every `stride` apart (and the block's last) first, from their linear blends; then, halving the
      // stride, each new frame from its linear blend plus its solved neighbours' departures, weighted by distance.
      int stride = 1;
      while (stride * 16 <= count) stride *= 2;
      std::vector<char> done(static_cast<std::size_t>(count), 0);
      std::vector<int> coarse;
      for (int k = 0; k < count; k += stride) coarse.push_back(first + k);
      if (coarse.back() != first + count - 1) coarse.push_back(first + count - 1);
      pass(coarse, linear, st.iterations);
      for (const int f : coarse) done[static_cast<std::size_t>(f - first)] = 1;
      const auto from_neighbours = [&](int f) -> Eigen::MatrixXd {
        int below = f - first, above = f - first;
        while (!done[static_cast<std::size_t>(below)]) --below;
        while (!done[static_cast<std::size_t>(above)]) ++above;
        const double w = static_cast<double>(f - first - below) / (above - below);
        const auto departure = [&](int k) -> Eigen::MatrixXd {
          return solved[static_cast<std::size_t>(k)] - linear(first + k);
        };
        return linear(f) + (1 - w) * departure(below) + w * departure(above);
      };
      for (stride /= 2; stride >= 1; stride /= 2) {
        std::vector<int> level;
        for (int k = stride; k < count; k += 2 * stride)
          if (!done[static_cast<std::size_t>(k)]) level.push_back(first + k);
        pass(level, from_neighbours, st.second_pass_iterations);
        for (const int f : level) done[static_cast<std::size_t>(f - first)] = 1;
      }
    } else {
      pass(all, warm_start == WarmStart::zero ? std::function<Eigen::MatrixXd(int)>(zero) : linear, st.iterations);
    }
    out.assign(per_frame * static_cast<std::size_t>(count), 0.0);
    for (int k = 0; k < count; ++k) {
      const Eigen::MatrixXd frame = assemble_frame(
          plan, n_free > 0 ? Eigen::MatrixXd(solved[static_cast<std::size_t>(k)]) : Eigen::MatrixXd(0, dim), state, first + k);
      for (int i = 0; i < plan.n_vertices; ++i)
        for (int c = 0; c < dim; ++c) out[per_frame * k + static_cast<std::size_t>(i) * dim + c] = frame(i, c);
    }
    FrameBlock b;
    b.first_frame = first;
    b.n_frames = count;
    b.n_vertices = plan.n_vertices;
    b.dim = dim;
    b.f64 = out.data();
    sink(b);
  }
}

std::vector<double> differential_frames_device(const Device& device, Precision precision, const DifferentialPlan& plan,
                                               const Eigen::MatrixXd& state, double tolerance,
                                               DifferentialSolveStats* stats, WarmStart warm_start) {
  std::vector<double> frames;
  frames.reserve(static_cast<std::size_t>(plan.n_vertices) * static_cast<std::size_t>(plan.dim) *
                 static_cast<std::size_t>(state.rows()));
  differential_frames_device(
      device, precision, plan, state, tolerance,
      [&](const FrameBlock& b) { frames.insert(frames.end(), b.f64, b.f64 + b.values_per_frame() * b.n_frames); },
      stats, warm_start);
  return frames;
}

}  // namespace morphcl
