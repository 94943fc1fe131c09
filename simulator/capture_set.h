// Capture files: renders of view/light pairs written as linear OpenEXR with the angles,
// surface spec and seed in the header, one at a time or a whole set in parallel.
#pragma once

#include <cstdint>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "core/capture_header.h"
#include "core/direction.h"
#include "core/image.h"
#include "simulator/renderer.h"

namespace btf {

/// One capture of a set: sampling ids and directions.
struct CapturePair {
    int view_id = 0, light_id = 0;
    Direction view, light;
};

struct CaptureFileOptions {
    PixelFormat format = PixelFormat::Float;
    /// Multiplies radiance for the sRGB preview (pi maps a white plane lit head-on to 1).
    float preview_exposure = float(std::numbers::pi);
};

/// Header of a rendered capture: the shared capture header (core/capture_header.h) plus
/// "btf:surface" (the surface spec) and "btf:spp".
ImageAttributes capture_attributes(const CaptureHeader& header, const std::string& surface_spec,
                                   int spp);

/// Renders one capture and writes it atomically to `path` (and an sRGB PNG to `preview`
/// unless empty).
void write_capture(const Renderer& renderer, const Direction& view, const Direction& light,
                   uint64_t seed, const std::filesystem::path& path,
                   const std::filesystem::path& preview = {},
                   const CaptureFileOptions& options = {});

/// "v012_l003.exr": a capture's file name in a set.
std::string capture_file_name(int view_id, int light_id);

struct CaptureSetResult {
    size_t images = 0;
    double seconds = 0;
    RenderStats stats;
};

/// Renders every job into `dir` (created if needed) as capture_file_name(), captures in
/// parallel, capture k seeded with sample_seed(seed, view_id * light_count + light_id)
/// (its header also holds the ids and "btf:sample_seed").
/// Progress on stderr unless quiet. Each file is written atomically.
CaptureSetResult write_capture_set(const Renderer& renderer, const std::vector<CapturePair>& jobs,
                                   int light_count, uint64_t seed, const std::filesystem::path& dir,
                                   const CaptureFileOptions& options = {}, bool quiet = false);

}  // namespace btf
