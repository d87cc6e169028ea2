// Differential frames on a device: every frame's Poisson system in one block for the batched PCG.
#include <morphcl/solvers/batched_pcg.hpp>
#include <morphcl/solvers/reorder.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <optional>
#include <type_traits>
#include <utility>

#include "methods/frame_solve.hpp"
#include "morphcl/check.hpp"
#include "morphcl/methods/differential.hpp"
#include "morphcl/parallel_rows.hpp"
#include "morphcl/solvers/frame_order.hpp"
#include "morphcl/solvers/refinement.hpp"
#include "morphcl/runtime/pcg_device.hpp"
#include "runtime/device_uploads.hpp"
#include "runtime/pcg_buffer.hpp"

namespace morphcl {

namespace {

// The PCG's options for a differential solve.
PcgOptions pcg_options(const DifferentialPlan& plan, const DifferentialSolveOptions& solve) {
  PcgOptions options;
  options.tolerance = solve.tolerance;
  options.max_iterations = solve.max_iterations > 0 ? solve.max_iterations : std::max(1000, 4 * plan.n_free());
  // CG's residual norm is not monotone: on large meshes it plateaus for hundreds of iterations on its way down
  // (seen at 163k vertices in double), so only a window of several times the expected count calls it stagnant.
  options.stagnation_window = std::max(200, static_cast<int>(8 * std::sqrt(static_cast<double>(plan.n_free()))));
  return options;
}

// The outcome of the solve of frames `which` (columns f * dim + c): an error for a column that stopped short (unless
// allowed), and the statistics.
void account(const PcgResult& result, const DifferentialPlan& plan, const std::vector<int>& which,
             const DifferentialSolveOptions& solve, DifferentialSolveStats& stats, int& iterations) {
  const int dim = plan.dim;
  const bool allow_unconverged = solve.allow_unconverged;
  for (std::size_t j = 0; j < result.columns.size(); ++j) {
    const auto& c = result.columns[j];
    const bool short_of_tolerance = c.status == PcgStatus::stagnated || c.status == PcgStatus::max_iterations;
    if (short_of_tolerance && allow_unconverged) {
      // Finite, just not as close as asked: kept, and the frame named in the statistics.
      const int frame = which[j / dim];
      if (std::find(stats.unconverged.begin(), stats.unconverged.end(), frame) == stats.unconverged.end())
        stats.unconverged.push_back(frame);
    } else if (c.status != PcgStatus::converged && c.status != PcgStatus::zero_rhs) {
      throw Error(Exit::software, "the differential solve of frame " + std::to_string(which[j / dim] + 1) +
                                      ", coordinate " + std::string(1, "xyz"[j % dim]) + " stopped: " +
                                      to_string(c.status) + (c.reason.empty() ? "" : " (" + c.reason + ")") +
                                      (short_of_tolerance ? "; --allow-unconverged keeps such frames" : ""));
    }
    stats.worst_residual = std::max(stats.worst_residual, c.relative_residual);
  }
  stats.columns += static_cast<int>(result.columns.size());
  stats.products += result.spmm_count;
  stats.column_iterations += result.spmm_columns;
  iterations = result.iterations;
}

}  // namespace

int differential_block_frames(const Device& device, Precision precision, const DifferentialPlan& plan) {
  // A block's frames are kept whole on the device (the solved frames the passes start from, #free by dim each) and
  // on the host (the frames handed to the sink); the solver's own blocks are a pass's, at most kPassFrames frames.
  // Five frames' worth per frame of a quarter of the device's memory (at most 2 GiB) bounds the block, which keeps
  // the host's frames of a long run near a gigabyte, and no buffer passes the device's allocation limit.
  const std::size_t real = precision == Precision::f64 ? sizeof(double) : sizeof(float);
  const std::size_t per_frame = std::max<std::size_t>(1, static_cast<std::size_t>(plan.n_free()) *
                                                             static_cast<std::size_t>(plan.dim) * real);
  const std::size_t budget = std::min<std::size_t>(device.info().global_mem_bytes / 4, std::size_t(2) << 30);
  const std::size_t by_total = budget / (5 * per_frame);
  const std::size_t by_buffer = device.info().max_alloc_bytes / per_frame;
  return static_cast<int>(std::clamp<std::size_t>(std::min(by_total, by_buffer), 1, 1 << 20));
}

namespace {

using HostBlock = OpenclPcgBackend::HostBlock;

// The most frames a pass solves at once: 48 columns of three coordinates, whole 16-wide vectors. On the level-7 wave
// (163 842 vertices, 64 frames, bisection) passes of at most 16 frames took 1.63-2.47 s (median 2.26) against
// 2.53 for passes of up to 31 and 2.40 for 32; at level 6, 0.398 s against 0.413 and 0.408 (11: 0.433): the PCG
// costs about as much per column at 48 columns as at 96, and the narrower blocks touch half the memory.
constexpr int kPassFrames = 16;

// The device's numbering of the free vertices: row r of the solved system is free vertex order[r] (reverse
// Cuthill–McKee, so that a row's neighbours are nearby rows and the product reads them from cache: 2.4x per
// product at 163k vertices on PoCL), and the pieces of the Dirichlet right-hand side in that numbering.
struct Renumbered {
  std::vector<int> vertex;  // #free: the mesh vertex of row r
  std::vector<int> row_of;  // #V: the row of mesh vertex i, -1 for an anchor
  Eigen::SparseMatrix<double, Eigen::RowMajor> K, K_fa;
};

Renumbered renumber(const DifferentialPlan& plan) {
  Renumbered r;
  const std::vector<int> order = reverse_cuthill_mckee(plan.K);
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> to_new(plan.n_free());
  for (int k = 0; k < plan.n_free(); ++k) to_new.indices()(order[static_cast<std::size_t>(k)]) = k;
  r.K = plan.K.twistedBy(to_new);
  if (plan.solve == Solve::dirichlet) r.K_fa = to_new * plan.K_fa;
  for (const int k : order) r.vertex.push_back(plan.free[static_cast<std::size_t>(k)]);
  r.row_of.assign(static_cast<std::size_t>(plan.n_vertices), -1);
  for (std::size_t k = 0; k < r.vertex.size(); ++k)
    r.row_of[static_cast<std::size_t>(r.vertex[k])] = static_cast<int>(k);
  return r;
}

// body(begin, end) for tiles of kTile consecutive mesh vertices, on the host's threads. A body loops over a pass's
// frames outside and the tile's vertices inside: the rows of the tile's vertices in the pass's blocks (a few hundred
// bytes each) and their plan data stay in cache from frame to frame, and the frames are read and written a few
// streams at a time. (Looping over the frames inside, every frame's stream at once, took 2-4x as long at 163 842
// vertices.)
constexpr Eigen::Index kTile = 256;
template <class F>
void for_vertex_tiles(const DifferentialPlan& plan, Eigen::Index columns, const F& body) {
  parallel_rows(plan.n_vertices, columns, host_threads(), [&](Eigen::Index begin, Eigen::Index end, int) {
    for (Eigen::Index at = begin; at < end; at += kTile) body(at, std::min(end, at + kTile));
  });
}

// The anchors among the mesh vertices [begin, end) on their linear paths in the run's frame f, into `frame` (#V by
// dim): the vertices without a row of the system (a Dirichlet system's anchors; every vertex when nothing is free,
// and nothing was renumbered).
void place_anchors(const DifferentialPlan& plan, const Renumbered& rn, const Eigen::MatrixXd& state, int f,
                   Eigen::Index begin, Eigen::Index end, double* frame) {
  const int dim = plan.dim;
  for (Eigen::Index i = begin; i < end; ++i) {
    if (!rn.row_of.empty() && rn.row_of[static_cast<std::size_t>(i)] >= 0) continue;
    const double t = state(f, i);
    for (int c = 0; c < dim; ++c) frame[i * dim + c] = (1 - t) * plan.V0(i, c) + t * plan.V1(i, c);
  }
}

// Column k * dim + c of a pass holds coordinate c of frame which[k]. Fills row r of B (the right-hand sides) and
// of L (the frames' linear blends at the free vertices), both #free by which.size() * dim, in the renumbered rows,
// straight from the state: the same sums as differential_rhs and linear_warm_start, without a #V by dim temporary
// per frame. Then calls then(begin, end) for each tile of vertices, while the tile's rows are in cache.
template <class Then>
void fill_rows(const DifferentialPlan& plan, const Renumbered& rn, const Eigen::MatrixXd& state,
               const std::vector<int>& which, Eigen::Ref<HostBlock> B, Eigen::Ref<HostBlock> L, const Then& then) {
  const int dim = plan.dim, n_free = plan.n_free();
  if (plan.solve == Solve::least_squares) {
    // Every vertex is free and the right-hand side is L^T delta + w^2 P^T a: the plan's own functions.
    for (std::size_t k = 0; k < which.size(); ++k) {
      const Eigen::MatrixXd rhs = differential_rhs(plan, state, which[k]);
      const Eigen::MatrixXd lin = linear_warm_start(plan, state, which[k]);
      for (int r = 0; r < n_free; ++r)
        for (int c = 0; c < dim; ++c) {
          const int k_free = rn.vertex[static_cast<std::size_t>(r)];  // free == every vertex, in order
          B(r, static_cast<Eigen::Index>(k) * dim + c) = rhs(k_free, c);
          L(r, static_cast<Eigen::Index>(k) * dim + c) = lin(k_free, c);
        }
    }
    for_vertex_tiles(plan, B.cols(), then);
    return;
  }
  for_vertex_tiles(plan, B.cols(), [&](Eigen::Index begin, Eigen::Index end) {
    for (std::size_t k = 0; k < which.size(); ++k) {
      const int f = which[k];
      const auto col = static_cast<Eigen::Index>(k) * dim;
      for (Eigen::Index i = begin; i < end; ++i) {
        const int r = rn.row_of[static_cast<std::size_t>(i)];
        if (r < 0) continue;
        const double t = state(f, i), d = plan.degree(i);
        for (int c = 0; c < dim; ++c) {
          B(r, col + c) = d * (plan.delta0(i, c) + (plan.delta1(i, c) - plan.delta0(i, c)) * t);
          L(r, col + c) = (1 - t) * plan.V0(i, c) + t * plan.V1(i, c);
        }
      }
    }
    for (Eigen::Index i = begin; i < end; ++i) {
      const int r = rn.row_of[static_cast<std::size_t>(i)];
      if (r < 0) continue;
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(rn.K_fa, r); it; ++it) {
        const int a = plan.anchors[static_cast<std::size_t>(it.col())];
        for (std::size_t k = 0; k < which.size(); ++k) {
          const double t = state(which[k], a);
          for (int c = 0; c < dim; ++c)
            B(r, static_cast<Eigen::Index>(k) * dim + c) -=
                it.value() * ((1 - t) * plan.V0(a, c) + t * plan.V1(a, c));
        }
      }
    }
    then(begin, end);
  });
}

// The passes of a Dirichlet system on the device (kernels/differential.cl): each pass's right-hand sides and starts
// are assembled in the solver's own blocks, in its precision, and its solutions kept in a block of the block's
// frames on the device, which the later passes' starts read and which goes to the host once, at the block's end. No
// host block of the pass and no conversion per pass: on the host the same sums took about 0.25 s of a 1.2 s run at
// 163 842 vertices.
class DevicePasses {
 public:
  using Sources = std::vector<std::pair<int, double>>;  // (frame of the block, weight)

