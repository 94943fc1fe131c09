// Checksums of sample files: FNV-1a 64 over the bytes, written "fnv1a64:<16 hex digits>".
// It detects torn, truncated or overwritten images; it is not a cryptographic hash.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace btf {

/// FNV-1a 64 of a byte range, continuing from `state` (start with kFnv1a64Offset).
inline constexpr uint64_t kFnv1a64Offset = 0xcbf29ce484222325ull;
uint64_t fnv1a64(std::string_view bytes, uint64_t state = kFnv1a64Offset);

/// "fnv1a64:0123456789abcdef" of the bytes.
std::string bytes_checksum(std::string_view bytes);

/// The checksum of a file's bytes; throws btf::Error naming the file if it cannot be read.
std::string file_checksum(const std::filesystem::path& path);

}  // namespace btf
