// Blends two built-in shapes on the reference backend through the installed package.
#include <morphcl/methods/blend.hpp>
#include <morphcl/io/builtin_shapes.hpp>
#include <cmath>
#include <cstdio>

int main() {
  const morphcl::Shape sphere = morphcl::icosphere(1);
  morphcl::BlendProblem problem;
  problem.shapes = {sphere.V, morphcl::squashed_copy(sphere).V};
  problem.weights = morphcl::two_shape_weights(3);
  const auto frames = morphcl::blend_reference(problem, 0, 3);
  // The middle frame's first x is halfway between the two shapes'.
  const double want = 0.5 * (problem.shapes[0](0, 0) + problem.shapes[1](0, 0));
  const double got = frames[static_cast<std::size_t>(sphere.n_vertices()) * 3];
  std::printf("downstream: %d vertices, middle x %.6f (want %.6f)\n", sphere.n_vertices(), got, want);
  return std::abs(got - want) < 1e-12 ? 0 : 1;
}
