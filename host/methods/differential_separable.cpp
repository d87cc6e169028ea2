// Separable transition states: K solves, then every frame is a blend of the K solutions and the source.
#include <algorithm>
#include <cmath>

#include "runtime/device_frames.hpp"

#include "morphcl/check.hpp"
#include "morphcl/methods/differential.hpp"
#include "morphcl/error.hpp"

namespace morphcl {

std::optional<SeparableState> separable_form(const Eigen::MatrixXd& state, double tolerance) {
  if (state.rows() == 0 || state.cols() == 0) return std::nullopt;
  Eigen::Index row = 0, col = 0;
  const double peak = state.cwiseAbs().maxCoeff(&row, &col);
  SeparableState s;
  s.masks = state.row(row).transpose();
  s.curves = Eigen::MatrixXd::Zero(state.rows(), 1);
  if (peak == 0) return s;
  for (Eigen::Index f = 0; f < state.rows(); ++f) s.curves(f, 0) = state(f, col) / peak;
  // The form must reproduce every entry, not only the column it was read from.
  for (Eigen::Index f = 0; f < state.rows(); ++f)
    for (Eigen::Index i = 0; i < state.cols(); ++i)
      if (!(std::abs(state(f, i) - s.curves(f, 0) * s.masks(i, 0)) <= tolerance)) return std::nullopt;
  return s;
}

std::vector<Eigen::MatrixXd> separable_basis(const Backend& backend, const DifferentialPlan& plan,
                                             const SeparableState& separable, double tolerance,
                                             DifferentialSolveStats* stats) {
  if (separable.masks.rows() != plan.n_vertices)
    throw Error(Exit::data, "separable state: " + std::to_string(separable.masks.rows()) + " mask values for " +
                                std::to_string(plan.n_vertices) + " vertices");
  // Each term's mask is a one-frame state: its frame is the morph with that mask at t = 1.
  const Eigen::MatrixXd basis_state = separable.masks.transpose();
  // K * dim columns are cheap: solve them in double where the device can, so the blend carries no solver error.
  const bool fp64 = !backend.is_reference() && backend.device.info().fp64;
  const std::vector<double> frames =
      backend.is_reference()
          ? differential_frames_reference(plan, basis_state)
          : differential_frames_device(backend.device, fp64 ? Precision::f64 : backend.precision, plan, basis_state,
                                       fp64 ? std::min(tolerance, kDoubleSolveTolerance) : tolerance, stats);
  if (backend.is_reference() && stats) *stats = DifferentialSolveStats{};
  std::vector<Eigen::MatrixXd> basis;
  const std::size_t per_frame = static_cast<std::size_t>(plan.n_vertices) * static_cast<std::size_t>(plan.dim);
  for (int k = 0; k < separable.n_terms(); ++k) {
    Eigen::MatrixXd X(plan.n_vertices, plan.dim);
    for (int i = 0; i < plan.n_vertices; ++i)
      for (int c = 0; c < plan.dim; ++c) X(i, c) = frames[per_frame * k + static_cast<std::size_t>(i) * plan.dim + c];
    basis.push_back(std::move(X));
  }
  return basis;
}

BlendProblem separable_blend_problem(const DifferentialPlan& plan, const SeparableState& separable,
                                     const std::vector<Eigen::MatrixXd>& basis) {
  const int K = separable.n_terms();
  if (static_cast<int>(basis.size()) != K)
    throw Error(Exit::software, "separable blend: " + std::to_string(basis.size()) + " basis frames for " +
                                    std::to_string(K) + " terms");
  BlendProblem problem;
  problem.shapes.push_back(plan.V0);
  for (const auto& X : basis) problem.shapes.push_back(X);
  problem.weights.resize(separable.n_frames(), K + 1);
  problem.weights.rightCols(K) = separable.curves;
  problem.weights.col(0) = Eigen::VectorXd::Ones(separable.n_frames()) - separable.curves.rowwise().sum();
  return problem;
}

void differential(const Backend& backend, const DifferentialPlan& plan, const Eigen::MatrixXd& state,
                  const DifferentialSolveOptions& options, const FrameSink& sink, DifferentialRun* run,
                  const std::optional<SeparableState>& separable, bool per_frame) {
  DifferentialRun local;
  DifferentialRun& r = run ? *run : local;
  r = DifferentialRun{};
  if (state.rows() == 0) throw Error(Exit::usage, "no frames to compute");
  std::optional<SeparableState> form = separable;
  if (!form && !per_frame) form = separable_form(state);
  if (form) {
    const auto basis = separable_basis(backend, plan, *form, options.tolerance, &r.stats);
    r.separable_terms = form->n_terms();
    blend(backend, separable_blend_problem(plan, *form, basis), sink);
    return;
  }
  if (!backend.is_reference()) {
    differential_frames_device(backend.device, backend.precision, plan, state, options, sink, &r.stats);
    return;
  }
  // The reference: K factored once, every block of frames back-substituted.
  const DifferentialReference reference(plan);
  reference_blocks(
      static_cast<int>(state.rows()), plan.n_vertices, plan.dim,
      [&](int first, int count) { return reference.frames(state, first, count); }, sink);
}

}  // namespace morphcl