  DevicePasses(const Device& device, FrameSolver& solver, const DifferentialPlan& plan, const Renumbered& rn,
               int max_frames)
      : device_(device),
        solver_(solver),
        plan_(plan),
        rn_(rn),
        precision_(solver.backend().precision()),
        up_(device, precision_, "differential") {
    const int dim = plan.dim, n = plan.n_free();
    if (dim < 2 || dim > 3) throw Error(Exit::software, "differential: the device passes take 2 or 3 coordinates");
    // Enough slabs for every core several times over, at least 16 rows each.
    const auto wanted = static_cast<std::size_t>(16) * std::max(1u, device.info().compute_units);
    items_ = std::max<std::size_t>(1, std::min(wanted, (static_cast<std::size_t>(n) + 15) / 16));
    rows_per_item_ = static_cast<int>((static_cast<std::size_t>(n) + items_ - 1) / items_);
    items_ = (static_cast<std::size_t>(n) + static_cast<std::size_t>(rows_per_item_) - 1) /
             static_cast<std::size_t>(std::max(1, rows_per_item_));
    std::vector<double> coef(static_cast<std::size_t>(n) * 4 * dim);
    for (int r = 0; r < n; ++r) {
      const int i = rn.vertex[static_cast<std::size_t>(r)];
      double* c = coef.data() + static_cast<std::size_t>(r) * 4 * dim;
      for (int j = 0; j < dim; ++j) {
        c[j] = plan.degree(i) * plan.delta0(i, j);
        c[dim + j] = plan.degree(i) * (plan.delta1(i, j) - plan.delta0(i, j));
        c[2 * dim + j] = plan.V0(i, j);
        c[3 * dim + j] = plan.V1(i, j) - plan.V0(i, j);
      }
    }
    std::vector<int> fa_ptr(static_cast<std::size_t>(n) + 1, 0), fa_anchor;
    std::vector<double> fa_value, anchor;
    for (int r = 0; r < n; ++r) {
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(rn.K_fa, r); it; ++it) {
        fa_anchor.push_back(static_cast<int>(it.col()));
        fa_value.push_back(it.value());
      }
      fa_ptr[static_cast<std::size_t>(r) + 1] = static_cast<int>(fa_anchor.size());
    }
    for (const int a : plan.anchors)
      for (int part = 0; part < 2; ++part)
        for (int j = 0; j < dim; ++j) anchor.push_back(part == 0 ? plan.V0(a, j) : plan.V1(a, j) - plan.V0(a, j));
    with_cl_errors("preparing the differential kernels on " + device.info().name, [&] {
      const cl::Program& program = device.impl().program("differential.cl", precision_);
      pass_kernel_ = cl::Kernel(program, "differential_pass");
      keep_kernel_ = cl::Kernel(program, "differential_keep");
    });
    coef_ = up_.reals(coef);
    fa_ptr_ = up_.ints(fa_ptr);
    fa_anchor_ = up_.ints(fa_anchor);
    fa_value_ = up_.reals(fa_value);
    anchor_ = up_.reals(anchor);
    solved_ = up_.scratch(static_cast<std::size_t>(n) * static_cast<std::size_t>(max_frames) * dim);
  }

