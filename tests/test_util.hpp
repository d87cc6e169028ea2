#pragma once
// Shared helpers of the tests: replayable randomness, the device under test, random problems.
#include <catch2/catch.hpp>
#include <random>

#include "morphcl/methods/blend.hpp"
#include "morphcl/check.hpp"
#include "morphcl/runtime/device.hpp"
#include "morphcl/error.hpp"
#include "test_skip.hpp"

namespace morphcl_test {

/// Catch's --rng-seed (0 when not given) mixed with a per-test salt; INFO it so a failure can be replayed.
inline unsigned test_seed(unsigned salt) { return Catch::rngSeed() * 2654435761u + salt; }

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
