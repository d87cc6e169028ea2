// The Python module's native part, morphcl._morphcl: the library's methods over numpy arrays. morphcl/__init__.py
// checks and converts the arguments (naming them in its messages) and documents the API; what arrives here is
// C-contiguous float64 (points, weights) and int32 (faces, indices), with sizes already checked.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <condition_variable>
#include <cstdint>
#include <type_traits>
#include <exception>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "morphcl/check.hpp"
#include "morphcl/error.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/io/builtin_shapes.hpp"
#include "morphcl/io/io.hpp"
#include "morphcl/methods/affine_frames.hpp"
#include "morphcl/methods/arap.hpp"
#include "morphcl/methods/blend.hpp"
#include "morphcl/methods/differential.hpp"
#include "morphcl/methods/intrinsic.hpp"
#include "morphcl/methods/normals.hpp"
#include "morphcl/runtime/backend.hpp"
#include "morphcl/runtime/device.hpp"

namespace py = pybind11;

namespace morphcl::python {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowIndices = Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Ints = py::array_t<int, py::array::c_style | py::array::forcecast>;

// ---- errors -------------------------------------------------------------------------------------------------------

// The exception classes, by exit code (made in PYBIND11_MODULE; never freed: they live as long as the interpreter).
struct ErrorClasses {
  PyObject* base = nullptr;     // morphcl.Error
  PyObject* input = nullptr;    // InputError(Error, ValueError): data, usage
  PyObject* missing = nullptr;  // InputFileError(Error, OSError): an input that cannot be read
  PyObject* output = nullptr;   // OutputError(Error, OSError): an output that cannot be created or written
  PyObject* device = nullptr;   // DeviceError(Error, RuntimeError): no usable device or precision
  PyObject* solver = nullptr;   // SolverError(Error, RuntimeError): a failed solve, a frame that is not finite
} g_errors;

PyObject* class_for(Exit code) {
  switch (code) {
    case Exit::data:
    case Exit::usage: return g_errors.input;
    case Exit::no_input: return g_errors.missing;
    case Exit::cant_create:
    case Exit::io: return g_errors.output;
    case Exit::unavailable: return g_errors.device;
    default: return g_errors.solver;
  }
}

// Raises the class of `error`'s code with its message, and its exit code as `exit_code` (the command line's).
void raise(const Error& error) {
  PyObject* type = class_for(error.code());
  // A message may hold a file name that is not UTF-8: its bytes are replaced, not a second error raised.
  const std::string what = error.what();
  py::object message = py::reinterpret_steal<py::object>(
      PyUnicode_DecodeUTF8(what.data(), static_cast<py::ssize_t>(what.size()), "replace"));
  if (!message) return;
  py::object instance = py::reinterpret_steal<py::object>(PyObject_CallOneArg(type, message.ptr()));
  if (!instance) return;  // the call set its own error
  instance.attr("exit_code") = error.exit_code();
  PyErr_SetObject(type, instance.ptr());
}

// ---- devices ------------------------------------------------------------------------------------------------------

Precision parse_precision(const std::string& name) {
  if (name == "float32" || name == "float" || name == "f32" || name == "single") return Precision::f32;
  if (name == "float64" || name == "double" || name == "f64") return Precision::f64;
  throw Error(Exit::usage, "precision: expected 'float32' or 'float64', got '" + name + "'");
}

// Backends already opened, by (spec in force, precision): a device's programs are built once per process. A run
// takes one that no other run holds (a stream keeps its own while it is iterated), or opens another.
class BackendPool {
 public:
  class Lease {
   public:
    Lease(BackendPool* pool, std::string key, Backend backend)
        : pool_(pool), key_(std::move(key)), backend_(std::move(backend)) {}
    Lease(Lease&& other) noexcept : pool_(std::exchange(other.pool_, nullptr)), key_(other.key_),
                                    backend_(other.backend_) {}
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    Lease& operator=(Lease&&) = delete;
    ~Lease() {
      if (pool_) pool_->give_back(key_, backend_);
    }
    const Backend& backend() const { return backend_; }

   private:
    BackendPool* pool_;
    std::string key_;
    Backend backend_;
  };

