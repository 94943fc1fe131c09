// An MPI session for the commands that share their work across ranks under mpirun/srun (the
// distributed fit, the distributed render-only capture), and how to tell whether this
// process was started that way. Built only when CMake finds MPI (BTF_HAVE_MPI).
#pragma once

namespace btf {

/// Whether this process was started by mpirun/srun with more than one rank (from the
/// launcher's environment: OMPI_COMM_WORLD_SIZE, PMI_SIZE, PMIX_SIZE, SLURM_STEP_NUM_TASKS).
bool launched_by_mpi();

/// MPI_Init_thread on construction (MPI_THREAD_SERIALIZED: MPI is called from one thread at
/// a time, not always the main one), MPI_Finalize on destruction.
class MpiSession {
  public:
    MpiSession();
    ~MpiSession();
    MpiSession(const MpiSession&) = delete;
    MpiSession& operator=(const MpiSession&) = delete;
    int rank() const { return rank_; }
    int size() const { return size_; }
    /// Ends every rank (a failure on one would leave the others waiting in a collective).
    [[noreturn]] void abort(int code) const;

  private:
    int rank_ = 0, size_ = 1;
};

}  // namespace btf
