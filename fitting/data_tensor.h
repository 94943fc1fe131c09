// DataTensor: the BTF data tensor D (pixels × views × lights) in float32, held once, with a
// presence mask for samples that were never captured. Stored as a sequence of pixel blocks
// — the unit an out-of-core source would stream — and inside a block, for each view, the
// lights' runs of that block one after another: the light mode (truncated first, see
// tucker.h) reads each view's lights as one contiguous panel.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "fitting/float_buffer.h"

namespace btf {

/// A half-open range of pixel indices [begin, end) inside one image.
struct PixelRange {
    size_t begin = 0, end = 0;
    size_t size() const { return end - begin; }
};

/// Splits [0, pixels) into consecutive ranges of at most `block` pixels.
std::vector<PixelRange> pixel_blocks(size_t pixels, size_t block);

/// D[v, l, p], where "pixel" counts texel × channel values (texel-major, channels
/// interleaved as in btf::Image). Memory: block b, view v, light l, then the block's pixels;
/// runs are run_stride() floats apart (a little more than the block, so rows do not alias
/// in the cache) and zero past the block's end.
class DataTensor {
  public:
    static constexpr size_t kDefaultBlock = 512;

    DataTensor() = default;
    /// All samples start present and zero. `block_pixels` is rounded up to a multiple of 16.
    DataTensor(int views, int lights, int width, int height, int channels,
               size_t block_pixels = kDefaultBlock);
    /// All samples present and zero, with one image row (width × channels values) per block:
    /// the layout a strided (views, lights, height, width, channels) array can view, as the
    /// Python module's Dataset.data does. Fits as fast as the default blocks while a row
    /// holds about kDefaultBlock values; much wider rows make the passes' working sets larger.
    static DataTensor with_row_blocks(int views, int lights, int width, int height, int channels);

    int views() const { return views_; }
    int lights() const { return lights_; }
    int width() const { return width_; }
    int height() const { return height_; }
    int channels() const { return channels_; }
    /// Values per image: width × height × channels.
    size_t pixels() const { return pixels_; }

    size_t block_pixels() const { return block_; }
    /// True when each block is one image row: block b is row b, and value (x, c) of a row
    /// sits at x × channels + c of the block's runs.
    bool row_blocks() const { return block_ == size_t(width_) * size_t(channels_); }
    size_t block_count() const { return blocks_; }
    PixelRange block_range(size_t b) const;
    /// Floats between consecutive runs of a block; run i of block b is sample_run(v, l).
    size_t run_stride() const { return stride_; }
    /// Index of sample (view, light)'s run among the views × lights runs of a block.
    size_t sample_run(int view, int light) const { return index(view, light); }
    /// Floats between the runs of consecutive views in a block (same light).
    size_t view_row_stride() const { return stride_ * size_t(lights_); }
    /// Floats between the runs of consecutive lights in a block (same view).
    size_t light_row_stride() const { return stride_; }
    /// The run of sample (view, light) in block b: block_range(b).size() values.
    float* run(size_t b, int view, int light) { return data_.data() + run_offset(b, view, light); }
    const float* run(size_t b, int view, int light) const {
        return data_.data() + run_offset(b, view, light);
    }

    /// Block b's memory: block_floats() contiguous floats (all its runs, padding included).
    const float* block_data(size_t b) const { return data_.data() + run_offset(b, 0, 0); }
    size_t block_floats() const { return size_t(lights_) * size_t(views_) * stride_; }

    float& at(int view, int light, size_t p) { return run(p / block_, view, light)[p % block_]; }
    float at(int view, int light, size_t p) const {
        return run(p / block_, view, light)[p % block_];
    }
    /// Copies an image of pixels() values in or out.
    void set_image(int view, int light, const float* values);
    void get_image(int view, int light, float* out) const;

    bool present(int view, int light) const { return present_[index(view, light)] != 0; }
    void set_present(int view, int light, bool present) {
        present_[index(view, light)] = present ? 1 : 0;
    }
    size_t missing_count() const;

    /// Sum of squares of all values, in double: one parallel read of the tensor.
    double energy() const;
    /// The largest |value| (the PSNR reference), over the present samples only or over all
    /// (filled ones included).
    double max_abs(bool present_only) const;
    /// Floats held, padding included.
    size_t stored_floats() const { return data_.size(); }

  private:
    struct ExactBlock {};
    DataTensor(int views, int lights, int width, int height, int channels, size_t block_pixels,
               ExactBlock);
    size_t index(int view, int light) const { return size_t(view) * lights_ + size_t(light); }
    size_t run_offset(size_t b, int view, int light) const {
        return (b * size_t(lights_) * size_t(views_) + index(view, light)) * stride_;
    }

    int views_ = 0, lights_ = 0, width_ = 0, height_ = 0, channels_ = 0;
    size_t pixels_ = 0, block_ = 0, blocks_ = 0, stride_ = 0;
    FloatBuffer data_;
    std::vector<uint8_t> present_;
};

}  // namespace btf