  /// The transition states of the block's frames [first, first + count) of the run.
  void begin_block(const Eigen::MatrixXd& state, int first, int count) {
    const int n = plan_.n_free();
    state_of_ = &state;
    first_ = first;
    const auto n_anchors = static_cast<int>(plan_.anchors.size());
    count_ = count;
    // Row r's states straight into the mapped buffer, converted, on the host's threads.
    const std::size_t values = static_cast<std::size_t>(n) * static_cast<std::size_t>(count);
    if (values > state_values_) {
      state_ = up_.scratch(values);
      state_values_ = values;
    }
    const auto rows_into = [&](auto* to) {
      using To = std::remove_pointer_t<decltype(to)>;
      parallel_rows(n, count, host_threads(), [&](Eigen::Index begin, Eigen::Index end, int) {
        for (Eigen::Index r = begin; r < end; ++r) {
          const int i = rn_.vertex[static_cast<std::size_t>(r)];
          for (int f = 0; f < count; ++f)
            to[static_cast<std::size_t>(r) * count + f] = static_cast<To>(state(first + f, i));
        }
      });
    };
    with_cl_errors("uploading the differential states to " + device_.info().name, [&] {
      auto& queue = device_.impl().queue;
      void* mapped =
          queue.enqueueMapBuffer(state_->buffer, CL_TRUE, CL_MAP_WRITE_INVALIDATE_REGION, 0, values * real_size());
      if (precision_ == Precision::f64)
        rows_into(static_cast<double*>(mapped));
      else
        rows_into(static_cast<float*>(mapped));
      queue.enqueueUnmapMemObject(state_->buffer, mapped);
      queue.finish();
    });
    std::vector<double> anchors(static_cast<std::size_t>(count) * n_anchors);
    for (int f = 0; f < count; ++f)
      for (int a = 0; a < n_anchors; ++a)
        anchors[static_cast<std::size_t>(f) * n_anchors + a] =
            state(first + f, plan_.anchors[static_cast<std::size_t>(a)]);
    anchor_state_ = up_.reals(anchors);
  }

