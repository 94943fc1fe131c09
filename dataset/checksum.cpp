#include "dataset/checksum.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <vector>

#include "core/error.h"

namespace btf {

uint64_t fnv1a64(std::string_view bytes, uint64_t state) {
    for (unsigned char c : bytes) {
        state ^= c;
        state *= 0x100000001b3ull;
    }
    return state;
}

std::string bytes_checksum(std::string_view bytes) {
    return fmt::format("fnv1a64:{:016x}", fnv1a64(bytes));
}

std::string file_checksum(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(fmt::format("{}: cannot open: {}", path.string(), std::strerror(errno)));
    std::vector<char> buffer(1 << 16);
    uint64_t state = kFnv1a64Offset;
    while (in) {
        in.read(buffer.data(), std::streamsize(buffer.size()));
        state = fnv1a64(std::string_view(buffer.data(), size_t(in.gcount())), state);
    }
    if (in.bad()) throw Error(fmt::format("{}: read failed", path.string()));
    return fmt::format("fnv1a64:{:016x}", state);
}

}  // namespace btf
