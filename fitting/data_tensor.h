// DataTensor: the BTF data tensor D (pixels × views × lights) in float32, held once, with a
// presence mask for samples that were never captured. Each (view, light) image is one
// contiguous run of pixels, so the mode kernels can walk it in pixel blocks.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace btf {

/// A half-open range of pixel indices [begin, end) inside one image.
struct PixelRange {
    size_t begin = 0, end = 0;
    size_t size() const { return end - begin; }
};

/// Splits [0, pixels) into consecutive ranges of at most `block` pixels.
std::vector<PixelRange> pixel_blocks(size_t pixels, size_t block);

/// D[v, l, p]: memory order view, light, pixel (p fastest); "pixel" counts texel × channel
/// values (texel-major, channels interleaved as in btf::Image).
class DataTensor {
public:
    DataTensor() = default;
    /// All samples start present and zero.
    DataTensor(int views, int lights, int width, int height, int channels);

    int views() const { return views_; }
    int lights() const { return lights_; }
    int width() const { return width_; }
    int height() const { return height_; }
    int channels() const { return channels_; }
    /// Values per image: width × height × channels.
    size_t pixels() const { return pixels_; }
    size_t size() const { return data_.size(); }

    /// The contiguous image of sample (view, light).
    float* image(int view, int light) { return data_.data() + offset(view, light); }
    const float* image(int view, int light) const { return data_.data() + offset(view, light); }
    float* data() { return data_.data(); }
    const float* data() const { return data_.data(); }
    float& at(int view, int light, size_t p) { return data_[offset(view, light) + p]; }
    float at(int view, int light, size_t p) const { return data_[offset(view, light) + p]; }

    /// Distance in floats between the images of consecutive views (same light).
    size_t view_stride() const { return size_t(lights_) * pixels_; }
    /// Distance in floats between the images of consecutive lights (same view).
    size_t light_stride() const { return pixels_; }

    bool present(int view, int light) const { return present_[index(view, light)] != 0; }
    void set_present(int view, int light, bool present) {
        present_[index(view, light)] = present ? 1 : 0;
    }
    size_t missing_count() const;

    /// Sum of squares of all values, in double, read in parallel.
    double energy() const;

private:
    size_t index(int view, int light) const { return size_t(view) * lights_ + size_t(light); }
    size_t offset(int view, int light) const { return index(view, light) * pixels_; }

    int views_ = 0, lights_ = 0, width_ = 0, height_ = 0, channels_ = 0;
    size_t pixels_ = 0;
    std::vector<float> data_;
    std::vector<uint8_t> present_;
};

}  // namespace btf
