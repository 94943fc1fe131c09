// The distributed fit with MPI: each rank streams its own range of the packed store's pixel
// blocks, the mode Grams are summed with MPI_Allreduce, the basis images (and completion's
// filled images) are gathered with MPI_Allgatherv, so every rank ends with the whole model;
// rank 0 writes it. Built only when CMake finds MPI (BTF_HAVE_MPI).
#pragma once

#include <vector>

#include "core/direction.h"
#include "core/mpi_session.h"
#include "fitting/packed_fit.h"

namespace btf {

struct MpiFitReport {
    size_t blocks_begin = 0, blocks_end = 0;  ///< this rank's blocks
    int passes = 0;
    double allreduce_seconds = 0, gather_seconds = 0, read_wait_seconds = 0;
};

/// The fit of `pack` shared by the session's ranks; every rank returns the whole model.
TensorTexture fit_packed_mpi(const MpiSession& session, const PackedTensor& pack,
                             std::vector<Direction> views, std::vector<Direction> lights,
                             const TuckerOptions& options, const PackedFitOptions& fit,
                             MpiFitReport* report = nullptr);

}  // namespace btf
