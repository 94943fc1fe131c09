#include "fitting/basis_sheet.h"

#include <algorithm>
#include <cmath>

#include "core/image.h"

namespace btf {

ContactSheet basis_contact_sheet(const TensorTexture& model, int rows, int columns, int gap) {
    const TuckerModel& t = model.tucker;
    rows = std::clamp(rows, 1, t.view_rank());
    columns = std::clamp(columns, 1, t.light_rank());
    const int w = model.width, h = model.height;
    // Grey or colour tiles; an alpha or extra channel is not shown.
    const int out_channels = model.channels >= 3 ? 3 : 1;
    ContactSheet sheet;
    sheet.width = columns * w + (columns + 1) * gap;
    sheet.height = rows * h + (rows + 1) * gap;
    sheet.channels = out_channels;
    sheet.pixels.assign(size_t(sheet.width) * sheet.height * out_channels, 255);
    std::vector<float> image(model.pixels());
    for (int r = 0; r < rows; ++r)
        for (int s = 0; s < columns; ++s) {
            t.basis_image(r * t.light_rank() + s, image.data());
            float m = 0;
            for (float v : image) m = std::max(m, std::abs(v));
            const float scale = m > 0 ? 0.5f / m : 0.0f;
            const int x0 = gap + s * (w + gap), y0 = gap + r * (h + gap);
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    for (int c = 0; c < out_channels; ++c) {
                        const float v = image[(size_t(y) * w + x) * model.channels + c];
                        const float u = std::clamp(0.5f + scale * v, 0.0f, 1.0f);
                        sheet.pixels[(size_t(y0 + y) * sheet.width + size_t(x0 + x)) *
                                         out_channels +
                                     c] = uint8_t(std::lround(u * 255.0f));
                    }
        }
    return sheet;
}

void write_contact_sheet(const std::filesystem::path& path, const ContactSheet& sheet) {
    write_png8(path, sheet.width, sheet.height, sheet.channels, sheet.pixels);
}

}  // namespace btf
