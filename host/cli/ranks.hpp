#pragma once
// The ranks of an MPI run (`mpirun -n R morphcl METHOD ...`): which part of the run's frames this process makes,
// and how the ranks agree on the run's outcome. Without MPI in the build (MORPHCL_MPI), or in a process that no MPI
// launcher started, there is one rank and every function here is a no-op.
#include <string>

namespace morphcl::cli {

struct Ranks {
  int rank = 0, size = 1;              ///< this process's rank in the world, and the world's size
  int local_rank = 0, local_size = 1;  ///< the same among the ranks of this node
};
const Ranks& ranks();

/// Whether this build can run under mpirun (it was built with MPI).
bool built_with_mpi();

/// Starts MPI when the build has it and the environment says an MPI launcher started the process (OpenMPI's
/// OMPI_COMM_WORLD_SIZE, PMI_SIZE of MPICH and Slurm's PMI, PMIX_RANK); otherwise nothing. With several ranks on a
/// node and no POCL_MAX_PTHREAD_COUNT set, gives PoCL's CPU device the node's cores divided among them.
void start_ranks(int& argc, char**& argv);
/// Ends MPI if start_ranks started it.
void end_ranks();

/// Whether another rank has failed (asked at block boundaries, by the thread that started the ranks).
bool peer_failed();

/// Thrown at a block boundary when another rank has failed: this rank stops and leaves nothing complete-looking.
struct PeerFailed {};

/// The run's outcome, agreed by every rank: this rank's exit code (0, or its error's) and message, or that it
/// stopped because a peer failed. Collective: every rank calls it once, at the end. Returns the code and message of
/// the lowest failing rank, the message prefixed "rank K of R: " (code 0: every rank succeeded).
struct Outcome {
  int code = 0;
  std::string message;
};
Outcome agree_outcome(int code, const std::string& message, bool stopped_by_peer);

/// Rank 0's exit code, sent to every rank (after rank 0's closing step, the merge). Collective.
int share_rank0_code(int code);

}  // namespace morphcl::cli
