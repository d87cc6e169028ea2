// The projection warm start of successive right-hand sides and the bisection order of the frames it serves.
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "morphcl/solvers/amg.hpp"
#include "morphcl/solvers/batched_pcg.hpp"
#include "morphcl/solvers/eigen_backend.hpp"
#include "morphcl/solvers/frame_order.hpp"
#include "morphcl/solvers/projection.hpp"
#include "test_amg_systems.hpp"
#include "test_spd.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {
using Matrix = KProjection::Matrix;
using Block = KProjection::Block;

Block exact_solve(const Matrix& K, const Block& B) {
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt{Eigen::SparseMatrix<double>(K)};
  return Block(ldlt.solve(Eigen::MatrixXd(B)));
}
}  // namespace

TEST_CASE("projection: a right-hand side inside the span of solved ones converges in zero iterations",
          "[projection][solver]") {
  const unsigned seed = test_seed(921);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const int n : {7, 93, 2000}) {
    INFO("n " << n);
    const Matrix K = grid_laplacian(rng, n);
    KProjection projection(K);
    const Block B = random_matrix(rng, n, 5, -1, 1);
    const Block X = exact_solve(K, B);
    CHECK(projection.add(X) == std::min(5, n));
    // Combinations of the solved right-hand sides: their solutions are the same combinations.
    const Eigen::MatrixXd C = random_matrix(rng, 5, 3, -1, 1);
    const Block B2 = B * C;
    const Block X0 = projection.guess(B2, Block());
    CHECK((X0 - X * C).norm() <= 1e-8 * (X * C).norm());
    EigenBackend backend(1);
    Block Xs = X0;
    PcgOptions options;
    options.tolerance = 1e-8;
    const PcgResult r = batched_pcg(backend, K, B2, Xs, options);
    CHECK(r.all_converged());
    CHECK(r.iterations == 0);
    // Adding what is already in the span adds nothing.
    CHECK(projection.add(X * C) == 0);
    CHECK(projection.size() == std::min(5, n));
  }
}

TEST_CASE("projection: the basis is capped, and the start is no further from the solution in the K-norm", "[projection]") {
  const unsigned seed = test_seed(922);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  const Matrix K = one_anchor_grid(23);
  KProjection projection(K, 8);
  for (int k = 0; k < 3; ++k) projection.add(random_matrix(rng, K.rows(), 3, -1, 1));
  CHECK(projection.size() == 8);
  CHECK(projection.add(random_matrix(rng, K.rows(), 3, -1, 1)) == 0);
  // The start from L is L + W W^T (b - K L): the K-orthogonal projection of the error onto span W, so the error
  // left is K-orthogonal to the basis, and no worse in the K-norm than L's.
  const Block B = random_matrix(rng, K.rows(), 2, -1, 1), L = random_matrix(rng, K.rows(), 2, -1, 1);
  const Block X = exact_solve(K, B), X0 = projection.guess(B, L);
  for (Eigen::Index j = 0; j < 2; ++j) {
    const Eigen::VectorXd e0 = X.col(j) - X0.col(j), eL = X.col(j) - L.col(j);
    CHECK(e0.dot(K * e0) <= eL.dot(K * eL) * (1 + 1e-12));
  }
}

TEST_CASE("projection: improve is guess in place, and leaves a start alone while the basis is empty",
          "[projection]") {
  const unsigned seed = test_seed(923);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const int n : {1, 7, 93}) {
    INFO("n " << n);
    const Matrix K = grid_laplacian(rng, n);
    KProjection projection(K, 6);
    const Block B = random_matrix(rng, n, 3, -1, 1), L = random_matrix(rng, n, 3, -1, 1);
    Block X = L;
    projection.improve(B, X);
    CHECK(X == L);
    projection.add(exact_solve(K, random_matrix(rng, n, 4, -1, 1)));
    X = L;
    projection.improve(B, X);
    const Block expected = projection.guess(B, L);
    CHECK((X - expected).norm() <= 1e-12 * std::max(1.0, expected.norm()));
    CHECK((X - L).norm() > 0);
    Block wrong(n, 2);
    CHECK_THROWS_AS(projection.improve(B, wrong), Error);
  }
}

TEST_CASE("projection: a basis in the caller's storage is asked for once and gives the same starts",
          "[projection]") {
  const unsigned seed = test_seed(924);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const int n : {1, 7, 93}) {
    INFO("n " << n);
    const Matrix K = grid_laplacian(rng, n);
    std::vector<double> storage;
    int asked = 0;
    std::size_t asked_for = 0;
    KProjection own(K, 6), given(K, 6, [&](std::size_t values) {
      ++asked;
      asked_for = values;
      storage.assign(values, std::nan(""));  // what the basis does not write must not be read
      return storage.data();
    });
    CHECK(asked == 0);  // nothing before the first addition
    for (int k = 0; k < 3; ++k) {
      const Block X = exact_solve(K, random_matrix(rng, n, 2, -1, 1));
      CHECK(given.add(X) == own.add(X));
    }
    CHECK(asked == 1);
    CHECK(asked_for == 2 * static_cast<std::size_t>(n) * 6);
    CHECK(given.size() == own.size());
    const Block B = random_matrix(rng, n, 3, -1, 1), L = random_matrix(rng, n, 3, -1, 1);
    const Block expected = own.guess(B, L), got = given.guess(B, L);
    CHECK(got.allFinite());
    CHECK((got - expected).norm() <= 1e-12 * std::max(1.0, expected.norm()));
  }
}

