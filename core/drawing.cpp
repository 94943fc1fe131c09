// Vector drawings written as SVG (core/svg.h) or rasterised with coverage antialiasing and
// a built-in 5x7 font.
#include "core/drawing.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/image.h"
#include "core/svg.h"

namespace btf {

namespace {

// 5x7 glyphs, one byte per row (bit 4 = leftmost column).
struct Glyph {
    char c;
    std::array<uint8_t, 7> rows;
};
constexpr Glyph kFont[] = {
    {'A', {0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}},
    {'B', {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E}},
    {'C', {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E}},
    {'D', {0x1E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1E}},
    {'E', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}},
    {'F', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10}},
    {'G', {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}},
    {'H', {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}},
    {'I', {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {'J', {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C}},
    {'K', {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}},
    {'L', {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F}},
    {'M', {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}},
    {'N', {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11}},
    {'O', {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}},
    {'P', {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10}},
    {'Q', {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D}},
    {'R', {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11}},
    {'S', {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E}},
    {'T', {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04}},
    {'U', {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}},
    {'V', {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04}},
    {'W', {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A}},
    {'X', {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11}},
    {'Y', {0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04}},
    {'Z', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F}},
    {'0', {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}},
    {'1', {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {'2', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}},
    {'3', {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
    {'4', {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}},
    {'5', {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
    {'6', {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}},
    {'7', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}},
    {'9', {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
    {':', {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00}},
    {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C}},
    {',', {0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08}},
    {'-', {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}},
    {'(', {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02}},
    {')', {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08}},
    {'/', {0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00}},
    {'=', {0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00}},
    {'%', {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03}},
    {'+', {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00}},
    {'_', {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F}},
    {'>', {0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08}},
    {'<', {0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02}},
    {'\'', {0x04, 0x04, 0x08, 0x00, 0x00, 0x00, 0x00}},
};

const Glyph* glyph(char c) {
    char u = char(std::toupper(static_cast<unsigned char>(c)));
    for (const Glyph& g : kFont)
        if (g.c == u) return &g;
    return nullptr;
}

std::string hex(Rgb c) {
    return fmt::format("#{:02x}{:02x}{:02x}", c.r, c.g, c.b);
}

// Raster scale of the 5x7 font for capitals `size` pixels tall, and the text's width.
int font_scale(double size) {
    return std::max(1, int(std::lround(size / 7.0)));
}
double text_width(const std::string& s, double size) {
    return double(s.size()) * 6 * font_scale(size) - font_scale(size);
}

class Raster {
  public:
    Raster(int w, int h, Rgb bg) : w_(w), h_(h), px_(size_t(w) * h * 3) {
        for (size_t i = 0; i < px_.size(); i += 3) {
            px_[i] = bg.r;
            px_[i + 1] = bg.g;
            px_[i + 2] = bg.b;
        }
    }
    void blend(int x, int y, Rgb c, double a) {
        if (x < 0 || y < 0 || x >= w_ || y >= h_ || a <= 0) return;
        a = std::min(a, 1.0);
        uint8_t* p = &px_[(size_t(y) * w_ + x) * 3];
        p[0] = uint8_t(std::lround(p[0] * (1 - a) + c.r * a));
        p[1] = uint8_t(std::lround(p[1] * (1 - a) + c.g * a));
        p[2] = uint8_t(std::lround(p[2] * (1 - a) + c.b * a));
    }
    // Coverage from the distance of each pixel centre to a shape, over a bounding box.
    template <class Coverage>
    void fill(double x0, double y0, double x1, double y1, Rgb c, double opacity, Coverage cov) {
        int ix0 = std::max(0, int(std::floor(x0))), iy0 = std::max(0, int(std::floor(y0)));
        int ix1 = std::min(w_ - 1, int(std::ceil(x1))), iy1 = std::min(h_ - 1, int(std::ceil(y1)));
        for (int y = iy0; y <= iy1; ++y)
            for (int x = ix0; x <= ix1; ++x) blend(x, y, c, opacity * cov(x + 0.5, y + 0.5));
    }
    std::vector<uint8_t> take() { return std::move(px_); }

  private:
    int w_, h_;
    std::vector<uint8_t> px_;
};

double clamp01(double v) {
    return std::clamp(v, 0.0, 1.0);
}

}  // namespace

Drawing::Drawing(int width, int height, Rgb background)
    : width_(width), height_(height), background_(background) {}

void Drawing::line(double x0, double y0, double x1, double y1, Rgb colour, double width,
                   double opacity) {
    items_.push_back({Kind::Line, x0, y0, x1, y1, width, opacity, colour, {}, TextAnchor::Start});
}

void Drawing::disc(double cx, double cy, double radius, Rgb colour, double opacity) {
    items_.push_back({Kind::Disc, cx, cy, radius, 0, 0, opacity, colour, {}, TextAnchor::Start});
}

void Drawing::circle(double cx, double cy, double radius, Rgb colour, double width) {
    items_.push_back({Kind::Circle, cx, cy, radius, 0, width, 1.0, colour, {}, TextAnchor::Start});
}

void Drawing::text(double x, double y, double size, const std::string& s, Rgb colour,
                   TextAnchor anchor) {
    items_.push_back({Kind::Text, x, y, size, 0, 0, 1.0, colour, s, anchor});
}

std::string Drawing::to_svg() const {
    SvgDocument svg(width_, height_);
    svg.element("rect", {{"width", "100%"}, {"height", "100%"}, {"fill", hex(background_)}});
    for (const Item& it : items_) {
        switch (it.kind) {
            case Kind::Line:
                svg.element("line", {{"x1", it.a},
                                     {"y1", it.b},
                                     {"x2", it.c},
                                     {"y2", it.d},
                                     {"stroke", hex(it.colour)},
                                     {"stroke-width", it.width},
                                     {"stroke-opacity", it.opacity},
                                     {"stroke-linecap", "round"}});
                break;
            case Kind::Disc:
                svg.element("circle", {{"cx", it.a},
                                       {"cy", it.b},
                                       {"r", it.c},
                                       {"fill", hex(it.colour)},
                                       {"fill-opacity", it.opacity}});
                break;
            case Kind::Circle:
                svg.element("circle", {{"cx", it.a},
                                       {"cy", it.b},
                                       {"r", it.c},
                                       {"fill", "none"},
                                       {"stroke", hex(it.colour)},
                                       {"stroke-width", it.width}});
                break;
            case Kind::Text: {
                const char* anchor = it.anchor == TextAnchor::Middle ? "middle"
                                     : it.anchor == TextAnchor::End  ? "end"
                                                                     : "start";
                // Capitals of a monospace font are about 0.7 em tall; y is the text's top.
                svg.text_element("text",
                                 {{"x", it.a},
                                  {"y", it.b + it.c},
                                  {"font-family", "monospace"},
                                  {"font-size", it.c / 0.7},
                                  {"fill", hex(it.colour)},
                                  {"text-anchor", anchor}},
                                 it.s);
                break;
            }
        }
    }
    return svg.str();
}

std::vector<uint8_t> Drawing::rasterize() const {
    Raster r(width_, height_, background_);
    for (const Item& it : items_) {
        switch (it.kind) {
            case Kind::Line: {
                double hw = it.width / 2, dx = it.c - it.a, dy = it.d - it.b;
                double len2 = dx * dx + dy * dy;
                r.fill(std::min(it.a, it.c) - hw - 1, std::min(it.b, it.d) - hw - 1,
                       std::max(it.a, it.c) + hw + 1, std::max(it.b, it.d) + hw + 1, it.colour,
                       it.opacity, [&](double x, double y) {
                           double t =
                               len2 > 0 ? clamp01(((x - it.a) * dx + (y - it.b) * dy) / len2) : 0;
                           double ex = x - (it.a + t * dx), ey = y - (it.b + t * dy);
                           return clamp01(hw + 0.5 - std::sqrt(ex * ex + ey * ey));
                       });
                break;
            }
            case Kind::Disc:
                r.fill(it.a - it.c - 1, it.b - it.c - 1, it.a + it.c + 1, it.b + it.c + 1,
                       it.colour, it.opacity, [&](double x, double y) {
                           return clamp01(it.c + 0.5 - std::hypot(x - it.a, y - it.b));
                       });
                break;
            case Kind::Circle: {
                double hw = it.width / 2, rr = it.c + hw + 1;
                r.fill(
                    it.a - rr, it.b - rr, it.a + rr, it.b + rr, it.colour, 1.0,
                    [&](double x, double y) {
                        return clamp01(hw + 0.5 - std::abs(std::hypot(x - it.a, y - it.b) - it.c));
                    });
                break;
            }
            case Kind::Text: {
                int sc = font_scale(it.c);
                double w = text_width(it.s, it.c);
                double x0 = it.anchor == TextAnchor::Middle ? it.a - w / 2
                            : it.anchor == TextAnchor::End  ? it.a - w
                                                            : it.a;
                int ox = int(std::lround(x0)), oy = int(std::lround(it.b));
                for (size_t k = 0; k < it.s.size(); ++k) {
                    const Glyph* g = glyph(it.s[k]);
                    if (!g) continue;
                    for (int row = 0; row < 7; ++row)
                        for (int col = 0; col < 5; ++col)
                            if (g->rows[row] & (0x10 >> col))
                                for (int sy = 0; sy < sc; ++sy)
                                    for (int sx = 0; sx < sc; ++sx)
                                        r.blend(ox + int(k) * 6 * sc + col * sc + sx,
                                                oy + row * sc + sy, it.colour, 1.0);
                }
                break;
            }
        }
    }
    return r.take();
}

namespace {
std::string lower_extension(const std::filesystem::path& path) {
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    return ext;
}
}  // namespace

bool drawing_extension_supported(const std::filesystem::path& path) {
    std::string ext = lower_extension(path);
    return ext == ".svg" || ext == ".png";
}

void write_drawing(const std::filesystem::path& path, const Drawing& drawing) {
    std::string ext = lower_extension(path);
    if (ext == ".svg")
        write_file_atomically(path, drawing.to_svg());
    else if (ext == ".png")
        write_png8(path, drawing.width(), drawing.height(), 3, drawing.rasterize());
    else
        throw InputError(path.string(), "a drawing must be a .svg or .png file");
}

}  // namespace btf
