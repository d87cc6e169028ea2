// The host's double steps of a refined float solve (solvers/morphcl/solvers/refinement.hpp): residuals and their
// column norms against Eigen's products, and undone corrections against the iterate and residual before them.
#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "morphcl/solvers/refinement.hpp"
#include "test_spd.hpp"
#include "test_util.hpp"

using namespace morphcl;
using namespace morphcl_test;

namespace {
// A row of K sums a handful of products, so a residual of O(1) values rounds by a few ulps of its largest term.
constexpr double kRounding = 1e-12;

// body(rng, K, B, X) for grid Laplacians of 1, 7, 93 and 100 003 rows and random blocks B, X of 1, 3 and 17
// columns in [-1, 1], from the seed of `salt`.
template <class Body>
void for_each_system(unsigned salt, const Body& body) {
  const unsigned seed = test_seed(salt);
  INFO("seed " << seed);
  std::mt19937 rng(seed);
  for (const int n : {1, 7, 93, 100003})
    for (const int m : {1, 3, 17}) {
      INFO("n " << n << ", m " << m);
      const RowSparse K = grid_laplacian(rng, n);
      const RowBlock B = random_matrix(rng, n, m, -1, 1), X = random_matrix(rng, n, m, -1, 1);
      body(rng, K, B, X);
    }
}
}  // namespace

TEST_CASE("refinement: residuals and their column norms match Eigen's", "[refinement][solver]") {
  for_each_system(951, [](std::mt19937&, const RowSparse& K, const RowBlock& B, const RowBlock& X) {
    const Eigen::Index m = B.cols();
    RowBlock R(B.rows(), m);
    const std::vector<double> norms = residual_into(K, B, X, R);
    const Eigen::MatrixXd expected = Eigen::MatrixXd(B) - K * Eigen::MatrixXd(X);
    CHECK((Eigen::MatrixXd(R) - expected).cwiseAbs().maxCoeff() <= kRounding * (1 + expected.cwiseAbs().maxCoeff()));
    const std::vector<double> b_norms = column_norms(B);
    REQUIRE(norms.size() == static_cast<std::size_t>(m));
    for (int j = 0; j < m; ++j) {
      CHECK(std::abs(norms[static_cast<std::size_t>(j)] - expected.col(j).norm()) <=
            kRounding * (1 + expected.col(j).norm()));
      CHECK(std::abs(b_norms[static_cast<std::size_t>(j)] - B.col(j).norm()) <= kRounding * (1 + B.col(j).norm()));
    }
  });
}

TEST_CASE("refinement: an undone correction gives back the iterate and the residual before it, and leaves the other "
          "columns alone", "[refinement][solver]") {
  for_each_system(952, [](std::mt19937& rng, const RowSparse& K, const RowBlock& B, const RowBlock& X_old) {
    const Eigen::Index n = B.rows(), m = B.cols();
    const RowBlock dx = random_matrix(rng, n, m, -0.1, 0.1);
    RowBlock R_old(n, m), R(n, m);
    residual_into(K, B, X_old, R_old);
    RowBlock X = X_old + dx;
    residual_into(K, B, X, R);
    const RowBlock X_new = X, R_new = R;
    // Every other column is undone, the last is finished (its residual zeroed) whatever else happens to it.
    std::vector<Eigen::Index> worse;
    std::vector<unsigned char> zeroed(static_cast<std::size_t>(m), 0);
    for (Eigen::Index j = 0; j < m; j += 2) worse.push_back(j);
    if (m > 1) zeroed.back() = 1;
    undo_corrections(K, dx, worse, zeroed, X, R);
    for (Eigen::Index j = 0; j < m; ++j) {
      INFO("column " << j);
      const bool undone = j % 2 == 0;
      const RowBlock& X_want = undone ? X_old : X_new;
      CHECK((X.col(j) - X_want.col(j)).cwiseAbs().maxCoeff() <= kRounding);
      if (zeroed[static_cast<std::size_t>(j)]) {
        CHECK(R.col(j).cwiseAbs().maxCoeff() == 0);
      } else {
        const RowBlock& R_want = undone ? R_old : R_new;
        const double scale = 1 + R_want.col(j).cwiseAbs().maxCoeff();
        CHECK((R.col(j) - R_want.col(j)).cwiseAbs().maxCoeff() <= kRounding * scale);
      }
    }
  });
}

TEST_CASE("parallel_rows: every row in exactly one part, and an exception of any part reaches the caller",
          "[refinement]") {
  for (const Eigen::Index n : {Eigen::Index(1), Eigen::Index(7), Eigen::Index(93), Eigen::Index(100003)})
    for (const int threads : {1, 3, 4}) {
      INFO("n " << n << ", threads " << threads);
      std::vector<int> seen(static_cast<std::size_t>(n), 0);
      std::vector<int> parts(static_cast<std::size_t>(threads), 0);
      // 8 columns: at 100 003 rows there are enough entries for every thread.
      parallel_rows(n, 8, threads, [&](Eigen::Index begin, Eigen::Index end, int part) {
        parts[static_cast<std::size_t>(part)] = 1;
        for (Eigen::Index i = begin; i < end; ++i) ++seen[static_cast<std::size_t>(i)];
      });
      CHECK(std::all_of(seen.begin(), seen.end(), [](int s) { return s == 1; }));
      const int used = static_cast<int>(std::count(parts.begin(), parts.end(), 1));
      CHECK(used == (n == 100003 ? threads : 1));
      for (int failing = 0; failing < threads; ++failing) {
        INFO("part " << failing << " throws");
        const auto run = [&] {
          parallel_rows(n, 8, threads, [&](Eigen::Index, Eigen::Index, int part) {
            if (part == failing) throw Error(Exit::software, "part " + std::to_string(part));
          });
        };
        if (failing < used)
          CHECK_THROWS_WITH(run(), "part " + std::to_string(failing));
        else
          CHECK_NOTHROW(run());
      }
    }
}
