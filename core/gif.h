// Animated GIF output for synthesized sequences (previews of frame series; the frames
// themselves go to PNG or EXR), written atomically.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

namespace btf {

/// Writes 8-bit RGB frames (all width × height, interleaved, row 0 at the top) as a looping
/// animated GIF at `fps` frames per second. Throws btf::Error naming the file.
void write_animated_gif(const std::filesystem::path& path, int width, int height,
                        const std::vector<std::vector<uint8_t>>& frames, int fps);

/// The number of frames (subimages) of an image file, as OpenImageIO reads it.
int count_frames(const std::filesystem::path& path);

}  // namespace btf
