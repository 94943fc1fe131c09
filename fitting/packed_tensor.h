// The packed tensor store: a dataset's data tensor written once, beside its images, in the
// order the fit reads it — pixel blocks, and in each block the (view, light) runs view-major —
// as half or single floats, so that a fit reads one file sequentially instead of decoding
// every image, and can stream it block range by block range when it exceeds memory.
//
// File DIR/tensor.pack (little-endian):
//   "BTFPACK\0" u32 version(=1) u32 dtype (0 = f32, 1 = f16) u32 exact (1: every value
//   equals the image's; 0: half float rounded float images) u32 zero
//   i32 views lights width height channels
//   u64 block (values per run), u64 blocks, u64 data offset, u64 source (a hash of the
//   manifest's dimensions and captured files' checksums: a stale pack is detected)
//   u8 present[views·lights]   u64 checksum per block   u64 checksum of the header before it
//   zero padding to the data offset (a multiple of 4096), then block b at data offset +
//   b · views·lights·block values; the last block's runs are zero past the image's end,
//   samples never captured are zero.
// Packing goes through a temporary file (tensor.pack.partial, with tensor.pack.progress),
// batch by batch of images; an interrupted pack resumes at its first unfinished batch.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/cancel.h"
#include "dataset/dataset.h"
#include "fitting/data_tensor.h"

namespace btf {

inline constexpr const char* kPackedTensorFile = "tensor.pack";

enum class PackDtype { Float, Half };

struct PackOptions {
    PackDtype dtype = PackDtype::Half;
    /// Values per run (rounded up to a multiple of 16).
    size_t block = DataTensor::kDefaultBlock;
    /// Bytes of decoded images held at once (the transpose's batch); at least one image.
    size_t memory = size_t(1) << 30;
    /// Check each image's bytes against the manifest's checksum as they are read (each file
    /// read once; btf::ChecksumMismatch naming the first that differs).
    bool checksums = false;
    bool quiet = false;
    CancelCheck cancel;
};

struct PackReport {
    std::filesystem::path file;
    size_t images = 0;           ///< images decoded by this run
    size_t batches = 0;          ///< batches of the whole pack
    size_t batches_resumed = 0;  ///< batches an earlier, interrupted run had finished
    uint64_t bytes = 0;          ///< size of the pack file
    bool exact = true;           ///< every value equals the image's (no half rounding)
    double seconds = 0;
};

/// Packs DIR's captured images into DIR/tensor.pack (atomically; resumes an interrupted
/// pack of the same dataset and settings). Image errors are those of load_dataset_tensor.
PackReport pack_dataset(const Dataset& dataset, const PackOptions& options);

/// Writes a pack of a tensor that is not a dataset's (benchmarks, tests): every sample present;
/// `fill(b, runs)` gives block b's views × lights runs of `block` values each (view-major,
/// the last block's zero past the image's end). Atomic; source hash 0.
void write_packed_tensor(const std::filesystem::path& file, int views, int lights, int width,
                         int height, int channels, PackDtype dtype, size_t block,
                         const std::function<void(size_t, float*)>& fill);

/// The hash of what a pack is made from: the dimensions and the captured files' checksums.
uint64_t pack_source_hash(const Dataset& dataset);

/// The bytes of a range of blocks as read from a store: `data` points at the first block
/// inside `storage`, which begins earlier for a direct read (from a 4 KiB boundary).
/// Reused from read to read: storage only grows.
struct RawBlocks {
    std::vector<unsigned char> storage;
    const unsigned char* data = nullptr;
    size_t size = 0;
};

/// An open pack file (read with pread from any thread).
class PackedTensor {
  public:
    /// Reads and checks the header: magic, version, dimensions against the file's size (before
    /// anything is allocated) and the header's checksum. InputError naming the file otherwise.
    explicit PackedTensor(const std::filesystem::path& file);
    ~PackedTensor();
    PackedTensor(const PackedTensor&) = delete;
    PackedTensor& operator=(const PackedTensor&) = delete;

