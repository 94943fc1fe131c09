// PackedSource: a TensorSource that streams a packed tensor store (fitting/packed_tensor.h)
// pass by pass in slabs of consecutive blocks sized to a memory budget, reading the next
// slab on a background thread (pread) while the fit computes on the current one. Samples
// the store lacks are supplied as filled images (tensor completion out of core).
#pragma once

#include <chrono>
#include <future>
#include <map>
#include <utility>
#include <vector>

#include "core/cancel.h"
#include "fitting/packed_tensor.h"
#include "fitting/tensor_source.h"

namespace btf {

/// What a stream leaves in the page cache. A store the cache can hold next to the fit is
/// kept (later passes read memory); a larger one is dropped behind each slab, so its passes
/// do not evict everything else the machine caches — they read the disk either way.
enum class PageCacheUse { Auto, Keep, DropBehind };

/// The machine's physical memory in bytes (0 when unknown).
size_t physical_memory();

/// Auto's choice: drop behind when the store does not fit in the memory the fit leaves free.
bool drops_behind(PageCacheUse use, uint64_t store_bytes, size_t budget, size_t physical);

struct StreamOptions {
    /// Bytes the streamed slabs may hold (the slab being computed on and the one being read).
    size_t memory = size_t(1) << 30;
    /// This process's blocks [block_begin, block_end) (MPI ranks); all by default.
    size_t block_begin = 0, block_end = size_t(-1);
    /// Passes the caller expects (for the ETA); 0 leaves the ETA out.
    int expected_passes = 0;
    /// How processes sharing the store combine their parts (MPI); see TensorSource.
    std::function<void(Eigen::MatrixXd&)> sum;
    std::function<void(float*, size_t)> gather;
    std::function<double(double)> max;
    PageCacheUse page_cache = PageCacheUse::Auto;
    bool quiet = false;
    CancelCheck cancel;
};

/// Blocks per slab that keep a slab and a read-ahead buffer within `memory` (at least 1).
size_t slab_blocks_for(const PackedTensor& pack, size_t memory);

class PackedSource final : public TensorSource {
  public:
    PackedSource(const PackedTensor& pack, const StreamOptions& options);

    int views() const override { return pack_.views(); }
    int lights() const override { return pack_.lights(); }
    size_t pixels() const override { return pack_.pixels(); }
    void for_each_slab(const char* pass,
                       const std::function<void(const DataTensor&, size_t)>& visit) override;
    void sum(Eigen::MatrixXd& gram) override {
        if (options_.sum) options_.sum(gram);
    }
    void gather(float* images, size_t count) override {
        if (options_.gather) options_.gather(images, count);
    }
    double max(double value) override { return options_.max ? options_.max(value) : value; }

    /// The values of a sample the store lacks (pixels() values), used in every later pass.
    void set_fill(int view, int light, std::vector<float> image);
    const std::vector<float>* fill(int view, int light) const;
    /// Starts tracking the largest |value| of the store's present samples in the next pass.
    void track_peak() { peak_pending_ = true, peak_ = 0; }
    double peak() const { return peak_; }

    size_t slab_blocks() const { return slab_blocks_; }
    bool dropping_behind() const { return drop_behind_; }
    size_t memory_budget() const { return options_.memory; }
    size_t slabs() const { return (end_ - begin_ + slab_blocks_ - 1) / slab_blocks_; }
    int passes() const { return passes_; }
    /// Seconds spent waiting for reads, and bytes read, over all passes.
    double read_wait_seconds() const { return read_wait_; }
    uint64_t bytes_read() const { return bytes_read_; }
    void set_expected_passes(int n) { options_.expected_passes = n; }

  private:
    /// Reads slab `slab` of this pass into raw_[buffer] on a background thread (ahead_).
    void start_read(size_t slab, int buffer);

    const PackedTensor& pack_;
    StreamOptions options_;
    size_t begin_, end_, slab_blocks_;
    bool drop_behind_;
    std::map<std::pair<int, int>, std::vector<float>> fills_;
    bool peak_pending_ = false;
    double peak_ = 0, read_wait_ = 0;
    uint64_t bytes_read_ = 0;
    int passes_ = 0;
    std::chrono::steady_clock::time_point start_;
    // Kept from pass to pass (the budget holds them): the slab computed on, and the raw
    // bytes of two slabs — the one unpacked and the one being read. ahead_ is declared
    // after raw_, so a read in flight ends before its buffer goes.
    DataTensor slab_;
    RawBlocks raw_[2];
    std::future<void> ahead_;
    size_t ahead_slab_ = size_t(-1);
    int ahead_buffer_ = 0;
};

}  // namespace btf
