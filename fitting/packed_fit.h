// Fitting a TensorTexture from a packed tensor store: in memory when the tensor fits the
// budget, otherwise out of core — every pass streams the store (PackedSource), samples the
// store lacks are completed with their filled images held beside the model.
#pragma once

#include <vector>

#include "core/direction.h"
#include "fitting/packed_source.h"
#include "fitting/tensor_texture.h"

namespace btf {

/// Bytes a fit in memory needs for the tensor (the DataTensor's floats, padding included).
size_t in_memory_tensor_bytes(int views, int lights, size_t pixels, size_t block);

/// Half the machine's physical memory: the default budget.
size_t default_memory_budget();

struct PackedFitOptions {
    size_t memory = default_memory_budget();
    /// Stream even when the tensor would fit the budget (tests, benchmarks).
    bool force_stream = false;
    /// What a streamed fit leaves in the page cache (see PageCacheUse).
    PageCacheUse page_cache = PageCacheUse::Auto;
    bool quiet = false;
};

struct PackedFitReport {
    bool streamed = false;
    size_t slab_blocks = 0, slabs = 0;
    int passes = 0;
    bool dropped_behind = false;
    double read_wait_seconds = 0;
    uint64_t bytes_read = 0;
};

/// Fits the packed tensor. Completion of missing samples follows fit_with_completion's
/// iteration (mean of the captured images sharing the view or light to start, then fit →
/// reconstruct → refill until the change is below the tolerance).
TensorTexture fit_packed(const PackedTensor& pack, std::vector<Direction> views,
                         std::vector<Direction> lights, const TuckerOptions& options,
                         const PackedFitOptions& fit, PackedFitReport* report = nullptr);

/// The out-of-core fit through a given source (a rank's share of the store under MPI).
TensorTexture fit_streamed(PackedSource& source, int width, int height, int channels,
                           std::vector<Direction> views, std::vector<Direction> lights,
                           const TuckerOptions& options, std::vector<std::pair<int, int>> missing);

}  // namespace btf
