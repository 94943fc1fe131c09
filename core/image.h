// Image: a linear float image buffer (interleaved channels, row 0 at the top) with
// OpenImageIO read/write. Writes are atomic: a temporary file in the same folder, renamed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace btf {

/// Header attributes stored with an image (EXR header fields, e.g. "btf:view_theta_deg").
using AttributeValue = std::variant<int, double, std::string>;
using ImageAttributes = std::map<std::string, AttributeValue>;

class Image {
  public:
    Image() = default;
    Image(int width, int height, int channels, float fill = 0.0f);

    int width() const { return width_; }
    int height() const { return height_; }
    int channels() const { return channels_; }
    size_t pixel_count() const { return size_t(width_) * size_t(height_); }
    size_t size() const { return data_.size(); }
    bool empty() const { return data_.empty(); }

    float& at(int x, int y, int c) { return data_[index(x, y, c)]; }
    float at(int x, int y, int c) const { return data_[index(x, y, c)]; }
    float* data() { return data_.data(); }
    const float* data() const { return data_.data(); }
    std::vector<float>& values() { return data_; }
    const std::vector<float>& values() const { return data_; }

    size_t index(int x, int y, int c) const {
        return (size_t(y) * size_t(width_) + size_t(x)) * size_t(channels_) + size_t(c);
    }

  private:
    int width_ = 0, height_ = 0, channels_ = 0;
    std::vector<float> data_;
};

/// How to store a linear image.
enum class PixelFormat { Half, Float };

struct ImageWriteOptions {
    PixelFormat format = PixelFormat::Half;
    /// OpenImageIO compression name ("zip", "piz", "none", ...); empty: the format's default.
    std::string compression = "zip";
};

/// The largest image btfkit reads or keeps: 16384 pixels a side, 2^28 pixels (1 GiB of
/// floats per channel) and 16 channels. A header beyond them is refused before any pixel is
/// read (a 60000 x 60000 PNG is a few kilobytes on disk).
inline constexpr int kMaxImageSide = 16384;
inline constexpr int64_t kMaxImagePixels = int64_t(1) << 28;
inline constexpr int kMaxImageChannels = 16;

/// What an image file's header says, without its pixels.
struct ImageInfo {
    int width = 0, height = 0, channels = 0;
};

/// "W x H x C is larger than btfkit reads (...)" when the size is beyond the limits above (or
/// not positive), otherwise empty.
std::string image_size_problem(int64_t width, int64_t height, int64_t channels);

/// Opens an image file and reads its header only; the same errors as read_image, including
/// a size beyond the limits.
ImageInfo read_image_info(const std::filesystem::path& path);

/// Reads any format OpenImageIO knows, converting to linear float as stored
/// (no colour conversion). Throws btf::FileError for a missing file, btf::InputError naming
/// the file for one it cannot decode or whose header claims a size beyond the limits above
/// (checked before the pixels are read).
Image read_image(const std::filesystem::path& path, ImageAttributes* attributes = nullptr);

/// The same for a file's bytes already in memory (read once, e.g. to check their checksum):
/// `path` names the format (by its extension) and the file in messages.
Image read_image_bytes(const std::filesystem::path& path, std::string_view bytes);

/// Writes an image atomically (temporary name in the same folder, then rename), so a crash
/// never leaves a half-written file under `path`. Throws btf::Error naming the file
/// (btf::FileError when the file cannot be written).
void write_image(const std::filesystem::path& path, const Image& image,
                 const ImageAttributes& attributes = {}, const ImageWriteOptions& options = {});

/// Writes an 8-bit sRGB PNG preview of a linear image (to_srgb8, core/srgb.h), atomically.
void write_preview_png(const std::filesystem::path& path, const Image& image,
                       float exposure = 1.0f);

/// Writes already-encoded 8-bit pixels (e.g. a contact sheet) atomically as PNG.
void write_png8(const std::filesystem::path& path, int width, int height, int channels,
                const std::vector<uint8_t>& pixels);

}  // namespace btf
