#include "core/mpi_session.h"

#include <mpi.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cstdlib>
#include <thread>

#include "core/error.h"

namespace btf {

bool launched_by_mpi() {
    for (const char* var :
         {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "SLURM_STEP_NUM_TASKS"})
        if (const char* v = std::getenv(var)) return std::atoi(v) > 1;
    return false;
}

struct MpiSession::ThreadLimit {
    tbb::global_control control;
};

MpiSession::MpiSession() {
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
    if (provided < MPI_THREAD_SERIALIZED) {
        MPI_Finalize();
        throw Error(
            "MPI: this MPI library does not allow calls from more than one thread "
            "(MPI_THREAD_SERIALIZED)");
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    MPI_Comm node;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node);
    MPI_Comm_size(node, &local_ranks_);
    MPI_Comm_free(&node);
    threads_ = threads_per_rank(int(std::thread::hardware_concurrency()), local_ranks_);
    threads_limit_.reset(new ThreadLimit{
        tbb::global_control(tbb::global_control::max_allowed_parallelism, size_t(threads_))});
}

MpiSession::~MpiSession() {
    threads_limit_.reset();
    MPI_Finalize();
}

int threads_per_rank(int cores, int local_ranks) {
    return std::max(1, std::max(1, cores) / std::max(1, local_ranks));
}

void MpiSession::abort(int code) const {
    MPI_Abort(MPI_COMM_WORLD, code);
    std::exit(code);
}

}  // namespace btf