  // Opens with the GIL released: building a device's programs takes a while the first time.
  Lease take(const std::string& device, const std::string& precision_name) {
    const Precision precision = parse_precision(precision_name);
    const std::string spec = device_spec(device);
    const std::string key = spec + "\n" + (precision == Precision::f32 ? "f32" : "f64");
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto& free = free_[key];
      if (!free.empty()) {
        Backend b = free.back();
        free.pop_back();
        return Lease(this, key, b);
      }
    }
    py::gil_scoped_release release;
    return Lease(this, key, Backend::open(spec, precision));
  }

 private:
  void give_back(const std::string& key, const Backend& backend) {
    std::lock_guard<std::mutex> lock(mutex_);
    free_[key].push_back(backend);
  }
  std::mutex mutex_;
  std::map<std::string, std::vector<Backend>> free_;
};

BackendPool& pool() {
  static auto* p = new BackendPool;  // never destroyed: devices outlive every run, and exit needs no order
  return *p;
}

py::list devices() {
  py::list out;
  for (const DeviceInfo& d : list_devices()) {
    py::dict e;
    e["index"] = d.index();
    e["platform"] = d.platform_name;
    e["name"] = d.name;
    e["type"] = d.type;
    e["compute_units"] = d.compute_units;
    e["global_mem_bytes"] = d.global_mem_bytes;
    e["max_alloc_bytes"] = d.max_alloc_bytes;
    e["fp64"] = d.fp64;
    out.append(e);
  }
  return out;
}

std::string describe_device(const std::string& device, const std::string& precision) {
  auto lease = pool().take(device, precision);
  return lease.backend().describe();
}

// ---- arrays -------------------------------------------------------------------------------------------------------

Eigen::MatrixXd matrix(const Doubles& a) {
  if (a.ndim() != 2) throw Error(Exit::software, "internal: expected a 2-D array");
  return Eigen::Map<const RowMatrix>(a.data(), a.shape(0), a.shape(1));
}
Eigen::VectorXd vector(const Doubles& a) {
  return Eigen::Map<const Eigen::VectorXd>(a.data(), static_cast<Eigen::Index>(a.size()));
}
// A shape's structure from Python: (F, 3) triangles into Shape::F, (E, 2) segments of a skeleton into Shape::E,
// or (T, 4) tetrahedra into Shape::T.
void set_structure(Shape& s, const std::optional<Ints>& a) {
  s.F.resize(0, 3);
  s.E.resize(0, 2);
  s.T.resize(0, 4);
  if (!a || a->size() == 0) return;
  if (a->ndim() != 2 || a->shape(1) < 2 || a->shape(1) > 4)
    throw Error(Exit::software, "internal: expected (F, 3) faces, (E, 2) segments or (T, 4) tetrahedra");
  if (a->shape(1) == 3)
    s.F = Eigen::Map<const RowIndices>(a->data(), a->shape(0), 3);
  else if (a->shape(1) == 4)
    s.T = Eigen::Map<const Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor>>(a->data(), a->shape(0), 4);
  else
    s.E = Eigen::Map<const Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>>(a->data(), a->shape(0), 2);
}
Shape shape(const Doubles& v, const std::optional<Ints>& f, const std::string& name) {
  Shape s;
  s.V = matrix(v);
  set_structure(s, f);
  s.source = name;
  return s;
}

// ---- running a method into an array -------------------------------------------------------------------------------

// A method, made ready with its inputs: called with the backend and the sink, it computes every frame of its run.
using Produce = std::function<void(const Backend&, const FrameSink&)>;
// The reference frames [first, first + count) of the run (for check), row-major doubles.
using Reference = std::function<std::vector<double>(int first, int count)>;

// "frame K (vertex i, coordinate c) is X" (K 0-based, as Python counts) for the first value of the block that is not
// finite.
std::string describe_non_finite(const FrameBlock& block) {
  const auto bad = first_non_finite(block);
  if (!bad) return "";
  return "frame " + std::to_string(bad->frame) + " (vertex " + std::to_string(bad->vertex) + ", coordinate " +
         std::to_string(bad->coordinate) + ") is " + std::to_string(bad->value);
}
[[noreturn]] void refuse(const std::string& bad) {
  throw Error(Exit::software, bad + ": the method's arithmetic overflowed or failed on these inputs");
}

void refuse_non_finite(const FrameBlock& block) {
  const std::string bad = describe_non_finite(block);
  if (!bad.empty()) refuse(bad);
}

