// A small vector drawing (lines, discs, circles, text) that renders both to SVG text and
// to an 8-bit RGB raster with the same geometry, for plots like `btf plan --plot`.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace btf {

struct Rgb {
    uint8_t r = 0, g = 0, b = 0;
};

enum class TextAnchor { Start, Middle, End };

/// Primitives in pixel coordinates (x right, y down), drawn in the order added.
class Drawing {
  public:
    Drawing(int width, int height, Rgb background);
    int width() const { return width_; }
    int height() const { return height_; }

    void line(double x0, double y0, double x1, double y1, Rgb colour, double width,
              double opacity = 1.0);
    /// A filled disc.
    void disc(double cx, double cy, double radius, Rgb colour, double opacity = 1.0);
    /// A circle outline.
    void circle(double cx, double cy, double radius, Rgb colour, double width);
    /// Text with its top at `y` and capitals `size` pixels tall. The raster uses a built-in
    /// 5x7 font (upper case, digits, common punctuation; lower case is drawn as upper case).
    void text(double x, double y, double size, const std::string& s, Rgb colour,
              TextAnchor anchor = TextAnchor::Start);

    std::string to_svg() const;
    /// width * height * 3 bytes, row 0 at the top.
    std::vector<uint8_t> rasterize() const;

  private:
    enum class Kind { Line, Disc, Circle, Text };
    struct Item {
        Kind kind;
        double a, b, c, d, width, opacity;
        Rgb colour;
        std::string s;
        TextAnchor anchor;
    };
    int width_, height_;
    Rgb background_;
    std::vector<Item> items_;
};

/// Writes the drawing as .svg (text) or .png (rasterised), atomically; any other extension
/// is an InputError naming the file.
void write_drawing(const std::filesystem::path& path, const Drawing& drawing);

/// True for the extensions write_drawing understands (.svg, .png).
bool drawing_extension_supported(const std::filesystem::path& path);

}  // namespace btf
