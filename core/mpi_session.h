// An MPI session for the commands that share their work across ranks under mpirun/srun (the
// distributed fit, the distributed render-only capture), and how to tell whether this
// process was started that way. Built only when CMake finds MPI (BTF_HAVE_MPI).
#pragma once

#include <memory>

namespace btf {

/// Whether this process was started by mpirun/srun with more than one rank (from the
/// launcher's environment: OMPI_COMM_WORLD_SIZE, PMI_SIZE, PMIX_SIZE, SLURM_STEP_NUM_TASKS).
bool launched_by_mpi();

/// MPI_Init_thread on construction (MPI_THREAD_SERIALIZED: MPI is called from one thread at
/// a time, not always the main one), MPI_Finalize on destruction. While it lives, this
/// process's threads (oneTBB's) are limited to its share of the machine's cores: the cores
/// divided by the ranks on the same machine (MPI_COMM_TYPE_SHARED), so that ranks sharing a
/// machine do not run more threads than it has cores.
class MpiSession {
  public:
    MpiSession();
    ~MpiSession();
    MpiSession(const MpiSession&) = delete;
    MpiSession& operator=(const MpiSession&) = delete;
    int rank() const { return rank_; }
    int size() const { return size_; }
    /// Ranks on this machine (this one included), and the threads this rank may use.
    int local_ranks() const { return local_ranks_; }
    int threads() const { return threads_; }
    /// Ends every rank (a failure on one would leave the others waiting in a collective).
    [[noreturn]] void abort(int code) const;

  private:
    int rank_ = 0, size_ = 1, local_ranks_ = 1, threads_ = 1;
    struct ThreadLimit;  // oneTBB's global_control, kept out of this header
    std::unique_ptr<ThreadLimit> threads_limit_;
};

/// The threads each of `local_ranks` processes sharing `cores` cores may use (at least 1).
int threads_per_rank(int cores, int local_ranks);

}  // namespace btf