// Copies a block into out (frames, V, dim) of float32 or float64, refusing a value that is not finite: the one copy
// between the device and the caller, the check in the same pass.
void copy_block(const FrameBlock& block, py::array& out) {
  const std::size_t per_frame = block.values_per_frame();
  const std::size_t n = static_cast<std::size_t>(block.n_frames) * per_frame;
  const std::size_t offset = static_cast<std::size_t>(block.first_frame) * per_frame;
  void* base = out.mutable_data();
  float* o32 = out.itemsize() == 4 ? static_cast<float*>(base) + offset : nullptr;
  double* o64 = out.itemsize() == 4 ? nullptr : static_cast<double*>(base) + offset;
  const bool bad = block.f32 ? (o32 ? copy_any_non_finite(block.f32, o32, n) : copy_any_non_finite(block.f32, o64, n))
                             : (o32 ? copy_any_non_finite(block.f64, o32, n) : copy_any_non_finite(block.f64, o64, n));
  if (bad) refuse(describe_non_finite(block));
}

// The device-versus-reference report of check=True.
py::dict report(const Discrepancy& d, double tol, const Backend& backend) {
  py::dict r;
  r["passed"] = d.within(tol);
  r["tolerance"] = tol;
  r["max_abs_error"] = d.max_abs;
  r["max_rel_error"] = d.relative();
  r["scale"] = d.scale;
  r["frame"] = d.frame;
  r["vertex"] = d.vertex;
  r["coordinate"] = d.coord;
  r["device_value"] = d.device_value;
  r["reference_value"] = d.reference_value;
  r["compared"] = d.compared;
  r["finite"] = d.finite;
  r["device"] = backend.describe();
  r["description"] = d.describe();
  return r;
}

// Runs `produce` on the backend of (device, precision), every block copied into `out` (already checked by the
// caller to be C-contiguous (frames, V, dim) float32 or float64), with the GIL released; Ctrl-C stops the run at the
// next block. With a reference, every block is compared with it and the report returned (else None).
py::object run_into(const std::string& device, const std::string& precision, const Produce& produce, py::array out,
                    const Reference* reference, double check_tolerance) {
  auto lease = pool().take(device, precision);
  const Backend& backend = lease.backend();
  const int expected = static_cast<int>(out.shape(0));
  int delivered = 0;
  Discrepancy discrepancy;
  {
    py::gil_scoped_release release;
    produce(backend, [&](const FrameBlock& block) {
      if (block.first_frame != delivered || block.first_frame + block.n_frames > expected ||
          block.n_vertices != out.shape(1) || block.dim != out.shape(2))
        throw Error(Exit::software, "internal: a block does not fit the output");
      copy_block(block, out);
      delivered += block.n_frames;
      if (reference) discrepancy.merge(compare(block, (*reference)(block.first_frame, block.n_frames).data()));
      py::gil_scoped_acquire acquire;
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    });
  }
  if (delivered != expected) throw Error(Exit::software, "internal: the method made fewer frames than asked");
  if (!reference) return py::none();
  const double tol = check_tolerance > 0      ? check_tolerance
                     : backend.is_reference() ? kDoubleTolerance
                                              : tolerance(backend.precision);
  return report(discrepancy, tol, backend);
}

// ---- streaming ----------------------------------------------------------------------------------------------------

struct Cancelled {};

// An iterator over the blocks of a run: the run goes on a thread of its own, which waits at each block until Python
// asks for the next one. The block Python holds is a read-only view of the method's memory (a device block mapped to
// the host), valid until the next call of __next__ or close().
class BlockStream {
 public:
  /// double_out: the blocks Python sees are float64 (else float32), as the array call's result would be; a method
  /// whose blocks come in the other precision (ARAP and differential place frames in double) is converted into a
  /// buffer of the stream's.
  BlockStream(BackendPool::Lease lease, Produce produce, bool double_out)
      : lease_(std::move(lease)), produce_(std::move(produce)), double_out_(double_out) {}
  ~BlockStream() { stop(); }

