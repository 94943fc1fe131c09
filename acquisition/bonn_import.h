// Import of a folder of images named in the Bonn UBO style into a dataset:
// "..._tl015_pl000_tv030_pv120.png" holds light theta/phi and view theta/phi in degrees.
// The sampling is built from the distinct directions found; absent pairs are missing.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "dataset/dataset.h"

namespace btf {

/// The angles a Bonn-style name carries, in degrees.
struct BonnAngles {
    double light_theta, light_phi, view_theta, view_phi;
};

/// Parses the tl/pl/tv/pv tokens of a file name (any order, '_'-separated, decimals
/// allowed). nullopt when the name has none of them; InputError naming the file when it has
/// some but not all, a token twice, or an angle out of range.
std::optional<BonnAngles> parse_bonn_name(const std::filesystem::path& file);

struct BonnImportOptions {
    std::string sampling_name;  ///< default: "imported:<folder name>"
    std::string rig_name = "imported";
    bool srgb = false;  ///< decode sRGB-encoded pixels (8-bit JPEG/PNG) to linear
    PixelFormat format = PixelFormat::Half;
    bool quiet = false;
};

/// Converts every Bonn-named image of `source` into an EXR dataset at `dest` (which must not
/// exist or be empty); files without the tokens are ignored. Returns the written dataset.
Dataset import_bonn_folder(const std::filesystem::path& source, const std::filesystem::path& dest,
                           const BonnImportOptions& options = {});

}  // namespace btf
