#include "core/exr_header_check.h"

#include <fmt/format.h>

#include <cstring>

namespace btf {

namespace {

constexpr uint8_t kMagic[4] = {0x76, 0x2f, 0x31, 0x01};
constexpr uint32_t kLongNames = 0x400, kMultiPart = 0x1000;

/// A NUL-terminated name of at most `max` characters at bytes[at]; advances `at` past it.
bool read_name(const uint8_t* bytes, size_t size, size_t& at, size_t max, std::string& name) {
    const size_t start = at;
    while (at < size && bytes[at] != 0) {
        if (at - start >= max) return false;
        ++at;
    }
    if (at >= size) return false;
    name.assign(reinterpret_cast<const char*>(bytes + start), at - start);
    ++at;
    return true;
}

}  // namespace

bool is_openexr(const uint8_t* bytes, size_t size) {
    return size >= 4 && std::memcmp(bytes, kMagic, 4) == 0;
}

std::string openexr_header_problem(const uint8_t* bytes, size_t size, uint64_t file_size) {
    if (!is_openexr(bytes, size)) return "not an OpenEXR file";
    if (size < 8) return "OpenEXR header: the file ends in its version field";
    uint32_t version = 0;
    std::memcpy(&version, bytes + 4, 4);  // little-endian, as OpenEXR stores it
    const size_t max_name = (version & kLongNames) ? 255 : 31;
    const bool multipart = version & kMultiPart;
    size_t at = 8;
    // Past the bytes read but not the file's end: the rest is left to OpenEXR.
    const auto cut = [&](const std::string& problem) {
        return at >= size && size < file_size ? std::string() : problem;
    };
    for (int header = 0;; ++header) {
        int attributes = 0;
        for (;;) {
            std::string name, type;
            if (!read_name(bytes, size, at, max_name, name))
                return cut(
                    "OpenEXR header: an attribute name runs past its limit or the file's end");
            if (name.empty()) break;  // the end of this header
            if (!read_name(bytes, size, at, max_name, type))
                return cut(
                    fmt::format("OpenEXR header: attribute '{}' has no readable type", name));
            if (at + 4 > size)
                return cut(
                    fmt::format("OpenEXR header: attribute '{}' ends in its size field", name));
            int32_t length = 0;
            std::memcpy(&length, bytes + at, 4);
            at += 4;
            if (length < 0 || uint64_t(at) + uint64_t(length) > file_size)
                return fmt::format(
                    "OpenEXR header: attribute '{}' claims {} bytes, beyond the "
                    "file's {}",
                    name, length, file_size);
            at += size_t(length);
            ++attributes;
        }
        // A multi-part file's headers end with an empty one.
        if (!multipart || attributes == 0) return {};
        if (header > 1 << 16) return "OpenEXR header: too many parts";
    }
}

}  // namespace btf