  py::object next(py::object self) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!started_) {
      started_ = true;
      worker_ = std::thread([this] { work(); });
    } else if (has_block_) {
      has_block_ = false;  // the view handed out last is no longer valid
      changed_.notify_all();
    }
    {
      // Waits with the GIL released, a tenth of a second at a time, so that Ctrl-C reaches Python.
      lock.unlock();
      for (;;) {
        {
          py::gil_scoped_release release;
          std::unique_lock<std::mutex> wait(mutex_);
          if (changed_.wait_for(wait, std::chrono::milliseconds(100), [this] { return has_block_ || done_; })) break;
        }
        if (PyErr_CheckSignals() != 0) {
          close();
          throw py::error_already_set();
        }
      }
      lock.lock();
    }
    if (error_) {
      std::exception_ptr e = std::exchange(error_, nullptr);
      lock.unlock();
      join();
      std::rethrow_exception(e);
    }
    if (!has_block_) {
      lock.unlock();
      join();
      throw py::stop_iteration();
    }
    const FrameBlock& b = block_;
    const std::vector<py::ssize_t> shape{b.n_frames, b.n_vertices, b.dim};
    const std::size_t n = static_cast<std::size_t>(b.n_frames) * b.values_per_frame();
    const void* data = b.f32 ? static_cast<const void*>(b.f32) : static_cast<const void*>(b.f64);
    if (double_out_ && b.f32) {
      converted64_.assign(b.f32, b.f32 + n);
      data = converted64_.data();
    } else if (!double_out_ && b.f64) {
      converted32_.resize(n);
      for (std::size_t k = 0; k < n; ++k) converted32_[k] = static_cast<float>(b.f64[k]);
      data = converted32_.data();
    }
    py::array view = double_out_ ? py::array(py::dtype::of<double>(), shape, {}, static_cast<const double*>(data), self)
                                 : py::array(py::dtype::of<float>(), shape, {}, static_cast<const float*>(data), self);
    view.attr("setflags")(py::arg("write") = false);
    return py::make_tuple(b.first_frame, view);
  }

  // Stops the run at its next block (or now, if it waits at one) and waits for its thread.
  void close() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      cancel_ = true;
      changed_.notify_all();
    }
    py::gil_scoped_release release;
    join();
  }

 private:
  void work() {
    try {
      produce_(lease_.backend(), [this](const FrameBlock& block) {
        refuse_non_finite(block);
        std::unique_lock<std::mutex> lock(mutex_);
        if (cancel_) throw Cancelled{};
        block_ = block;
        has_block_ = true;
        changed_.notify_all();
        changed_.wait(lock, [this] { return !has_block_ || cancel_; });
        if (cancel_) throw Cancelled{};
      });
    } catch (const Cancelled&) {
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(mutex_);
    has_block_ = false;
    done_ = true;
    changed_.notify_all();
  }
  void join() {
    if (worker_.joinable() && worker_.get_id() != std::this_thread::get_id()) worker_.join();
  }
  void stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      cancel_ = true;
      changed_.notify_all();
    }
    join();
  }

  BackendPool::Lease lease_;
  Produce produce_;
  bool double_out_;
  std::vector<float> converted32_;
  std::vector<double> converted64_;
  std::thread worker_;
  std::mutex mutex_;
  std::condition_variable changed_;
  FrameBlock block_;
  bool started_ = false, has_block_ = false, done_ = false, cancel_ = false;
  std::exception_ptr error_;
};

// ---- the methods: each makes its plan here (errors as exceptions), then runs into an array or a stream --------------

// What every method's entry point takes besides its own inputs.
struct Run {
  std::string device, precision;
  py::object out;  // None: stream; else the (frames, V, dim) array to fill
  bool check = false;
};

py::object finish(const Run& run, const Produce& produce, const Reference& reference, double check_tolerance = 0) {
  if (run.out.is_none()) {
    auto lease = pool().take(run.device, run.precision);
    const bool double_out = lease.backend().is_reference() || lease.backend().precision == Precision::f64;
    return py::cast(std::make_unique<BlockStream>(std::move(lease), produce, double_out));
  }
  return run_into(run.device, run.precision, produce, run.out.cast<py::array>(), run.check ? &reference : nullptr,
                  check_tolerance);
}

std::vector<double> pick(const std::vector<double>& all, const std::vector<int>& frames) {
  std::vector<double> out;
  out.reserve(frames.size());
  for (int f : frames) out.push_back(all[static_cast<std::size_t>(f)]);
  return out;
}
Eigen::MatrixXd pick_rows(const Eigen::MatrixXd& m, const std::vector<int>& frames) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(frames.size()), m.cols());
  for (std::size_t k = 0; k < frames.size(); ++k) out.row(static_cast<Eigen::Index>(k)) = m.row(frames[k]);
  return out;
}
std::vector<double> slice(const std::vector<double>& ts, int first, int count) {
  return std::vector<double>(ts.begin() + first, ts.begin() + first + count);
}

