// The .ttex model file: a versioned little-endian binary holding a TensorTexture —
// magic, version, dims, ranks, channel layout, image size, the sample directions (θ, φ in
// degrees), U_view, U_light, the basis (or U_pixel and Z when the pixel mode is truncated),
// the mode spectra, the fit's error statistics, and a checksum of everything before it.
//
// Layout (all little-endian; f32/f64 IEEE):
//   "BTFTTEX\0"  u32 version(=1)
//   i32 width height channels   str channel_layout (u32 length + bytes)
//   i32 views lights rank_view rank_light rank_pixel
//   f64 θ, φ per view, then per light
//   f32 U_view (views × rank_view, row-major), f32 U_light (lights × rank_light)
//   rank_pixel = 0: f32 basis, rank_view·rank_light images of width·height·channels values
//   rank_pixel > 0: f32 U_pixel (rank_pixel images), f32 Z (rank_pixel × rank_view·rank_light)
//   u32 n + f64 × n for each spectrum (view, light, pixel)
//   statistics: f64 data, residual, discarded energy, peak, rmse, psnr; u64 missing;
//               i32 completion iterations; f64 completion change; i32 HOOI sweeps
//   u64 checksum: word-wise FNV-1a of all preceding bytes
#pragma once

#include <filesystem>

#include "fitting/tensor_texture.h"

namespace btf {

inline constexpr uint32_t kTtexVersion = 1;

/// Writes the model atomically (a temporary file beside `path`, then renamed).
void write_ttex(const std::filesystem::path& path, const TensorTexture& model);

/// Reads a model; a missing or unreadable file is a btf::FileError, a truncated, corrupt or
/// foreign one a btf::InputError, each with a one-line message naming the file and what is
/// wrong.
TensorTexture read_ttex(const std::filesystem::path& path);

/// The checksum used by the format: FNV-1a over 8-byte little-endian words (the tail
/// zero-padded), then over the length.
uint64_t ttex_checksum(const unsigned char* bytes, size_t size);

}  // namespace btf