  /// Solves the block's frames `which` from zero (zero_start) or from their linear blends plus the departures
  /// sources[k] of solved frames; their solutions join the solved ones.
  /// With B_host and X_host, the pass's right-hand sides and solutions go to the host too (for a check in double).
  PcgResult pass(const std::vector<int>& which, const std::vector<Sources>& sources, bool zero_start,
                 const PcgOptions& options, Eigen::Ref<HostBlock>* B_host = nullptr,
                 Eigen::Ref<HostBlock>* X_host = nullptr) {
    const int dim = plan_.dim, n = plan_.n_free();
    const auto n_pass = static_cast<int>(which.size());
    const auto m = static_cast<Eigen::Index>(n_pass) * dim;
    std::vector<int> src(2 * which.size(), -1);
    std::vector<double> weights(2 * which.size(), 0.0);
    for (std::size_t k = 0; k < sources.size(); ++k)
      for (std::size_t s = 0; s < std::min<std::size_t>(2, sources[k].size()); ++s) {
        src[2 * k + s] = sources[k][s].first;
        weights[2 * k + s] = sources[k][s].second;
      }
    const cl::Buffer frames = up_.ints(which), src_buffer = up_.ints(src), weight_buffer = up_.reals(weights);
    OpenclPcgBackend& backend = solver_.backend();
    auto B = backend.scratch_block(n, m), X = backend.scratch_block(n, m);
    const int pitch = static_cast<int>(B.pitch), solved_pitch = count_ * dim;
    const auto n_anchors = static_cast<int>(plan_.anchors.size());
    launch(pass_kernel_, "differential_pass", [&](cl::Kernel& k) {
      cl_uint a = 0;
      for (const int v : {n, rows_per_item_, n_pass, dim, count_, n_anchors, pitch, solved_pitch, zero_start ? 1 : 0})
        k.setArg(a++, v);
      for (const cl::Buffer* b : std::initializer_list<const cl::Buffer*>{
               &frames, &src_buffer, &weight_buffer, &coef_, &state_->buffer, &fa_ptr_, &fa_anchor_, &fa_value_,
               &anchor_, &anchor_state_, &solved_->buffer})
        k.setArg(a++, *b);
      k.setArg(a++, device_buffer(B));
      k.setArg(a++, device_buffer(X));
    });
    const PcgResult result = solver_.solve(B, X, options);
    launch(keep_kernel_, "differential_keep", [&](cl::Kernel& k) {
      cl_uint a = 0;
      for (const int v : {n, rows_per_item_, n_pass, dim, pitch, solved_pitch}) k.setArg(a++, v);
      k.setArg(a++, frames);
      k.setArg(a++, device_buffer(X));
      k.setArg(a++, solved_->buffer);
    });
    if (B_host) backend.download_into(B, *B_host);
    if (X_host) backend.download_into(X, *X_host);
    return result;
  }

  /// The device time of the passes' kernels so far (they have finished: read_frames waits for them).
  double kernel_seconds() {
    for (const cl::Event& event : events_) seconds_ += event_seconds(event);
    events_.clear();
    return seconds_;
  }