// shapes: (k, V, dim); weights: (n_total, k) rows of the whole run; frames: the rows to make.
py::object linear(const Doubles& shapes, const Doubles& weights, const std::optional<Doubles>& mask,
                  const std::vector<int>& frames, const Run& run) {
  auto problem = std::make_shared<BlendProblem>();
  const auto k = shapes.shape(0), n = shapes.shape(1), dim = shapes.shape(2);
  for (py::ssize_t s = 0; s < k; ++s)
    problem->shapes.push_back(Eigen::Map<const RowMatrix>(shapes.data() + s * n * dim, n, dim));
  problem->weights = pick_rows(matrix(weights), frames);
  if (mask) problem->mask = vector(*mask);
  validate(*problem);
  return finish(
      run, [problem](const Backend& b, const FrameSink& sink) { blend(b, *problem, sink); },
      [problem](int first, int count) { return blend_reference(*problem, first, count); });
}

py::object affine(const Doubles& a, const Doubles& b, int n, const std::string& decomposition, const std::string& fit,
                  const std::string& reflections, int turns, const std::vector<int>& frames, const Run& run) {
  AffineOptions options;
  options.fit = fit == "normal" ? FitMethod::normal_equations : FitMethod::svd;
  options.decomposition = decomposition == "svd"      ? Decomposition::svd
                          : decomposition == "linear" ? Decomposition::linear
                                                      : Decomposition::polar;
  options.reflections = reflections == "flip" ? ReflectionPolicy::flip_smallest : ReflectionPolicy::refuse;
  options.turns = turns;
  auto V0 = std::make_shared<Eigen::MatrixXd>(matrix(a));
  auto plan = std::make_shared<AffinePlan>(make_affine_plan(*V0, matrix(b), options));
  auto ts = std::make_shared<std::vector<double>>(pick(frame_times(n), frames));
  return finish(
      run, [=](const Backend& backend, const FrameSink& sink) { morphcl::affine(backend, *plan, *V0, *ts, sink); },
      [=](int first, int count) { return affine_frames_reference(*plan, *V0, slice(*ts, first, count)); });
}

py::object intrinsic(const Doubles& p, const Doubles& q, int n, int anchor_vertex, bool open,
                     const std::vector<int>& frames, const Run& run) {
  IntrinsicOptions options;
  options.open = open;
  if (anchor_vertex >= 0) {
    options.anchor = Anchor::vertex;
    options.anchor_vertex = anchor_vertex;
  }
  auto plan = std::make_shared<IntrinsicPlan>(make_intrinsic_plan(matrix(p), matrix(q), options));
  auto ts = std::make_shared<std::vector<double>>(pick(frame_times(n), frames));
  return finish(
      run, [=](const Backend& backend, const FrameSink& sink) { morphcl::intrinsic(backend, *plan, *ts, sink); },
      [=](int first, int count) { return intrinsic_frames_reference(*plan, slice(*ts, first, count)); });
}

struct DifferentialArgs {
  std::optional<Doubles> mask, onset;
  double duration = 0.25;
  std::optional<std::vector<int>> anchors;
  std::string solve = "dirichlet", laplacian = "uniform", warm_start = "bisection", preconditioner = "amg";
  bool per_frame = false, allow_unconverged = false;
  double tolerance = 0;
  int max_iterations = 0;
};

py::object differential(const Doubles& a, const Doubles& b, const std::optional<Ints>& f, int n,
                        const DifferentialArgs& args, const std::vector<int>& frames, const Run& run) {
  const std::vector<Shape> shapes{shape(a, f, "a"), shape(b, f, "b")};
  check_correspondence(shapes);
  const Eigen::MatrixXd full_state =
      args.mask ? mask_state(vector(*args.mask), n) : onset_state(vector(*args.onset), args.duration, n);
  DifferentialOptions options;
  options.solve = args.solve == "least-squares" ? Solve::least_squares : Solve::dirichlet;
  options.laplacian = args.laplacian == "cotangent" ? LaplacianKind::cotangent : LaplacianKind::uniform;
  if (args.anchors) options.anchors = *args.anchors;
  // The plan (its anchors) comes from the whole run, so a frame does not depend on which others are selected.
  auto plan = std::make_shared<DifferentialPlan>(make_differential_plan(shapes[0], shapes[1], full_state, options));
  auto state = std::make_shared<Eigen::MatrixXd>(pick_rows(full_state, frames));
  const Precision precision = parse_precision(run.precision);
  DifferentialSolveOptions solve;
  solve.tolerance = args.tolerance > 0 ? args.tolerance : solve_tolerance(precision);
  solve.max_iterations = args.max_iterations;
  solve.allow_unconverged = args.allow_unconverged;
  solve.preconditioner = preconditioner_named(args.preconditioner);
  solve.warm_start = warm_start_named(args.warm_start);
  // A mask is separable: one solve, then every frame is a blend of the source and that solution.
  auto separable = std::make_shared<std::optional<SeparableState>>();
  if (args.mask && !args.per_frame) {
    separable->emplace();
    (*separable)->masks = vector(*args.mask);
    (*separable)->curves = pick_rows(two_shape_weights(n).rightCols(1), frames);
  }
  std::shared_ptr<DifferentialReference> reference;
  if (run.check) reference = std::make_shared<DifferentialReference>(*plan);
  return finish(
      run,
      [=](const Backend& backend, const FrameSink& sink) {
        morphcl::differential(backend, *plan, *state, solve, sink, nullptr, *separable, true);
      },
      [=](int first, int count) { return reference->frames(*state, first, count); },
      solved_frame_tolerance(precision));
}

