#include "fitting/data_tensor.h"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "fitting/block_kernels.h"

namespace btf {

std::vector<PixelRange> pixel_blocks(size_t pixels, size_t block) {
    std::vector<PixelRange> ranges;
    block = std::max<size_t>(block, 1);
    for (size_t b = 0; b < pixels; b += block) ranges.push_back({b, std::min(pixels, b + block)});
    return ranges;
}

namespace {

size_t checked_pixels(int views, int lights, int width, int height, int channels) {
    if (views <= 0 || lights <= 0 || width <= 0 || height <= 0 || channels <= 0)
        throw Error(fmt::format("invalid data tensor size: {} views, {} lights, {}x{}x{}", views,
                                lights, width, height, channels),
                    ErrorKind::Input);
    return size_t(width) * size_t(height) * size_t(channels);
}

size_t round_up_16(size_t n) {
    return (n + 15) / 16 * 16;
}

}  // namespace

DataTensor::DataTensor(int views, int lights, int width, int height, int channels,
                       size_t block_pixels)
    : DataTensor(views, lights, width, height, channels,
                 std::min(round_up_16(std::max<size_t>(block_pixels, 16)),
                          round_up_16(checked_pixels(views, lights, width, height, channels))),
                 ExactBlock{}) {}

DataTensor DataTensor::with_row_blocks(int views, int lights, int width, int height, int channels) {
    checked_pixels(views, lights, width, height, channels);
    return DataTensor(views, lights, width, height, channels, size_t(width) * size_t(channels),
                      ExactBlock{});
}

DataTensor::DataTensor(int views, int lights, int width, int height, int channels,
                       size_t block_pixels, ExactBlock)
    : views_(views), lights_(lights), width_(width), height_(height), channels_(channels) {
    pixels_ = checked_pixels(views, lights, width, height, channels);
    block_ = block_pixels;
    blocks_ = (pixels_ + block_ - 1) / block_;
    // Runs start on cache lines, one line more apart than the block: no 4 KiB aliasing of
    // rows. The floats past a block's end stay zero.
    stride_ = round_up_16(block_) + 16;
    data_ = FloatBuffer(blocks_ * size_t(lights) * size_t(views) * stride_);
    present_.assign(size_t(views) * size_t(lights), 1);
}

PixelRange DataTensor::block_range(size_t b) const {
    return {b * block_, std::min(pixels_, (b + 1) * block_)};
}

void DataTensor::set_image(int view, int light, const float* values) {
    for (size_t b = 0; b < blocks_; ++b) {
        const PixelRange r = block_range(b);
        std::copy(values + r.begin, values + r.end, run(b, view, light));
    }
}

void DataTensor::get_image(int view, int light, float* out) const {
    for (size_t b = 0; b < blocks_; ++b) {
        const PixelRange r = block_range(b);
        const float* src = run(b, view, light);
        std::copy(src, src + r.size(), out + r.begin);
    }
}

size_t DataTensor::missing_count() const {
    return size_t(std::count(present_.begin(), present_.end(), uint8_t(0)));
}

double DataTensor::max_abs(bool present_only) const {
    return tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, blocks_), 0.0,
        [&](const tbb::blocked_range<size_t>& r, double m) {
            for (size_t b = r.begin(); b < r.end(); ++b) {
                const size_t len = block_range(b).size();
                for (int v = 0; v < views_; ++v)
                    for (int l = 0; l < lights_; ++l) {
                        if (present_only && !present(v, l)) continue;
                        m = std::max(m, double(btf::max_abs(run(b, v, l), len)));
                    }
            }
            return m;
        },
        [](double a, double b) { return std::max(a, b); });
}

double DataTensor::energy() const {
    const size_t per_block = size_t(lights_) * size_t(views_) * stride_;
    return tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, blocks_, 8), 0.0,
        [&](const tbb::blocked_range<size_t>& r, double acc) {
            return acc + sum_squares(data_.data() + r.begin() * per_block, r.size() * per_block);
        },
        [](double a, double b) { return a + b; });
}

}  // namespace btf
