// Differential frames on a device: every frame's Poisson system in one block for the batched PCG.
#include <morphcl/batched_pcg.hpp>

#include <algorithm>
#include <functional>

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

std::vector<double> differential_frames_device(const Device& device, Precision precision, const DifferentialPlan& plan,
                                               const Eigen::MatrixXd& state, double tolerance,
                                               DifferentialSolveStats* stats, WarmStart warm_start) {
  const int n_frames = static_cast<int>(state.rows());
  const int dim = plan.dim, n_free = plan.n_free();
  const std::size_t per_frame = static_cast<std::size_t>(plan.n_vertices) * static_cast<std::size_t>(dim);
  std::vector<double> frames(per_frame * static_cast<std::size_t>(n_frames));
  const auto store = [&](int f, const Eigen::MatrixXd& free_positions) {
    const Eigen::MatrixXd frame = assemble_frame(plan, free_positions, state, f);
    for (int i = 0; i < plan.n_vertices; ++i)
      for (int c = 0; c < dim; ++c) frames[per_frame * f + static_cast<std::size_t>(i) * dim + c] = frame(i, c);
  };
  DifferentialSolveStats local;
  DifferentialSolveStats& st = stats ? *stats : local;
  st = DifferentialSolveStats{};
  if (n_free == 0) {
    for (int f = 0; f < n_frames; ++f) store(f, Eigen::MatrixXd(0, dim));
    return frames;
  }
  OpenclPcgBackend backend(device, precision);
  const auto K = backend.upload_matrix(plan.K);
  using HostBlock = OpenclPcgBackend::HostBlock;
  std::vector<HostBlock> solved(static_cast<std::size_t>(n_frames));
  // Column k * dim + c of a pass holds coordinate c of its k-th frame: one product reads K once for every frame.
  const auto pass = [&](const std::vector<int>& which, const std::function<Eigen::MatrixXd(int)>& start,
                        int& iterations) {
    if (which.empty()) return;
    const auto m = static_cast<Eigen::Index>(which.size()) * dim;
    HostBlock B(n_free, m), X0(n_free, m);
    for (std::size_t k = 0; k < which.size(); ++k) {
      B.middleCols(static_cast<Eigen::Index>(k) * dim, dim) = differential_rhs(plan, state, which[k]);
      X0.middleCols(static_cast<Eigen::Index>(k) * dim, dim) = start(which[k]);
    }
    const HostBlock X = solve_block(backend, K, plan, which, B, X0, tolerance, st, iterations);
    for (std::size_t k = 0; k < which.size(); ++k)
      solved[static_cast<std::size_t>(which[k])] = X.middleCols(static_cast<Eigen::Index>(k) * dim, dim);
  };
  const auto linear = [&](int f) -> Eigen::MatrixXd { return linear_warm_start(plan, state, f); };
  const auto zero = [&](int) -> Eigen::MatrixXd { return Eigen::MatrixXd::Zero(n_free, dim); };
  std::vector<int> all(static_cast<std::size_t>(n_frames));
  for (int f = 0; f < n_frames; ++f) all[static_cast<std::size_t>(f)] = f;
  if (warm_start == WarmStart::neighbours && n_frames >= 3) {
    // Every other frame (and the last) first; each frame between two solved ones starts from its linear blend
    // plus the mean of its neighbours' departures from theirs.
    std::vector<int> first, second;
    for (int f = 0; f < n_frames; ++f) (f % 2 == 0 || f == n_frames - 1 ? first : second).push_back(f);
    pass(first, linear, st.iterations);
    pass(second, [&](int f) -> Eigen::MatrixXd {
      const auto departure = [&](int g) -> Eigen::MatrixXd { return solved[static_cast<std::size_t>(g)] - linear(g); };
      return linear(f) + 0.5 * (departure(f - 1) + departure(f + 1));
    }, st.second_pass_iterations);
  } else if (warm_start == WarmStart::zero) {
    pass(all, zero, st.iterations);
  } else {
    pass(all, linear, st.iterations);
  }
  for (int f = 0; f < n_frames; ++f) store(f, solved[static_cast<std::size_t>(f)]);
  return frames;
}

}  // namespace morphcl
