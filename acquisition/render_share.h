// RenderShare: a render-only capture shared with other processes (acquisition/mpi_render.h
// shares it across the ranks of an MPI job). The process that owns the dataset still
// writes, checksums and journals every sample, in the run's order; the others only render
// their share of the pairs and hand the pictures over, so the dataset is byte-identical to
// one rendered by a single process.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "acquisition/camera.h"
#include "core/image.h"

namespace btf {

/// A picture taken (and the directions the camera measured, when it measures them), or the
/// last camera failure after every attempt failed.
struct RenderedSample {
    Image image;  ///< empty when every attempt failed
    std::optional<MeasuredDirections> measured;
    std::string failure;  ///< the last camera error then
};

class RenderShare {
  public:
    virtual ~RenderShare() = default;
    /// Once per run, before any sample: the run's pending requests, in the order in which
    /// they are recorded (index i below is a position in this list).
    virtual void begin(const std::vector<CaptureRequest>& pending) = 0;
    /// Whether pending request `index` is captured by this process.
    virtual bool renders_here(size_t index) const = 0;
    /// Request `index`, rendered elsewhere; blocks until it arrives. Called in increasing
    /// order of index for the requests not rendered here, from one thread at a time.
    virtual RenderedSample receive(size_t index) = 0;
};

}  // namespace btf
