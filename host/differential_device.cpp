// Differential frames on a device: every frame's Poisson system in one block for the batched PCG.
#include <morphcl/batched_pcg.hpp>

#include <algorithm>

#include "morphcl/differential.hpp"
#include "morphcl/pcg_device.hpp"

namespace morphcl {

std::vector<double> differential_frames_device(const Device& device, Precision precision, const DifferentialPlan& plan,
                                               const Eigen::MatrixXd& state, double tolerance,
                                               DifferentialSolveStats* stats) {
  const int n_frames = static_cast<int>(state.rows());
  const int dim = plan.dim, n_free = plan.n_free();
  const std::size_t per_frame = static_cast<std::size_t>(plan.n_vertices) * static_cast<std::size_t>(dim);
  std::vector<double> frames(per_frame * static_cast<std::size_t>(n_frames));
  const auto store = [&](int f, const Eigen::MatrixXd& free_positions) {
    const Eigen::MatrixXd frame = assemble_frame(plan, free_positions, state, f);
    for (int i = 0; i < plan.n_vertices; ++i)
      for (int c = 0; c < dim; ++c) frames[per_frame * f + static_cast<std::size_t>(i) * dim + c] = frame(i, c);
  };
  if (n_free == 0) {
    for (int f = 0; f < n_frames; ++f) store(f, Eigen::MatrixXd(0, dim));
    if (stats) *stats = DifferentialSolveStats{};
    return frames;
  }
  // Column f * dim + c holds coordinate c of frame f: one product reads K once for every frame.
  const Eigen::Index m = static_cast<Eigen::Index>(n_frames) * dim;
  OpenclPcgBackend::HostBlock B(n_free, m), X(n_free, m);
  for (int f = 0; f < n_frames; ++f) {
    B.middleCols(static_cast<Eigen::Index>(f) * dim, dim) = differential_rhs(plan, state, f);
    X.middleCols(static_cast<Eigen::Index>(f) * dim, dim) = linear_warm_start(plan, state, f);
  }
  OpenclPcgBackend backend(device, precision);
  const auto K = backend.upload_matrix(plan.K);
  const auto b = backend.upload_block(B);
  auto x = backend.upload_block(X);
  PcgOptions options;
  options.tolerance = tolerance;
  options.max_iterations = std::max(1000, 4 * n_free);
  const PcgResult result = batched_pcg(backend, K, b, x, options);
  for (std::size_t j = 0; j < result.columns.size(); ++j) {
    const auto& c = result.columns[j];
    if (c.status != PcgStatus::converged && c.status != PcgStatus::zero_rhs)
      throw Error(Exit::software, "the differential solve of frame " + std::to_string(j / dim + 1) + ", coordinate " +
                                      std::string(1, "xyz"[j % dim]) + " stopped: " + to_string(c.status) +
                                      (c.reason.empty() ? "" : " (" + c.reason + ")"));
  }
  X = backend.download_block(x);
  for (int f = 0; f < n_frames; ++f) store(f, X.middleCols(static_cast<Eigen::Index>(f) * dim, dim));
  if (stats) {
    stats->columns = static_cast<int>(m);
    stats->iterations = result.iterations;
    stats->products = result.spmm_count;
    stats->worst_residual = 0;
    for (const auto& c : result.columns) stats->worst_residual = std::max(stats->worst_residual, c.relative_residual);
  }
  return frames;
}

}  // namespace morphcl
