#pragma once
// Skeletons for the tests: random trees of segments (branches, ends, odd sizes) and their graph Laplacian, built
// here independently of the library.
#include <Eigen/Core>
#include <cmath>
#include <random>
#include <vector>

#include "morphcl/shape.hpp"

namespace morphcl_test {

/// A tree of n_vertices 3-D vertices: vertex i > 0 hangs from a random earlier vertex by a segment of length about
/// 1 in a random direction, so a vertex can carry several segments (a branch) or one (an end). n_vertices - 1
/// segments, listed as (parent, child), in vertex order.
inline morphcl::Shape random_tree(int n_vertices, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0, 1);
  morphcl::Shape tree;
  tree.V.resize(n_vertices, 3);
  tree.E.resize(n_vertices > 0 ? n_vertices - 1 : 0, 2);
  if (n_vertices > 0) tree.V.row(0).setZero();
  for (int i = 1; i < n_vertices; ++i) {
    const int parent = static_cast<int>(rng() % static_cast<unsigned>(i));
    Eigen::RowVector3d step(normal(rng), normal(rng), normal(rng));
    tree.V.row(i) = tree.V.row(parent) + step.normalized() * (0.5 + static_cast<double>(rng() % 1000) / 1000.0);
    tree.E.row(i - 1) << parent, i;
  }
  tree.source = "<random tree>";
  return tree;
}

/// The same tree with every vertex moved by a smooth random field of amplitude `amount`.
inline morphcl::Shape bent_tree(const morphcl::Shape& tree, double amount, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> phase(0, 6.283185307179586);
  const double a = phase(rng), b = phase(rng), c = phase(rng);
  morphcl::Shape bent = tree;
  for (Eigen::Index i = 0; i < tree.V.rows(); ++i) {
    const Eigen::RowVector3d p = tree.V.row(i);
    bent.V.row(i) += amount * Eigen::RowVector3d(std::sin(p(1) + a), std::sin(p(2) + b), std::sin(p(0) + c));
  }
  bent.source = "<bent tree>";
  return bent;
}

/// The uniform graph Laplacian I - D^-1 A of E's segments over n_vertices vertices, dense (each vertex pair once).
inline Eigen::MatrixXd dense_graph_laplacian(const Eigen::MatrixXi& E, int n_vertices) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n_vertices, n_vertices);
  for (Eigen::Index e = 0; e < E.rows(); ++e)
    if (E(e, 0) != E(e, 1)) A(E(e, 0), E(e, 1)) = A(E(e, 1), E(e, 0)) = 1;
  Eigen::MatrixXd L = Eigen::MatrixXd::Identity(n_vertices, n_vertices);
  for (int i = 0; i < n_vertices; ++i) {
    const double d = A.row(i).sum();
    if (d > 0) L.row(i) -= A.row(i) / d;
    else L(i, i) = 0;
  }
  return L;
}

}  // namespace morphcl_test
