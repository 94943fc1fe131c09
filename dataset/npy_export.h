// Export of a dataset as NumPy .npy files (format 1.0), for analysis outside btfkit:
//   data.npy               float32 (views, lights, height, width, channels), NaN where not captured
//   status.npy             int8 (views, lights): 0 captured, 1 missing, 2 excluded
//   view_directions.npy    float64 (views, 2): requested theta, phi in degrees
//   light_directions.npy   float64 (lights, 2)
//   achieved_directions.npy float64 (views, lights, 4): view theta, phi, light theta, phi
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "dataset/dataset.h"

namespace btf {

/// The .npy 1.0 header (magic, version, length, dict padded to 64 bytes) for a C-order array;
/// `descr` is a NumPy type string such as "<f4".
std::string npy_header(const std::string& descr, const std::vector<size_t>& shape);

/// Writes one array atomically.
void write_npy(const std::filesystem::path& path, const std::string& descr,
               const std::vector<size_t>& shape, const void* data, size_t bytes);

struct NpyExportOptions {
    bool quiet = false;
    /// When set, writes data.npy itself (e.g. from a packed tensor store) instead of the
    /// images being decoded for it.
    std::function<void(const std::filesystem::path&)> write_data;
};

/// Writes the files listed above into `out_dir` (created if needed); returns their paths.
/// The data tensor is streamed one image at a time, so memory stays at one image.
std::vector<std::filesystem::path> export_npy(const Dataset& dataset,
                                              const std::filesystem::path& out_dir,
                                              const NpyExportOptions& options = {});

}  // namespace btf
