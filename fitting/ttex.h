// The .ttex model file: a versioned little-endian binary holding a TensorTexture —
// magic, version, dims, ranks, channel layout, image size, the sample directions (θ, φ in
// degrees), U_view, U_light, the basis (or U_pixel and Z when the pixel mode is truncated),
// the mode spectra, the fit's error statistics, and a checksum of everything before it.
//
// Layout (all little-endian; f32/f64 IEEE):
//   "BTFTTEX\0"  u32 version(=2)   [version 2 only:] u32 dtype of the pixel images
//   (0 = f32, 1 = f16 IEEE binary16); version 1 files have no dtype field and store f32
//   i32 width height channels   str channel_layout (u32 length + bytes)
//   i32 views lights rank_view rank_light rank_pixel
//   f64 θ, φ per view, then per light
//   f32 U_view (views × rank_view, row-major), f32 U_light (lights × rank_light)
//   rank_pixel = 0: dtype basis, rank_view·rank_light images of width·height·channels values
//   rank_pixel > 0: dtype U_pixel (rank_pixel images), f32 Z (rank_pixel × rank_view·rank_light)
//   u32 n + f64 × n for each spectrum (view, light, pixel)
//   statistics: f64 data, residual, discarded energy, peak, rmse, psnr; u64 missing;
//               i32 completion iterations; f64 completion change; i32 HOOI sweeps
//   u64 checksum: word-wise FNV-1a of all preceding bytes
// Both directions stream: the writer never holds more than the model, the reader checks
// every dimension of the header against the file's size before it allocates anything.
#pragma once

#include <filesystem>

#include "fitting/tensor_texture.h"

namespace btf {

inline constexpr uint32_t kTtexVersion = 2;

/// How the pixel images (basis or U_pixel) are stored. Half float halves the file; values
/// keep 11 significant bits (relative error ≤ 2^-11), the factors and Z stay float.
enum class TtexStorage { Float, Half };

/// "float" or "half".
const char* ttex_storage_name(TtexStorage storage);

/// Writes the model atomically (a temporary file beside `path`, then renamed), streaming:
/// no copy of the model is built in memory. Returns the storage used: Half falls back to
/// Float when a value is beyond half float's range (65504) or not finite.
TtexStorage write_ttex(const std::filesystem::path& path, const TensorTexture& model,
                       TtexStorage storage = TtexStorage::Float);

/// Reads a model; a missing or unreadable file is a btf::FileError, a truncated, corrupt or
/// foreign one a btf::InputError, each with a one-line message naming the file and what is
/// wrong. Reads versions 1 and 2.
TensorTexture read_ttex(const std::filesystem::path& path);

/// The checksum used by the format: FNV-1a over 8-byte little-endian words (the tail
/// zero-padded), then over the length.
uint64_t ttex_checksum(const unsigned char* bytes, size_t size);

}  // namespace btf
