// The render-only capture shared across the ranks of an MPI job (`mpirun -np N btf capture
// --no-rig ...`): rank 0 owns the dataset (creates or resumes it, and writes, checksums and
// journals every sample in order, as one process would); rank r renders the pending pairs
// i with i % N == r, and ranks 1..N-1 send their pictures to rank 0. The dataset is
// byte-identical to a single process's. Requests travel as raw bytes: the ranks run the
// same btf build on the same architecture. Built only with MPI (BTF_HAVE_MPI).
#pragma once

#include <cstddef>
#include <filesystem>
#include <vector>

#include "acquisition/capture_runner.h"
#include "acquisition/render_share.h"
#include "core/mpi_session.h"

namespace btf {

/// Rank 0's side.
class MpiRenderShare final : public RenderShare {
  public:
    explicit MpiRenderShare(const MpiSession& session);
    void begin(const std::vector<CaptureRequest>& pending) override;
    bool renders_here(size_t index) const override;
    RenderedSample receive(size_t index) override;
    /// After rank 0's run, whatever its outcome: when the run never handed out requests
    /// (nothing was pending, or it failed before), tells the other ranks there is nothing to
    /// render. Returns true when the other ranks end by themselves, false when some still
    /// hold pictures rank 0 will not take (a stopped or failed run): then abort the job.
    bool finish();

  private:
    const MpiSession& session_;
    bool begun_ = false;
    size_t pending_ = 0, expected_ = 0, received_ = 0;
};

struct MpiRenderReport {
    size_t rendered = 0, failed = 0;  ///< this rank's share
    double seconds = 0;
};

/// Ranks 1..N-1: waits for rank 0's requests, then renders this rank's share with the
/// camera of the capture in `dir` (its capture.yaml, written before the requests go out),
/// in parallel, retrying the camera as the capture says (options give the log and the
/// wait between tries), and sends the pictures to rank 0 in order.
MpiRenderReport render_share_of_rank(const MpiSession& session, const std::filesystem::path& dir,
                                     const CaptureOptions& options);

}  // namespace btf
