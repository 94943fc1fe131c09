#include "fitting/data_tensor.h"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>

#include "core/error.h"
#include "fitting/block_kernels.h"

namespace btf {

std::vector<PixelRange> pixel_blocks(size_t pixels, size_t block) {
    std::vector<PixelRange> ranges;
    block = std::max<size_t>(block, 1);
    for (size_t b = 0; b < pixels; b += block) ranges.push_back({b, std::min(pixels, b + block)});
    return ranges;
}

DataTensor::DataTensor(int views, int lights, int width, int height, int channels)
    : views_(views), lights_(lights), width_(width), height_(height), channels_(channels) {
    if (views <= 0 || lights <= 0 || width <= 0 || height <= 0 || channels <= 0)
        throw Error(fmt::format("invalid data tensor size: {} views, {} lights, {}x{}x{}", views,
                                lights, width, height, channels),
                    ErrorKind::Input);
    pixels_ = size_t(width) * size_t(height) * size_t(channels);
    data_.assign(size_t(views) * size_t(lights) * pixels_, 0.0f);
    present_.assign(size_t(views) * size_t(lights), 1);
}

size_t DataTensor::missing_count() const {
    return size_t(std::count(present_.begin(), present_.end(), uint8_t(0)));
}

double DataTensor::energy() const {
    return tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, data_.size(), 1 << 16), 0.0,
        [&](const tbb::blocked_range<size_t>& r, double acc) {
            return acc + sum_squares(data_.data() + r.begin(), r.size());
        },
        [](double a, double b) { return a + b; });
}

}  // namespace btf