  /// The block's frames into out (count frames of #V by dim, mesh order): the solved ones at the free vertices, and
  /// the anchors on their paths.
  void read_frames(double* out) {
    const int dim = plan_.dim;
    const std::size_t per_frame = static_cast<std::size_t>(plan_.n_vertices) * static_cast<std::size_t>(dim);
    const std::size_t solved_pitch = static_cast<std::size_t>(count_) * static_cast<std::size_t>(dim);
    const std::size_t values = static_cast<std::size_t>(plan_.n_free()) * solved_pitch;
    if (values == 0) return;
    const auto place = [&](const auto* solved) {
      for_vertex_tiles(plan_, count_ * dim, [&](Eigen::Index begin, Eigen::Index end) {
        for (int f = 0; f < count_; ++f) {
          double* frame = out + per_frame * static_cast<std::size_t>(f);
          for (Eigen::Index i = begin; i < end; ++i) {
            const int r = rn_.row_of[static_cast<std::size_t>(i)];
            if (r < 0) continue;  // an anchor, placed below
            const auto* row = solved + static_cast<std::size_t>(r) * solved_pitch + static_cast<std::size_t>(f) * dim;
            for (int c = 0; c < dim; ++c) frame[i * dim + c] = static_cast<double>(row[c]);
          }
          place_anchors(plan_, rn_, *state_of_, first_ + f, begin, end, frame);
        }
      });
    };
    with_cl_errors("reading the differential frames from " + device_.info().name, [&] {
      auto& queue = device_.impl().queue;
      void* mapped = queue.enqueueMapBuffer(solved_->buffer, CL_TRUE, CL_MAP_READ, 0, values * real_size());
      if (precision_ == Precision::f64)
        place(static_cast<const double*>(mapped));
      else
        place(static_cast<const float*>(mapped));
      queue.enqueueUnmapMemObject(solved_->buffer, mapped);
      queue.finish();
    });
  }

 private:
  std::size_t real_size() const { return up_.real_size(); }
  // A work-item per slab of rows_per_item_ rows, one per work-group: each runs its rows as written. (Work-items of a
  // row each, in groups of 64, let PoCL vectorise across rows, and each vector's stores then went to 64 rows.)
  template <class SetArgs>
  void launch(cl::Kernel& kernel, const char* name, const SetArgs& set_args) {
    if (items_ == 0) return;
    with_cl_errors(std::string("running ") + name + " on " + device_.info().name, [&] {
      set_args(kernel);
      cl::Event event;
      device_.impl().queue.enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange(items_), cl::NDRange(1), nullptr,
                                                &event);
      events_.push_back(std::move(event));
    });
  }

  Device device_;
  FrameSolver& solver_;
  const DifferentialPlan& plan_;
  const Renumbered& rn_;
  Precision precision_;
  DeviceUploads up_;
  cl::Kernel pass_kernel_, keep_kernel_;
  cl::Buffer coef_, fa_ptr_, fa_anchor_, fa_value_, anchor_, anchor_state_;
  std::shared_ptr<PooledBuffer> state_, solved_;  // the block's states and solved frames, from the device's pool
  int count_ = 0, first_ = 0;        // the block's frames
  const Eigen::MatrixXd* state_of_ = nullptr;  // the run's transition states
  std::size_t state_values_ = 0;  // state_'s size
  std::size_t items_ = 0;         // the kernels' work-items
  int rows_per_item_ = 1;
  std::vector<cl::Event> events_;  // the kernels launched since kernel_seconds last summed them
  double seconds_ = 0;
};

}  // namespace

void differential_frames_device(const Device& device, Precision precision, const DifferentialPlan& plan,
                                const Eigen::MatrixXd& state, double tolerance, const FrameSink& sink,
                                DifferentialSolveStats* stats, WarmStart warm_start, int max_block_frames) {
  DifferentialSolveOptions options;
  options.tolerance = tolerance;
  options.warm_start = warm_start;
  options.max_block_frames = max_block_frames;
  differential_frames_device(device, precision, plan, state, options, sink, stats);
}

