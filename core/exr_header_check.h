// A check of an OpenEXR file's header against the file's size, made before OpenEXR reads it:
// OpenEXR 3.1 allocates and fills whatever an attribute's size field claims, so a file of a
// kilobyte claiming a 2 GB attribute takes seconds and gigabytes to be refused (found by
// fuzz/image_fuzz.cpp). Only the attribute framing is read (name, type, size); the values
// are left to OpenEXR.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace btf {

/// Whether `bytes` start with OpenEXR's magic number.
bool is_openexr(const uint8_t* bytes, size_t size);

/// "" when every attribute of every header (one, or several in a multi-part file) fits in the
/// `file_size` bytes of the file, of which `bytes` are the first `size` (at least the
/// headers, or the whole file); otherwise what is wrong, e.g. "OpenEXR header: attribute
/// 'capDate' claims 1946157056 bytes, beyond the file's 1189".
std::string openexr_header_problem(const uint8_t* bytes, size_t size, uint64_t file_size);

}  // namespace btf