py::object arap(const Doubles& a, const Doubles& b, const Ints& f, int n, int seed_face, int turns, int anchor_vertex,
                const std::string& warm_start, const std::string& preconditioner, const std::string& blocks,
                double tolerance, const std::vector<int>& frames, const Run& run) {
  const std::vector<Shape> shapes{shape(a, f, "a"), shape(b, f, "b")};
  check_correspondence(shapes);
  ArapOptions options;
  options.seed_face = seed_face;
  options.turns = turns;
  if (anchor_vertex >= 0) {
    options.anchor = Anchor::vertex;
    options.anchor_vertex = anchor_vertex;
  }
  auto plan = std::make_shared<ArapPlan>(make_arap_plan(shapes[0], shapes[1], options));
  auto ts = std::make_shared<std::vector<double>>(pick(frame_times(n), frames));
  const ArapWarmStart warm = arap_warm_start_named(warm_start);
  const Preconditioner pre = preconditioner_named(preconditioner);
  const Residency residency = residency_named(blocks);
  return finish(
      run,
      [=](const Backend& backend, const FrameSink& sink) {
        morphcl::arap(backend, *plan, *ts, sink, nullptr, tolerance, warm, pre, residency);
      },
      [=](int first, int count) { return arap_frames_reference(*plan, slice(*ts, first, count)); },
      solved_frame_tolerance(parse_precision(run.precision)));
}

// ---- files --------------------------------------------------------------------------------------------------------

// A shape as numpy arrays: (V, F), V float64 (#V, dim), F int32 (#F, 3).
py::tuple as_arrays(const Shape& s) {
  py::array_t<double> V({static_cast<py::ssize_t>(s.V.rows()), static_cast<py::ssize_t>(s.V.cols())});
  Eigen::Map<RowMatrix>(V.mutable_data(), s.V.rows(), s.V.cols()) = s.V;
  if (s.is_skeleton()) {
    py::array_t<int> E({static_cast<py::ssize_t>(s.E.rows()), static_cast<py::ssize_t>(2)});
    Eigen::Map<Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>>(E.mutable_data(), s.E.rows(), 2) = s.E;
    return py::make_tuple(V, E);
  }
  if (s.is_tet_mesh()) {
    py::array_t<int> T({static_cast<py::ssize_t>(s.T.rows()), static_cast<py::ssize_t>(4)});
    Eigen::Map<Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor>>(T.mutable_data(), s.T.rows(), 4) = s.T;
    return py::make_tuple(V, T);
  }
  py::array_t<int> F({static_cast<py::ssize_t>(s.F.rows()), static_cast<py::ssize_t>(3)});
  if (s.F.rows() > 0) Eigen::Map<RowIndices>(F.mutable_data(), s.F.rows(), 3) = s.F;
  return py::make_tuple(V, F);
}

py::tuple read_shape_file(const std::string& path) {
  Shape s;
  {
    py::gil_scoped_release release;
    s = read_shape(path);
  }
  return as_arrays(s);
}

