// The contact sheet of a TensorTexture's leading basis images, as in Vasilescu &
// Terzopoulos' Fig. 2: view factors down, light factors across, each image normalised for
// display (zero at mid-grey, ±its largest magnitude at black/white).
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "fitting/tensor_texture.h"

namespace btf {

struct ContactSheet {
    int width = 0, height = 0, channels = 0;
    std::vector<uint8_t> pixels;  ///< 8-bit, interleaved, row 0 at the top
};

/// Up to `rows` view factors × `columns` light factors, tiles `gap` pixels apart (white).
ContactSheet basis_contact_sheet(const TensorTexture& model, int rows = 8, int columns = 8,
                                 int gap = 2);

/// Writes the sheet as PNG, atomically.
void write_contact_sheet(const std::filesystem::path& path, const ContactSheet& sheet);

}  // namespace btf