TEST_CASE("frame order: merging the passes from one on keeps every frame once, in order, the passes before as they "
          "were", "[projection]") {
  for (const int count : {1, 3, 17, 64})
    for (const int first : {0, 5})
      for (const int blocks_after : {0, 1}) {
        const auto schedule = bisection_schedule(first, count, first + count + blocks_after * 7);
        for (std::size_t from = 0; from <= schedule.size(); ++from) {
          INFO("count " << count << ", first " << first << ", from " << from << ", more blocks " << blocks_after);
          const auto merged = merge_passes_from(schedule, from);
          if (from + 1 >= schedule.size()) {
            CHECK(merged.size() == schedule.size());
            continue;
          }
          REQUIRE(merged.size() == from + 1);
          for (std::size_t p = 0; p < from; ++p) CHECK(merged[p].frames == schedule[p].frames);
          std::vector<int> rest;
          for (std::size_t p = from; p < schedule.size(); ++p)
            rest.insert(rest.end(), schedule[p].frames.begin(), schedule[p].frames.end());
          std::sort(rest.begin(), rest.end());
          CHECK(merged.back().frames == rest);
          CHECK(std::adjacent_find(rest.begin(), rest.end()) == rest.end());
          CHECK(merged.back().more_follow == (blocks_after == 1));
          CHECK(merged.back().first_of_run == schedule[from].first_of_run);
        }
      }
}

TEST_CASE("frame order: a pass cut into parts keeps its frames in order, each part at most the size asked",
          "[projection]") {
  for (const int count : {1, 3, 17, 64})
    for (const int first : {0, 5})
      for (const int blocks_after : {0, 1}) {
        const auto merged = merge_passes_from(bisection_schedule(first, count, first + count + blocks_after * 7), 1);
        for (const int max_frames : {1, 2, 7, 100}) {
          for (std::size_t index = 0; index < merged.size(); ++index) {
            INFO("count " << count << ", first " << first << ", more blocks " << blocks_after << ", max " << max_frames
                          << ", index " << index);
            const auto split = split_pass(merged, index, max_frames);
            for (std::size_t p = 0; p < index; ++p) CHECK(split[p].frames == merged[p].frames);
            const std::size_t parts = split.size() - merged.size() + 1;
            const auto& whole = merged[index];
            CHECK(parts == std::max<std::size_t>(1, (whole.frames.size() + max_frames - 1) / max_frames));
            std::vector<int> joined;
            for (std::size_t p = index; p < index + parts; ++p) {
              CHECK(split[p].frames.size() <= static_cast<std::size_t>(std::max<int>(
                                                   max_frames, static_cast<int>(whole.frames.size()))));
              if (parts > 1) CHECK(split[p].frames.size() <= static_cast<std::size_t>(max_frames));
              CHECK(split[p].first_of_run == (p == index && whole.first_of_run));
              CHECK(split[p].more_follow == (p + 1 < index + parts || whole.more_follow));
              joined.insert(joined.end(), split[p].frames.begin(), split[p].frames.end());
            }
            CHECK(joined == whole.frames);
            for (std::size_t p = index + 1; p < merged.size(); ++p)
              CHECK(split[p + parts - 1].frames == merged[p].frames);
          }
        }
        CHECK(split_pass(merged, merged.size(), 1).size() == merged.size());
        CHECK(split_pass(merged, 0, 0).size() == merged.size());
      }
}

TEST_CASE("frame order: bisection passes take every frame once, the ends first", "[projection]") {
  for (const int count : {1, 2, 3, 7, 17, 64, 65}) {
    INFO("count " << count);
    const auto passes = bisection_passes(count);
    std::vector<int> seen(static_cast<std::size_t>(count), 0);
    for (const auto& p : passes)
      for (const int f : p) ++seen[static_cast<std::size_t>(f)];
    CHECK(std::all_of(seen.begin(), seen.end(), [](int s) { return s == 1; }));
    REQUIRE(!passes.empty());
    CHECK(passes.front().front() == 0);
    if (count > 1) CHECK(passes.front().back() == count - 1);
    // Every later frame lies between two frames of earlier passes: the start interpolates.
    std::vector<char> done(static_cast<std::size_t>(count), 0);
    for (const int f : passes.front()) done[static_cast<std::size_t>(f)] = 1;
    for (std::size_t p = 1; p < passes.size(); ++p) {
      for (const int f : passes[p]) {
        bool below = false, above = false;
        for (int g = 0; g < f; ++g) below = below || done[static_cast<std::size_t>(g)];
        for (int g = f + 1; g < count; ++g) above = above || done[static_cast<std::size_t>(g)];
        CHECK((below && above));
      }
      for (const int f : passes[p]) done[static_cast<std::size_t>(f)] = 1;
    }
  }
}