// frames: C-contiguous (frames, V, dim) float32 or float64; faces: (F, 3) int32 (0 rows for none).
// Per-frame vertex normals of (frames, V, 3) float32 or float64 positions over (F, 3) faces, on the backend of
// (device, precision), in the positions' dtype: FrameNormals over blocks of at most 16 MiB of frames.
py::array normals(py::array frames, const Ints& f, const std::string& device, const std::string& precision) {
  const int n_frames = static_cast<int>(frames.shape(0)), n = static_cast<int>(frames.shape(1));
  if (frames.ndim() != 3 || frames.shape(2) != 3 || (frames.itemsize() != 4 && frames.itemsize() != 8))
    throw Error(Exit::software, "internal: expected C-contiguous (frames, V, 3) float32 or float64 positions");
  py::array out(frames.dtype(), {frames.shape(0), frames.shape(1), frames.shape(2)});
  Shape mesh;
  mesh.V.resize(n, 3);
  set_structure(mesh, f);
  auto lease = pool().take(device, precision);
  const bool single = frames.itemsize() == 4;
  const auto* from = static_cast<const unsigned char*>(frames.data());
  auto* to = static_cast<unsigned char*>(out.mutable_data());
  py::gil_scoped_release release;
  FrameNormals computed(lease.backend(), mesh.F, n);
  const std::size_t frame_bytes = static_cast<std::size_t>(n) * 3 * frames.itemsize();
  const int block =
      static_cast<int>(std::max<std::size_t>(1, (std::size_t(16) << 20) / std::max<std::size_t>(1, frame_bytes)));
  for (int first = 0; first < n_frames; first += block) {
    FrameBlock b;
    b.first_frame = first;
    b.n_frames = std::min(block, n_frames - first);
    b.n_vertices = n;
    const unsigned char* at = from + static_cast<std::size_t>(first) * frame_bytes;
    if (single)
      b.f32 = reinterpret_cast<const float*>(at);
    else
      b.f64 = reinterpret_cast<const double*>(at);
    const FrameBlock with = computed.add_normals(b);
    const void* normals =
        single ? static_cast<const void*>(with.normals_f32) : static_cast<const void*>(with.normals_f64);
    std::memcpy(to + static_cast<std::size_t>(first) * frame_bytes, normals,
                static_cast<std::size_t>(b.n_frames) * frame_bytes);
  }
  return out;
}

std::vector<std::string> write_frames(const std::string& path, py::array frames, const Ints& f,
                                      const std::string& format, double fps, const std::optional<py::array>& normals) {
  const int n_frames = static_cast<int>(frames.shape(0)), n = static_cast<int>(frames.shape(1)),
            dim = static_cast<int>(frames.shape(2));
  Shape topology;
  topology.V.resize(n, dim);
  FrameBlock block;
  block.n_frames = n_frames;
  block.n_vertices = n;
  block.dim = dim;
  if (frames.itemsize() == 4) {
    block.f32 = static_cast<const float*>(frames.data());
    topology.V = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(block.f32, n,
                                                                                                          dim)
                     .cast<double>();
  } else {
    block.f64 = static_cast<const double*>(frames.data());
    topology.V = Eigen::Map<const RowMatrix>(block.f64, n, dim);
  }
  set_structure(topology, f);
  topology.source = "frames";
  if (normals) {
    // The positions' dtype and shape (checked by morphcl/__init__.py).
    if (frames.itemsize() == 4)
      block.normals_f32 = static_cast<const float*>(normals->data());
    else
      block.normals_f64 = static_cast<const double*>(normals->data());
  }
  py::gil_scoped_release release;
  OutputSpec spec = make_output_spec(path, format, "frame", topology, n_frames);
  spec.fps = fps;
  spec.normals = normals.has_value();
  spec.resume_precision = block.precision();
  FrameWriter writer(spec, topology, n_frames);
  writer.write(block);
  return writer.finish();
}

}  // namespace
}  // namespace morphcl::python

