// The ranks of an MPI run. MPI is called only from the thread that started it (MPI_THREAD_FUNNELED): the command's
// main thread, which also calls the frame sink where peer_failed() is asked.
#include "cli/ranks.hpp"

#include <algorithm>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#ifdef MORPHCL_WITH_MPI
#include <mpi.h>
#endif

namespace morphcl::cli {
namespace {

Ranks g_ranks;

#ifdef MORPHCL_WITH_MPI
bool g_started = false;
bool g_peer_failed = false;
constexpr int kFailedTag = 7301;  ///< a failing rank's notice to every other rank: its exit code

bool launched_by_mpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(name)) return true;
  return false;
}
#endif

}  // namespace

const Ranks& ranks() { return g_ranks; }

bool built_with_mpi() {
#ifdef MORPHCL_WITH_MPI
  return true;
#else
  return false;
#endif
}

void start_ranks(int& argc, char**& argv) {
#ifdef MORPHCL_WITH_MPI
  if (!launched_by_mpi()) return;
  int provided = 0;
  if (MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) return;
  g_started = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &g_ranks.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_ranks.size);
  MPI_Comm node = MPI_COMM_NULL;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, g_ranks.rank, MPI_INFO_NULL, &node);
  MPI_Comm_rank(node, &g_ranks.local_rank);
  MPI_Comm_size(node, &g_ranks.local_size);
  MPI_Comm_free(&node);
  // CPU devices share the node's cores: PoCL's pthread device would start a thread per core in every rank.
  if (g_ranks.local_size > 1 && !std::getenv("POCL_MAX_PTHREAD_COUNT")) {
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    const unsigned share = std::max(1u, cores / static_cast<unsigned>(g_ranks.local_size));
    setenv("POCL_MAX_PTHREAD_COUNT", std::to_string(share).c_str(), 0);
  }
#else
  (void)argc;
  (void)argv;
#endif
}

void end_ranks() {
#ifdef MORPHCL_WITH_MPI
  if (g_started) MPI_Finalize();
  g_started = false;
#endif
}

bool peer_failed() {
#ifdef MORPHCL_WITH_MPI
  if (!g_started || g_ranks.size == 1) return false;
  if (!g_peer_failed) {
    int flag = 0;
    MPI_Iprobe(MPI_ANY_SOURCE, kFailedTag, MPI_COMM_WORLD, &flag, MPI_STATUS_IGNORE);
    g_peer_failed = flag != 0;
  }
  return g_peer_failed;
#else
  return false;
#endif
}

Outcome agree_outcome(int code, const std::string& message, bool stopped_by_peer) {
#ifdef MORPHCL_WITH_MPI
  if (!g_started || g_ranks.size == 1) return {code, message};
  const int size = g_ranks.size, rank = g_ranks.rank;
  int mine = stopped_by_peer ? -1 : code;  // -1: stopped because a peer failed
  // A failing rank tells every other rank at once, so that they stop at their next block instead of finishing.
  std::vector<MPI_Request> sends;
  if (mine > 0) {
    sends.resize(static_cast<std::size_t>(size - 1));
    std::size_t k = 0;
    for (int r = 0; r < size; ++r)
      if (r != rank) MPI_Isend(&mine, 1, MPI_INT, r, kFailedTag, MPI_COMM_WORLD, &sends[k++]);
  }
  std::vector<int> codes(static_cast<std::size_t>(size));
  MPI_Allgather(&mine, 1, MPI_INT, codes.data(), 1, MPI_INT, MPI_COMM_WORLD);
  // Every notice sent is received, whether or not this rank saw it in time.
  for (int r = 0; r < size; ++r) {
    if (r == rank || codes[static_cast<std::size_t>(r)] <= 0) continue;
    int notice = 0;
    MPI_Recv(&notice, 1, MPI_INT, r, kFailedTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  }
  if (!sends.empty()) MPI_Waitall(static_cast<int>(sends.size()), sends.data(), MPI_STATUSES_IGNORE);
  const auto first = std::find_if(codes.begin(), codes.end(), [](int c) { return c > 0; });
  if (first == codes.end()) {
    // Stopped without a failing rank cannot happen (a notice comes only from a failure); say so if it does.
    if (std::find(codes.begin(), codes.end(), -1) != codes.end()) return {70, "a rank stopped without a cause"};
    return {0, ""};
  }
  const int origin = static_cast<int>(first - codes.begin());
  int length = rank == origin ? static_cast<int>(message.size()) : 0;
  MPI_Bcast(&length, 1, MPI_INT, origin, MPI_COMM_WORLD);
  std::string text = rank == origin ? message : std::string(static_cast<std::size_t>(length), '\0');
  MPI_Bcast(text.data(), length, MPI_CHAR, origin, MPI_COMM_WORLD);
  return {*first, "MPI rank " + std::to_string(origin) + " of " + std::to_string(size) + " (shard " +
                      std::to_string(origin + 1) + "/" + std::to_string(size) + "): " + text};
#else
  (void)stopped_by_peer;
  return {code, message};
#endif
}

int share_rank0_code(int code) {
#ifdef MORPHCL_WITH_MPI
  if (g_started && g_ranks.size > 1) MPI_Bcast(&code, 1, MPI_INT, 0, MPI_COMM_WORLD);
#endif
  return code;
}

}  // namespace morphcl::cli
