#include "fitting/packed_source.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <future>

#include "core/error.h"

namespace btf {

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
}

void PackedSource::set_fill(int view, int light, std::vector<float> image) {
    if (image.size() != pixels()) throw Error("set_fill: image size does not match the tensor");
    fills_[{view, light}] = std::move(image);
}

const std::vector<float>* PackedSource::fill(int view, int light) const {
    const auto it = fills_.find({view, light});
    return it == fills_.end() ? nullptr : &it->second;
}

void PackedSource::for_each_slab(const char* pass,
                                 const std::function<void(const DataTensor&, size_t)>& visit) {
    using Clock = std::chrono::steady_clock;
    check_cancel(options_.cancel, "fit");
    const auto t0 = Clock::now();
    const size_t n = slabs();
    const auto range = [&](size_t i) {
        const size_t first = begin_ + i * slab_blocks_;
        return std::make_pair(first, std::min(slab_blocks_, end_ - first));
    };
    // Two raw buffers: one being unpacked, one being filled by the background read.
    std::vector<unsigned char> raw[2];
    std::future<void> ahead;
    const auto read = [&](size_t i) {
        const auto [first, count] = range(i);
        return std::async(std::launch::async, [this, &raw, i, first = first, count = count] {
            pack_.read_raw(first, count, raw[i % 2]);
        });
    };
    if (n > 0) ahead = read(0);
    DataTensor slab;  // reused while the slabs have the same size (all but the last may)
    bool peak = peak_pending_;
    for (size_t i = 0; i < n; ++i) {
        const auto w0 = Clock::now();
        ahead.get();
        read_wait_ += std::chrono::duration<double>(Clock::now() - w0).count();
        if (i + 1 < n) ahead = read(i + 1);
        const auto [first, count] = range(i);
        const size_t pixels = std::min(pack_.pixels(), (first + count) * pack_.block_pixels()) -
                              first * pack_.block_pixels();
        if (slab.pixels() != pixels) {
            slab = DataTensor();  // the old slab's memory goes first: never two at once
            slab = pack_.slab(first, count);
        }
        pack_.unpack(raw[i % 2], slab);
        bytes_read_ += raw[i % 2].size();
        const size_t p0 = first * pack_.block_pixels();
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
