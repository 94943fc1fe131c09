// Generic operations on float images for previews and reports: channel selection, box
// resizing, differences (RMSE, error heat maps) and contact sheets of 8-bit tiles.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "core/image.h"

namespace btf {

/// The first three channels; an image with fewer repeats its last channel.
Image rgb_channels(const Image& image);

/// The image resized to width × height with a box filter: each output texel is the mean of
/// the input texels it covers (at least one).
Image box_resize(const Image& image, int width, int height);

/// Root-mean-square difference over every value. Throws btf::Error if the sizes differ.
double image_rmse(const Image& a, const Image& b);

/// |a − b| averaged over channels as 8-bit RGB, black → red → yellow → white, with `scale`
/// (and above) white. Throws btf::Error if the sizes differ.
std::vector<uint8_t> error_heatmap(const Image& a, const Image& b, double scale);

/// A white 8-bit RGB page of columns × rows equal tiles, `gap` pixels apart and around.
class TileSheet {
  public:
    TileSheet(int columns, int rows, int tile_width, int tile_height, int gap = 2);
    int width() const { return width_; }
    int height() const { return height_; }
    /// width × height × 3 bytes, row 0 at the top.
    const std::vector<uint8_t>& pixels() const { return pixels_; }

    /// Tile (column, row) shows `image` box-resized to the tile, in sRGB.
    void draw(int column, int row, const Image& image);
    /// Tile (column, row) in one grey level.
    void fill(int column, int row, uint8_t grey);
    /// Writes the page as PNG, atomically.
    void write_png(const std::filesystem::path& path) const;

  private:
    void paste(int column, int row, const uint8_t* tile);
    int columns_, rows_, tile_w_, tile_h_, gap_, width_, height_;
    std::vector<uint8_t> pixels_;
};

}  // namespace btf
