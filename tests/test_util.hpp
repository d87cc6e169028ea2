#pragma once
// Shared helpers of the tests: replayable randomness, the device under test, random problems.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "morphcl/methods/blend.hpp"
#include "morphcl/check.hpp"
#include "morphcl/frames.hpp"
#include "morphcl/runtime/device.hpp"
#include "morphcl/error.hpp"
#include "test_skip.hpp"

namespace morphcl_test {

/// Catch's --rng-seed (0 when not given) mixed with a per-test salt; INFO it so a failure can be replayed.
inline unsigned test_seed(unsigned salt) { return Catch::rngSeed() * 2654435761u + salt; }

/// morphcl::frame_times(n), but a single frame is t = 1/2: a device test's lone frame is then a mid-morph one.
inline std::vector<double> mid_frame_times(int n) {
  return n == 1 ? std::vector<double>{0.5} : morphcl::frame_times(n);
}

/// Sets the environment variable `name` to `value` for its own lifetime, then restores it (or unsets it) however
/// the test ends.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    const char* old = std::getenv(name);
    had_ = old != nullptr;
    if (had_) old_ = old;
    setenv(name, value.c_str(), 1);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;
  ~ScopedEnv() {
    if (had_) setenv(name_, old_.c_str(), 1);
    else unsetenv(name_);
  }

 private:
  const char* name_;
  bool had_ = false;
  std::string old_;
};

/// Runs body(device, precision) with the device under test opened anew at every kernel vector width (16, 32 and 64
/// bytes, through MORPHCL_VECTOR_BYTES), in float and, where the device has fp64, in double.
template <class Body>
void at_every_vector_width(Body&& body) {
  for (const char* width : {"16", "32", "64"}) {
    const ScopedEnv vector_bytes("MORPHCL_VECTOR_BYTES", width);
    const morphcl::Device device = morphcl::Device::open(morphcl::device_spec(""));
    REQUIRE(device.info().vector_bytes == std::atoi(width));
    for (const morphcl::Precision precision : {morphcl::Precision::f32, morphcl::Precision::f64})
      if (precision == morphcl::Precision::f32 || device.info().fp64) body(device, precision);
  }
}

/// The device under test: $MORPHCL_DEVICE, else the default choice; opened once.
inline const morphcl::Device& test_device() {
  static const morphcl::Device device = morphcl::Device::open(morphcl::device_spec(""));
  return device;
}

inline Eigen::MatrixXd random_matrix(std::mt19937& rng, Eigen::Index rows, Eigen::Index cols, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = u(rng);
  return m;
}

/// n_shapes random shapes of n_vertices by dim in [-10, 10], weights in [-0.5, 1.5] (some extrapolation).
inline morphcl::BlendProblem random_problem(std::mt19937& rng, int n_vertices, int n_frames, int n_shapes, int dim) {
  morphcl::BlendProblem p;
  for (int k = 0; k < n_shapes; ++k) p.shapes.push_back(random_matrix(rng, n_vertices, dim, -10, 10));
  p.weights = random_matrix(rng, n_frames, n_shapes, -0.5, 1.5);
  return p;
}

/// max_k |a_k - b_k| / max_k |b_k| (the normwise relative difference the solver tolerances are stated in); the
/// absolute difference when b is all zero. a and b must be the same size.
inline double max_relative_difference(const std::vector<double>& a, const std::vector<double>& b) {
  REQUIRE(a.size() == b.size());
  double worst = 0, scale = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    worst = std::max(worst, std::abs(a[k] - b[k]));
    scale = std::max(scale, std::abs(b[k]));
  }
  return scale > 0 ? worst / scale : worst;
}

/// Expects `body` to throw morphcl::Error with `code` and a message containing every one of `parts`.
template <class F>
void require_error(F&& body, morphcl::Exit code, std::initializer_list<std::string> parts) {
  try {
    body();
  } catch (const morphcl::Error& e) {
    INFO("message: " << e.what());
    CHECK(e.exit_code() == static_cast<int>(code));
    for (const auto& part : parts) CHECK(std::string(e.what()).find(part) != std::string::npos);
    return;
  }
  FAIL("expected a morphcl::Error with exit code " << static_cast<int>(code));
}

}  // namespace morphcl_test