PYBIND11_MODULE(_morphcl, m) {
  using namespace morphcl::python;
  m.doc() = "morphcl's native part; use the morphcl package, which documents and checks every argument.";
  m.attr("__version__") = MORPHCL_VERSION;

  auto make = [&](const char* name, py::tuple bases, const char* doc) {
    PyObject* type = PyErr_NewExceptionWithDoc((std::string("morphcl.") + name).c_str(), doc, bases.ptr(), nullptr);
    if (!type) throw py::error_already_set();
    m.attr(name) = py::handle(type);  // the module holds a reference; ours is kept for the translator
    return type;
  };
  g_errors.base = make("Error", py::make_tuple(py::handle(PyExc_Exception)),
                       "Every error morphcl raises; exit_code is the command line's (sysexits.h).");
  g_errors.input = make("InputError", py::make_tuple(py::handle(g_errors.base), py::handle(PyExc_ValueError)),
                        "Inputs that are malformed, do not correspond, or ask for nothing (exit 64 or 65).");
  g_errors.missing = make("InputFileError", py::make_tuple(py::handle(g_errors.base), py::handle(PyExc_OSError)),
                          "An input file that is missing or cannot be read (exit 66).");
  g_errors.output = make("OutputError", py::make_tuple(py::handle(g_errors.base), py::handle(PyExc_OSError)),
                         "An output that cannot be created or written completely (exit 73 or 74).");
  g_errors.device = make("DeviceError", py::make_tuple(py::handle(g_errors.base), py::handle(PyExc_RuntimeError)),
                         "No usable OpenCL platform, device or precision (exit 69).");
  g_errors.solver = make("SolverError", py::make_tuple(py::handle(g_errors.base), py::handle(PyExc_RuntimeError)),
                         "A solve that did not converge, a frame that is not finite, an internal error (exit 70).");
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const morphcl::Error& e) {
      raise(e);
    }
  });

  py::class_<BlockStream>(m, "BlockStream")
      .def("__iter__", [](py::object self) { return self; })
      .def("__next__", [](py::object self) { return self.cast<BlockStream&>().next(self); })
      .def("close", &BlockStream::close)
      .def("__enter__", [](py::object self) { return self; })
      .def("__exit__", [](BlockStream& s, py::args) { s.close(); });

  py::class_<Run>(m, "Run").def(py::init([](std::string device, std::string precision, py::object out, bool check) {
    return Run{std::move(device), std::move(precision), std::move(out), check};
  }));
  py::class_<DifferentialArgs>(m, "DifferentialArgs")
      .def(py::init<>())
      .def_readwrite("mask", &DifferentialArgs::mask)
      .def_readwrite("onset", &DifferentialArgs::onset)
      .def_readwrite("duration", &DifferentialArgs::duration)
      .def_readwrite("anchors", &DifferentialArgs::anchors)
      .def_readwrite("solve", &DifferentialArgs::solve)
      .def_readwrite("laplacian", &DifferentialArgs::laplacian)
      .def_readwrite("warm_start", &DifferentialArgs::warm_start)
      .def_readwrite("preconditioner", &DifferentialArgs::preconditioner)
      .def_readwrite("per_frame", &DifferentialArgs::per_frame)
      .def_readwrite("allow_unconverged", &DifferentialArgs::allow_unconverged)
      .def_readwrite("tolerance", &DifferentialArgs::tolerance)
      .def_readwrite("max_iterations", &DifferentialArgs::max_iterations);

  m.def("devices", &devices);
  m.def("describe_device", &describe_device);
  m.def("linear", &linear);
  m.def("affine", &affine);
  m.def("intrinsic", &intrinsic);
  m.def("differential", &differential);
  m.def("arap", &arap);
  m.def("read_shape", &read_shape_file);
  m.def("write_frames", &write_frames);
  m.def("normals", &normals);
  // Whether a run on (device, precision) makes float64 frames: double precision, or the reference.
  m.def("makes_float64", [](const std::string& device, const std::string& precision) {
    return morphcl::is_reference(morphcl::device_spec(device)) ||
           parse_precision(precision) == morphcl::Precision::f64;
  });
  // The library's named tolerances (check.hpp), for the tests: normwise relative, device against reference.
  m.def("tolerances", [] {
    py::dict t;
    t["float32"] = morphcl::kFloatTolerance;
    t["float64"] = morphcl::kDoubleTolerance;
    t["solved_float32"] = morphcl::kFloatSolvedFrameTolerance;
    t["solved_float64"] = morphcl::kDoubleSolvedFrameTolerance;
    return t;
  });
  m.def("icosphere", [](int s) { return as_arrays(morphcl::icosphere(s)); });
  m.def("bumpy_sphere", [](int s, double angle) { return as_arrays(morphcl::bumpy_copy(morphcl::icosphere(s), angle)); });
  m.def("twisting_bar", [](double twist, int nx, int ny, int nz) {
    return as_arrays(morphcl::twisting_bar(twist, nx, ny, nz));
  });
  m.def("bent_arm", [](double bend, int segments) {
    py::tuple mesh = as_arrays(morphcl::bent_arm(bend, segments));
    return py::object(mesh[0]);
  });
}
