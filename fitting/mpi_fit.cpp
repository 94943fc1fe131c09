#include "fitting/mpi_fit.h"

#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <limits>
#include <string>

#include "core/error.h"

namespace btf {

TensorTexture fit_packed_mpi(const MpiSession& session, const PackedTensor& pack,
                             std::vector<Direction> views, std::vector<Direction> lights,
                             const TuckerOptions& options, const PackedFitOptions& fit,
                             MpiFitReport* report) {
    using Clock = std::chrono::steady_clock;
    const int n = session.size();
    const size_t blocks = pack.block_count(), P = pack.pixels(), block = pack.block_pixels();
    // Rank r owns blocks [r·B/n, (r+1)·B/n): its pixels are one range of every image.
    const auto first_block = [&](int r) { return blocks * size_t(r) / size_t(n); };
    std::vector<int> counts(static_cast<size_t>(n)), displs(static_cast<size_t>(n));
    for (int r = 0; r < n; ++r) {
        const size_t p0 = std::min(P, first_block(r) * block);
        const size_t p1 = std::min(P, first_block(r + 1) * block);
        if (p1 - p0 > size_t(std::numeric_limits<int>::max()))
            throw Error("mpi fit: a rank's share of an image exceeds MPI's int count");
        counts[size_t(r)] = int(p1 - p0);
        displs[size_t(r)] = int(p0);
    }
    MpiFitReport rep;
    rep.blocks_begin = first_block(session.rank());
    rep.blocks_end = first_block(session.rank() + 1);
    const auto seconds = [](Clock::time_point t) {
        return std::chrono::duration<double>(Clock::now() - t).count();
    };

    StreamOptions so;
    so.memory = fit.memory;
    so.quiet = fit.quiet || session.rank() != 0;
    so.cancel = options.cancel;
    so.block_begin = rep.blocks_begin;
    so.block_end = rep.blocks_end;
    so.sum = [&](Eigen::MatrixXd& G) {
        const auto t0 = Clock::now();
        MPI_Allreduce(MPI_IN_PLACE, G.data(), int(G.size()), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
        rep.allreduce_seconds += seconds(t0);
    };
    so.gather = [&](float* images, size_t count) {
        const auto t0 = Clock::now();
        for (size_t k = 0; k < count; ++k)
            MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, images + k * P, counts.data(),
                           displs.data(), MPI_FLOAT, MPI_COMM_WORLD);
        rep.gather_seconds += seconds(t0);
    };
    so.max = [&](double v) {
        MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
        return v;
    };
    PackedSource src(pack, so);
    std::vector<std::pair<int, int>> missing;
    for (int v = 0; v < pack.views(); ++v)
        for (int l = 0; l < pack.lights(); ++l)
            if (!pack.present(v, l)) missing.emplace_back(v, l);
    TensorTexture t = fit_streamed(src, pack.width(), pack.height(), pack.channels(),
                                   std::move(views), std::move(lights), options, missing);
    rep.passes = src.passes();
    rep.read_wait_seconds = src.read_wait_seconds();
    if (report) *report = rep;
    return t;
}

}  // namespace btf
