#include "fitting/packed_source.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <future>

#include "core/error.h"

namespace btf {

size_t physical_memory() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
    return pages > 0 && page > 0 ? size_t(pages) * size_t(page) : 0;
}

bool drops_behind(PageCacheUse use, uint64_t store_bytes, size_t budget, size_t physical) {
    if (use != PageCacheUse::Auto) return use == PageCacheUse::DropBehind;
    return physical <= budget || store_bytes > physical - budget;
}

size_t slab_blocks_for(const PackedTensor& pack, size_t memory) {
    // A slab holds each block as floats (runs a cache line longer than the block), and the
    // raw bytes of two slabs are in flight: the one unpacked and the one read ahead.
    const size_t samples = size_t(pack.views()) * size_t(pack.lights());
    const size_t floats = samples * (pack.block_pixels() + 16) * sizeof(float);
    const size_t per_block = floats + 2 * pack.block_bytes();
    return std::clamp<size_t>(memory / per_block, 1, pack.block_count());
}

PackedSource::PackedSource(const PackedTensor& pack, const StreamOptions& options)
    : pack_(pack),
      options_(options),
      begin_(std::min(options.block_begin, pack.block_count())),
      end_(std::min(options.block_end, pack.block_count())),
      slab_blocks_(slab_blocks_for(pack, options.memory)),
      start_(std::chrono::steady_clock::now()) {
    if (end_ < begin_) end_ = begin_;
    drop_behind_ = drops_behind(options.page_cache, uint64_t(pack.block_bytes()) * (end_ - begin_),
                                options.memory, physical_memory());
}

void PackedSource::set_fill(int view, int light, std::vector<float> image) {
    if (image.size() != pixels()) throw Error("set_fill: image size does not match the tensor");
    fills_[{view, light}] = std::move(image);
}

const std::vector<float>* PackedSource::fill(int view, int light) const {
    const auto it = fills_.find({view, light});
    return it == fills_.end() ? nullptr : &it->second;
}

void PackedSource::start_read(size_t slab, int buffer) {
    const size_t first = begin_ + slab * slab_blocks_;
    const size_t count = std::min(slab_blocks_, end_ - first);
    RawBlocks& raw = raw_[buffer];
    ahead_ = std::async(std::launch::async, [this, &raw, first, count] {
        pack_.read_blocks(first, count, raw, drop_behind_);
    });
    ahead_slab_ = slab;
    ahead_buffer_ = buffer;
}

void PackedSource::for_each_slab(const char* pass,
                                 const std::function<void(const DataTensor&, size_t)>& visit) {
    using Clock = std::chrono::steady_clock;
    check_cancel(options_.cancel, "fit");
    const auto t0 = Clock::now();
    const size_t n = slabs();
    // Two raw buffers: one being unpacked, one being filled by the background read. The
    // first slab may already be on its way (read ahead at the end of the last pass).
    if (n > 0 && ahead_slab_ != 0) {
        if (ahead_.valid()) ahead_.get();
        start_read(0, 0);
    }
    const bool peak = peak_pending_;
    for (size_t i = 0; i < n; ++i) {
        const auto w0 = Clock::now();
        ahead_.get();
        ahead_slab_ = size_t(-1);
        read_wait_ += std::chrono::duration<double>(Clock::now() - w0).count();
        const int buffer = ahead_buffer_;
        if (i + 1 < n)
            start_read(i + 1, 1 - buffer);
        else if (passes_ + 1 < options_.expected_passes)
            start_read(0, 1 - buffer);  // the next pass's first slab
        const size_t first = begin_ + i * slab_blocks_;
        const size_t count = std::min(slab_blocks_, end_ - first);
        const size_t pixels = std::min(pack_.pixels(), (first + count) * pack_.block_pixels()) -
                              first * pack_.block_pixels();
        if (slab_.pixels() != pixels) {
            slab_ = DataTensor();  // the old slab's memory goes first: never two at once
            slab_ = pack_.slab(first, count);
        }
        DataTensor& slab = slab_;
        const RawBlocks& raw = raw_[buffer];
        pack_.unpack(first, raw.data, raw.size, slab);
        bytes_read_ += raw.size;
        if (drop_behind_) pack_.drop_cached(first, count);  // where a direct read was refused
        const size_t p0 = first * pack_.block_pixels();
        // The slab is reused from the last pass, which marked the filled samples present.
        for (const auto& [vl, image] : fills_) slab.set_present(vl.first, vl.second, false);
        if (peak) peak_ = std::max(peak_, slab.max_abs(true));  // the store's samples only
        for (const auto& [vl, image] : fills_) {
            const int v = vl.first, l = vl.second;
            const std::vector<float>& img = image;
            tbb::parallel_for(size_t(0), slab.block_count(), [&](size_t b) {
                const PixelRange r = slab.block_range(b);
                std::copy(img.begin() + ptrdiff_t(p0 + r.begin),
                          img.begin() + ptrdiff_t(p0 + r.end), slab.run(b, v, l));
            });
        }
        for (const auto& [vl, image] : fills_) slab.set_present(vl.first, vl.second, true);
        visit(slab, p0);
        check_cancel(options_.cancel, "fit");
    }
    peak_pending_ = false;
    ++passes_;
    if (!options_.quiet) {
        const double s = std::chrono::duration<double>(Clock::now() - t0).count();
        const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
        const double gb = double(pack_.block_bytes()) * double(end_ - begin_) / 1e9;
        std::string eta;
        if (options_.expected_passes > passes_)
            eta = fmt::format(", ETA {:.0f} s",
                              elapsed / passes_ * (options_.expected_passes - passes_));
        fmt::print(stderr, "pass {}{} ({}): {} slabs, {:.1f} GB in {:.2f} s ({:.2f} GB/s){}\n",
                   passes_,
                   options_.expected_passes > 0 ? fmt::format(" of {}", options_.expected_passes)
                                                : std::string(),
                   pass, n, gb, s, s > 0 ? gb / s : 0.0, eta);
    }
}

}  // namespace btf
