#pragma once
// Row ranges of a large block operation on a few std::threads: the host's double work beside a device (residuals,
// refinements) and the Eigen backend's products.
#include <Eigen/Core>
#include <algorithm>
#include <exception>
#include <thread>
#include <vector>

namespace morphcl {

/// How many threads the host's row loops use: the cores, at most 8.
inline int host_threads() {
  return static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1u, 8u));
}

/// Runs body(begin, end, part) over `parts` contiguous ranges of the n rows, part 0 on the calling thread, when
/// n * columns entries pay for starting threads (tens of microseconds each, about one pass over 1e5 doubles);
/// otherwise body(0, n, 0) alone. The split depends only on n, columns and threads, so sums split by it round
/// alike from run to run. An exception of any part is rethrown here after all parts end (the first part's first).
template <class F>
void parallel_rows(Eigen::Index n, Eigen::Index columns, int threads, const F& body) {
  constexpr double kMinEntriesPerThread = 1e5;
  const double entries = static_cast<double>(n) * static_cast<double>(columns);
  const int parts = entries < kMinEntriesPerThread * threads ? 1 : threads;
  if (parts <= 1 || n < parts) {
    body(Eigen::Index(0), n, 0);
    return;
  }
  // An exception in a part (std::bad_alloc, or an Error of the body) is rethrown on the calling thread once every
  // part has finished, rather than ending the process from a thread.
  std::vector<std::exception_ptr> failed(static_cast<std::size_t>(parts));
  const auto run = [&](int t) {
    try {
      body(n * t / parts, n * (t + 1) / parts, t);
    } catch (...) {
      failed[static_cast<std::size_t>(t)] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < parts; ++t) pool.emplace_back(run, t);
  run(0);
  for (auto& thread : pool) thread.join();
  for (const auto& e : failed)
    if (e) std::rethrow_exception(e);
}

}  // namespace morphcl