namespace {

// Thrown by solve_frames when a float run's first pass is true only to `residual`: float's rounding floor.
struct FloatFloor {
  double residual;
};

// The relative residual that rounding frames to float leaves on its own: ||K (fl(L) - L)|| / ||b|| for every
// column of a few frames (the first, the middle and the last), their linear blends L at the free vertices and
// their right-hand sides b; the largest. A float solve stores its solution x in float, so its true residual,
// K (x* - x) for the exact x*, is of this size or more (x* and the blend differ, but not by orders of magnitude;
// the tests hold it at 0.37-1 times the exact frames' rounded): past kTrueResidualMargin times the tolerance, the
// first pass's check would refuse float whatever its iterations (float's true residual stopped 4.8 to 37 times
// above this, measured: PERFORMANCE.md). One product with K in double.
double float_rounding_floor(const DifferentialPlan& plan, const Renumbered& rn, const Eigen::MatrixXd& state) {
  const int n_frames = static_cast<int>(state.rows());
  std::vector<int> probe{0};
  if (n_frames > 2) probe.push_back(n_frames / 2);
  if (n_frames > 1) probe.push_back(n_frames - 1);
  const Eigen::Index rows = plan.n_free(), m = static_cast<Eigen::Index>(probe.size()) * plan.dim;
  RowBlock B(rows, m), D(rows, m);
  fill_rows(plan, rn, state, probe, B, D, [](Eigen::Index, Eigen::Index) {});
  const std::vector<double> b = column_norms(B);
  for (Eigen::Index k = 0; k < D.size(); ++k) {
    double& v = D.data()[k];
    v = static_cast<double>(static_cast<float>(v)) - v;
  }
  // R = 0 - K D: B, its norms taken, is the zero right-hand side.
  B.setZero();
  RowBlock R(rows, m);
  const std::vector<double> r = residual_into(rn.K, B, D, R);
  double worst = 0;
  for (std::size_t j = 0; j < r.size(); ++j)
    if (b[j] > 0) worst = std::max(worst, r[j] / b[j]);
  return worst;
}

// The frames of differential_frames_device in `precision`, in the numbering `rn` (renumber(plan), made by the caller
// in `renumber_seconds`, which count as setup; shared by a float attempt and the double run after it).
// check_float: the first pass's true residual is formed in double on the host (st.checked_residual), and FloatFloor
// thrown, before any frame reaches the sink, where it is past kTrueResidualMargin times the tolerance.
void solve_frames(const Device& device, Precision precision, const DifferentialPlan& plan, const Renumbered& rn,
                  double renumber_seconds, const Eigen::MatrixXd& state, const DifferentialSolveOptions& solve,
                  const FrameSink& sink, DifferentialSolveStats& st, bool check_float) {
  const WarmStart warm_start = solve.warm_start;
  const int max_block_frames = solve.max_block_frames;
  const int n_frames = static_cast<int>(state.rows());
  const int dim = plan.dim, n_free = plan.n_free();
  const std::size_t per_frame = static_cast<std::size_t>(plan.n_vertices) * static_cast<std::size_t>(dim);
  const int block = max_block_frames > 0 ? max_block_frames : differential_block_frames(device, precision, plan);
  std::optional<FrameSolver> solver;
  const auto setup_start = std::chrono::steady_clock::now();
  if (n_free > 0) {
    solver.emplace(device, precision, rn.K, solve.preconditioner,
                   warm_start == WarmStart::projection ? projection_capacity(n_frames, dim) : 0);
    st.solver = solver->describe();
  }
  // Dirichlet systems without projection assemble and keep their frames on the device.
  std::optional<DevicePasses> on_device;
  if (n_free > 0 && plan.solve == Solve::dirichlet && warm_start != WarmStart::projection)
    on_device.emplace(device, *solver, plan, rn, std::min(block, n_frames));
  st.setup_seconds =
      renumber_seconds + std::chrono::duration<double>(std::chrono::steady_clock::now() - setup_start).count();
  // The block's frames, handed to the sink, and the passes' blocks: uninitialised (every value is written before it
  // is read), reused by every block and pass; on a CPU device in the device's pool, which keeps them for the next
  // run (the frames alone 250 MB, 61 000 pages, at 163 842 vertices and 64 frames).
  Space out_space(device), b_space(device), x_space(device), r_space(device);
  // The float check of the first pass (see FloatFloor): its true residuals in double.
  bool checked = !check_float;
  const auto check_pass = [&](const Eigen::Ref<const HostBlock>& B, const Eigen::Ref<const HostBlock>& X) {
    checked = true;
    Space::BlockMap R = r_space.block(B.rows(), B.cols());
    const std::vector<double> r = residual_into(rn.K, B, X, R), b = column_norms(B);
    for (std::size_t j = 0; j < r.size(); ++j)
      if (b[j] > 0) st.checked_residual = std::max(st.checked_residual, r[j] / b[j]);
    if (st.checked_residual > kTrueResidualMargin * solve.tolerance && device.info().fp64)
      throw FloatFloor{st.checked_residual};
  };
  int reserved = 0;  // the widest pass the device's blocks are readied for
  for (int first = 0; first < n_frames; first += block) {
    const int count = std::min(block, n_frames - first);
    double* const out = out_space.values(per_frame * static_cast<std::size_t>(count));
    // Each pass writes its frames' free vertices; the anchors go on their linear paths at the block's end, in the
    // same sweep as the frames' read-back on the device (the first touch of the frames' pages, on every thread).
    if (on_device) on_device->begin_block(state, first, count);
    // Solves frames `which`; a frame starts from zero, its linear blend, or its linear blend plus the weighted
    // departures of solved frames from theirs (`from`: per frame, the (frame, weight) pairs).
    using Sources = std::vector<std::pair<int, double>>;
    bool learn_after = true;  // projection: whether frames solved after this pass will use its solutions
    const auto pass = [&](const std::vector<int>& which, const std::function<Sources(int)>& from, int& iterations) {
      if (which.empty() || n_free == 0) return;
      ++st.passes;
      st.widest_pass = std::max(st.widest_pass, static_cast<int>(which.size()));
      const auto m = static_cast<Eigen::Index>(which.size()) * dim;
      std::vector<Sources> sources;
      if (from)
        for (const int f : which) sources.push_back(from(f));
      if (on_device) {
        std::vector<int> in_block(which);
        for (int& f : in_block) f -= first;
        for (Sources& frame_sources : sources)
          for (auto& source : frame_sources) source.first -= first;
        int pass_iterations = 0;
        // The pass to check comes to the host too.
        std::optional<Eigen::Ref<HostBlock>> B, X;
        if (!checked) {
          B.emplace(b_space.block(n_free, m));
          X.emplace(x_space.block(n_free, m));
        }
        account(on_device->pass(in_block, sources, warm_start == WarmStart::zero, pcg_options(plan, solve),
                                B ? &*B : nullptr, X ? &*X : nullptr),
                plan, which, solve, st, pass_iterations);
        if (B) check_pass(*B, *X);
        iterations = std::max(iterations, pass_iterations);
        return;
      }
      Space::BlockMap B = b_space.block(n_free, m), X0 = x_space.block(n_free, m);
      // X0 += w (solved frame g - linear blend of g), from the frames already in `out`, as the rows are filled.
      fill_rows(plan, rn, state, which, B, X0, [&](Eigen::Index begin, Eigen::Index end) {
        for (std::size_t k = 0; k < sources.size(); ++k)
          for (const auto& [g, w] : sources[k]) {
            const double* solved = out + per_frame * static_cast<std::size_t>(g - first);
            for (Eigen::Index i = begin; i < end; ++i) {
              const int r = rn.row_of[static_cast<std::size_t>(i)];
              if (r < 0) continue;
              const double t = state(g, i);
              for (int c = 0; c < dim; ++c)
                X0(r, static_cast<Eigen::Index>(k) * dim + c) +=
                    w * (solved[i * dim + c] - ((1 - t) * plan.V0(i, c) + t * plan.V1(i, c)));
            }
          }
      });
      if (warm_start == WarmStart::zero) X0.setZero();
      if (warm_start == WarmStart::projection) solver->start(B, X0);
      int pass_iterations = 0;
      account(solver->solve(B, X0, pcg_options(plan, solve)), plan, which, solve, st, pass_iterations);
      if (!checked) check_pass(B, X0);
      // The run's last frame needs no basis after it.
      if (warm_start == WarmStart::projection && learn_after) solver->learn(X0);
      iterations = std::max(iterations, pass_iterations);
      for_vertex_tiles(plan, m, [&](Eigen::Index begin, Eigen::Index end) {
        for (std::size_t k = 0; k < which.size(); ++k) {
          double* frame = out + per_frame * static_cast<std::size_t>(which[k] - first);
          for (Eigen::Index i = begin; i < end; ++i) {
            const int r = rn.row_of[static_cast<std::size_t>(i)];
            if (r >= 0)
              for (int c = 0; c < dim; ++c) frame[i * dim + c] = X0(r, static_cast<Eigen::Index>(k) * dim + c);
          }
        }
      });
    };
    // The passes, each a list of frames and where its frames start from, decided before any is solved, so that
    // the device memory of the widest is readied once.
    struct Pass {
      std::vector<int> frames;
      bool from_neighbours = false;  // frames between solved ones: from their departures (else cold, or projected)
      bool first = true;             // the iterations go to st.iterations (else st.second_pass_iterations)
      bool learn = true;             // projection: later frames start from this pass's solutions
    };
    std::vector<Pass> passes;
    if (warm_start == WarmStart::projection) {
      // The first and last frame, then halfway between solved ones: each pass from the frames solved before it.
      // Only the run's very first pass starts cold; every later one, in later blocks too, projects.
      for (const FramePass& p : bisection_schedule(first, count, n_frames))
        passes.push_back({p.frames, false, p.first_of_run, p.more_follow});
    } else if (warm_start == WarmStart::neighbours && count >= 3) {
      // Every other frame (and the block's last) first; each frame between two solved ones starts from its
      // linear blend plus the mean of its neighbours' departures from theirs.
      Pass even, odd{{}, true, false};
      for (int f = first; f < first + count; ++f)
        ((f - first) % 2 == 0 || f == first + count - 1 ? even : odd).frames.push_back(f);
      passes = {even, odd};
    } else if (warm_start == WarmStart::bisection && count >= 3) {
      // Frames every `stride` apart (and the block's last) first, from their linear blends; then, halving the
      // stride, each new frame from its linear blend plus its solved neighbours' departures, weighted by distance.
      int stride = 1;
      while (stride * 16 <= count) stride *= 2;
      std::vector<char> planned(static_cast<std::size_t>(count), 0);
      Pass coarse;
      for (int k = 0; k < count; k += stride) coarse.frames.push_back(first + k);
      if (coarse.frames.back() != first + count - 1) coarse.frames.push_back(first + count - 1);
      for (const int f : coarse.frames) planned[static_cast<std::size_t>(f - first)] = 1;
      passes.push_back(coarse);
      for (stride /= 2; stride >= 1; stride /= 2) {
        Pass level{{}, true, false};
        for (int k = stride; k < count; k += 2 * stride)
          if (!planned[static_cast<std::size_t>(k)]) level.frames.push_back(first + k);
        for (const int f : level.frames) planned[static_cast<std::size_t>(f - first)] = 1;
        passes.push_back(level);
      }
    } else {
      Pass all;
      for (int f = first; f < first + count; ++f) all.frames.push_back(f);
      passes.push_back(all);
    }
    // Wide passes cut into passes of at most kPassFrames frames (their starts are the same: the frames of one
    // level of the order lie between solved ones, not beside each other; with projection a later part starts
    // from the earlier parts' solutions too), so that the host's and the device's blocks stay small.
    std::vector<Pass> cut;
    for (const Pass& p : passes)
      for (std::size_t at = 0; at < p.frames.size(); at += static_cast<std::size_t>(kPassFrames)) {
        const std::size_t end = std::min(p.frames.size(), at + static_cast<std::size_t>(kPassFrames));
        Pass part = p;
        part.frames.assign(p.frames.begin() + static_cast<std::ptrdiff_t>(at),
                           p.frames.begin() + static_cast<std::ptrdiff_t>(end));
        part.learn = p.learn || end < p.frames.size();
        cut.push_back(std::move(part));
      }
    passes = std::move(cut);
    // The device's blocks for the widest pass, once (fresh memory costs its page faults, about 1 us a page, at
    // every allocation).
    int widest = 0;
    for (const Pass& p : passes) widest = std::max(widest, static_cast<int>(p.frames.size()) * dim);
    if (solver && widest > reserved) {
      solver->reserve(widest);
      reserved = widest;
    }
    std::vector<char> done(static_cast<std::size_t>(count), 0);
    const auto from_neighbours = [&](int f) {
      int below = f - first, above = f - first;
      while (below > 0 && !done[static_cast<std::size_t>(below)]) --below;
      while (above < count - 1 && !done[static_cast<std::size_t>(above)]) ++above;
      const double w = static_cast<double>(f - first - below) / (above - below);
      return Sources{{first + below, 1 - w}, {first + above, w}};
    };
    for (const Pass& p : passes) {
      learn_after = p.learn;
      pass(p.frames, p.from_neighbours ? std::function<Sources(int)>(from_neighbours) : nullptr,
           p.first ? st.iterations : st.second_pass_iterations);
      for (const int f : p.frames) done[static_cast<std::size_t>(f - first)] = 1;
    }
    if (on_device) {
      on_device->read_frames(out);
      st.rhs_seconds = on_device->kernel_seconds();
    }
    else if (plan.solve == Solve::dirichlet)
      for_vertex_tiles(plan, count * dim, [&](Eigen::Index begin, Eigen::Index end) {
        for (int f = 0; f < count; ++f)
          place_anchors(plan, rn, state, first + f, begin, end, out + per_frame * static_cast<std::size_t>(f));
      });
    st.basis = solver ? solver->basis_size() : 0;
    FrameBlock b;
    b.first_frame = first;
    b.n_frames = count;
    b.n_vertices = plan.n_vertices;
    b.dim = dim;
    b.f64 = out;
    sink(b);
  }
}

}  // namespace

