// Image operations for previews and reports.
#include "core/image_ops.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/srgb.h"

namespace btf {

namespace {

void require_same_size(const Image& a, const Image& b, const char* what) {
    if (a.width() != b.width() || a.height() != b.height() || a.channels() != b.channels())
        throw Error(fmt::format("{}: images of {}x{}x{} and {}x{}x{} differ in size", what,
                                a.width(), a.height(), a.channels(), b.width(), b.height(),
                                b.channels()));
}

}  // namespace

Image rgb_channels(const Image& image) {
    Image rgb(image.width(), image.height(), 3);
    const int C = image.channels();
    for (size_t p = 0; p < image.pixel_count(); ++p)
        for (int c = 0; c < 3; ++c)
            rgb.data()[p * 3 + size_t(c)] =
                image.data()[p * size_t(C) + size_t(std::min(c, C - 1))];
    return rgb;
}

Image box_resize(const Image& image, int width, int height) {
    Image out(width, height, image.channels());
    for (int y = 0; y < height; ++y) {
        const int ay = y * image.height() / height,
                  by = std::max(ay + 1, (y + 1) * image.height() / height);
        for (int x = 0; x < width; ++x) {
            const int ax = x * image.width() / width,
                      bx = std::max(ax + 1, (x + 1) * image.width() / width);
            for (int c = 0; c < image.channels(); ++c) {
                double sum = 0;
                for (int yy = ay; yy < by; ++yy)
                    for (int xx = ax; xx < bx; ++xx) sum += image.at(xx, yy, c);
                out.at(x, y, c) = float(sum / double((bx - ax) * (by - ay)));
            }
        }
    }
    return out;
}

double image_rmse(const Image& a, const Image& b) {
    require_same_size(a, b, "image_rmse");
    double s = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        const double d = double(a.data()[i]) - double(b.data()[i]);
        s += d * d;
    }
    return std::sqrt(s / double(std::max<size_t>(1, a.size())));
}

std::vector<uint8_t> error_heatmap(const Image& a, const Image& b, double scale) {
    require_same_size(a, b, "error_heatmap");
    std::vector<uint8_t> out(a.pixel_count() * 3);
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x) {
            double e = 0;
            for (int c = 0; c < a.channels(); ++c) e += std::abs(a.at(x, y, c) - b.at(x, y, c));
            const double t = std::clamp(e / a.channels() / scale, 0.0, 1.0);
            uint8_t* p = out.data() + (size_t(y) * size_t(a.width()) + size_t(x)) * 3;
            for (int c = 0; c < 3; ++c)  // red, then green, then blue rise in turn
                p[c] = uint8_t(std::lround(255 * std::clamp(3 * t - c, 0.0, 1.0)));
        }
    return out;
}

TileSheet::TileSheet(int columns, int rows, int tile_width, int tile_height, int gap)
    : columns_(columns),
      rows_(rows),
      tile_w_(tile_width),
      tile_h_(tile_height),
      gap_(gap),
      width_(columns * (tile_width + gap) + gap),
      height_(rows * (tile_height + gap) + gap) {
    if (columns < 0 || rows < 0 || tile_width < 1 || tile_height < 1 || gap < 0)
        throw Error(fmt::format("tile sheet of {}x{} tiles of {}x{}, gap {}: invalid size", columns,
                                rows, tile_width, tile_height, gap));
    pixels_.assign(size_t(width_) * size_t(height_) * 3, 255);
}

void TileSheet::paste(int column, int row, const uint8_t* tile) {
    if (column < 0 || row < 0 || column >= columns_ || row >= rows_)
        throw Error(
            fmt::format("tile ({}, {}) outside the {}x{} sheet", column, row, columns_, rows_));
    const size_t x0 = size_t(gap_ + column * (tile_w_ + gap_)),
                 y0 = size_t(gap_ + row * (tile_h_ + gap_)), line = size_t(tile_w_) * 3;
    for (size_t y = 0; y < size_t(tile_h_); ++y)
        std::copy_n(tile + y * line, line, pixels_.data() + ((y0 + y) * size_t(width_) + x0) * 3);
}

void TileSheet::draw(int column, int row, const Image& image) {
    paste(column, row, to_srgb8(box_resize(rgb_channels(image), tile_w_, tile_h_)).data());
}

void TileSheet::fill(int column, int row, uint8_t grey) {
    paste(column, row, std::vector<uint8_t>(size_t(tile_w_) * size_t(tile_h_) * 3, grey).data());
}

void TileSheet::write_png(const std::filesystem::path& path) const {
    write_png8(path, width_, height_, 3, pixels_);
}

}  // namespace btf