    const std::filesystem::path& file() const { return file_; }
    int views() const { return views_; }
    int lights() const { return lights_; }
    int width() const { return width_; }
    int height() const { return height_; }
    int channels() const { return channels_; }
    size_t pixels() const { return size_t(width_) * size_t(height_) * size_t(channels_); }
    size_t block_pixels() const { return block_; }
    size_t block_count() const { return blocks_; }
    PackDtype dtype() const { return dtype_; }
    /// Every value equals its image's (float, or half of half-float images).
    bool exact() const { return exact_; }
    uint64_t source() const { return source_; }
    bool present(int view, int light) const {
        return present_[size_t(view) * size_t(lights_) + size_t(light)] != 0;
    }
    /// Bytes of one block in the file.
    size_t block_bytes() const;
    /// Bytes of the data (all blocks).
    uint64_t data_bytes() const { return uint64_t(block_bytes()) * blocks_; }

    /// Reads the bytes of blocks [first, first + count) into `raw` (resized); one pread.
    void read_raw(size_t first, size_t count, std::vector<unsigned char>& raw) const;
    /// Reads blocks [first, first + count) into `raw`. `direct` bypasses the page cache
    /// (O_DIRECT: the disk writes into `raw` itself, no copy on the CPU, nothing cached) and
    /// reads through the cache where the filesystem does not allow that (tmpfs).
    void read_blocks(size_t first, size_t count, RawBlocks& raw, bool direct) const;
    /// Asks the kernel to drop blocks [first, first + count) from the page cache (a store
    /// larger than memory read pass after pass: what was read is not kept at the expense of
    /// other files; the next read of them comes from the disk).
    void drop_cached(size_t first, size_t count) const;
    void drop_cached() const { drop_cached(0, blocks_); }
    /// A DataTensor of blocks [first, first + count) — `block_pixels()` per block, the last
    /// one shorter — for `raw` as read_raw gave it, with the pack's presence mask.
    DataTensor slab(size_t first, size_t count) const;
    /// Fills `slab` (from slab()) with the `bytes` of whole blocks at `raw`, blocks `first`
    /// on, each checked against its checksum first (InputError naming the file and block).
    void unpack(size_t first, const unsigned char* raw, size_t bytes, DataTensor& slab) const;
    void unpack(size_t first, const std::vector<unsigned char>& raw, DataTensor& slab) const {
        unpack(first, raw.data(), raw.size(), slab);
    }
    /// The whole tensor in memory (the layout load_dataset_tensor gives, this pack's blocks).
    DataTensor load(bool quiet = true) const;
    /// Blocks whose checksum does not match (empty: intact).
    std::vector<size_t> damaged_blocks() const;

  private:
    /// InputError unless `bytes` (block b as read) match b's checksum.
    void check_block(size_t b, const unsigned char* bytes) const;

    std::filesystem::path file_;
    int fd_ = -1;
    int direct_fd_ = -1;  ///< the file opened with O_DIRECT (-1: the filesystem refused)
    mutable std::atomic<bool> direct_ok_{true};
    int views_ = 0, lights_ = 0, width_ = 0, height_ = 0, channels_ = 0;
    size_t block_ = 0, blocks_ = 0;
    uint64_t data_offset_ = 0, source_ = 0;
    PackDtype dtype_ = PackDtype::Half;
    bool exact_ = true;
    std::vector<uint8_t> present_;
    std::vector<uint64_t> sums_;
};

/// Opens DIR/tensor.pack if it exists and was made from the dataset as it is now; nullptr
/// when there is none, InputError when it is stale or damaged in its header.
std::unique_ptr<PackedTensor> open_current_pack(const Dataset& dataset);

/// What `dataset verify` says about DIR/tensor.pack: empty when there is no pack, otherwise
/// one line; `ok` false when it is stale or a block is damaged.
struct PackVerdict {
    bool exists = false, ok = true;
    std::string line;
};
PackVerdict verify_pack(const Dataset& dataset);

/// Writes data.npy (float32 views × lights × height × width × channels, NaN where not
/// captured) from the pack, one pass over it in slabs of about `memory` bytes.
void export_pack_npy(const PackedTensor& pack, const std::filesystem::path& file,
                     size_t memory = size_t(512) << 20);

}  // namespace btf