void differential_frames_device(const Device& device, Precision precision, const DifferentialPlan& plan,
                                const Eigen::MatrixXd& state, const DifferentialSolveOptions& solve,
                                const FrameSink& sink, DifferentialSolveStats* stats) {
  DifferentialSolveStats local;
  DifferentialSolveStats& st = stats ? *stats : local;
  st = DifferentialSolveStats{};
  const auto renumber_start = std::chrono::steady_clock::now();
  // Made in place: assigning it would copy its matrices (Eigen 3.4's sparse matrices cannot be moved).
  const Renumbered rn = plan.n_free() > 0 ? renumber(plan) : Renumbered{};
  const double renumber_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - renumber_start).count();
  if (precision != Precision::f32 || plan.n_free() == 0) {
    solve_frames(device, precision, plan, rn, renumber_seconds, state, solve, sink, st, false);
    return;
  }
  // Where rounding alone leaves float past the first pass's margin, no float solve is tried.
  const double rounding_floor = device.info().fp64 ? float_rounding_floor(plan, rn, state) : 0.0;
  if (rounding_floor > kTrueResidualMargin * solve.tolerance) {
    solve_frames(device, Precision::f64, plan, rn, renumber_seconds, state, solve, sink, st, false);
    st.rounding_floor = rounding_floor;
    st.solved_in_double = true;
    return;
  }
  // Float's recurrence can report the tolerance where the true residual stopped far above it (README, the
  // differential method): where the first pass shows that, and the device has fp64, the run goes again in double
  // (measured side by side, double beat every float refinement on a CPU device: PERFORMANCE.md).
  try {
    solve_frames(device, precision, plan, rn, renumber_seconds, state, solve, sink, st, true);
    st.rounding_floor = rounding_floor;
  } catch (const FloatFloor& floor) {
    st = DifferentialSolveStats{};
    // The float attempt's blocks, back in the device's pool, are half the size the double run's take: given back
    // rather than held beside them (the one-anchor tube's peak RSS: 373 MiB instead of 419).
    device.release_kept_buffers();
    solve_frames(device, Precision::f64, plan, rn, renumber_seconds, state, solve, sink, st, false);
    st.rounding_floor = rounding_floor;
    st.checked_residual = floor.residual;
    st.solved_in_double = true;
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
