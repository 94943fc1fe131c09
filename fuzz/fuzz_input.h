// Shared helpers of the fuzz harnesses: the input as text, a scratch folder of this process
// for readers that take a path, and the one rule every harness checks: a btf::Error
// (bad input, named) is the expected answer to garbage; any other exception escapes and is
// reported as a finding (in the btf program it would print "internal error").
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"

/// The entry point every harness defines (libFuzzer's, or replay_main.cpp's caller).
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace btf::fuzz {

inline std::string text(const uint8_t* data, size_t size) {
    return std::string(reinterpret_cast<const char*>(data), size);
}

/// A folder of this process under the system's temporary folder, made on first use.
inline const std::filesystem::path& scratch_dir() {
    static const std::filesystem::path dir = [] {
        std::filesystem::path d =
            std::filesystem::temp_directory_path() / ("btf-fuzz-" + std::to_string(::getpid()));
        std::filesystem::create_directories(d);
        return d;
    }();
    return dir;
}

/// Writes the input to `name` in the scratch folder (or a subfolder) and returns the path.
inline std::filesystem::path write_scratch(const std::string& name, const uint8_t* data,
                                           size_t size) {
    std::filesystem::path p = scratch_dir() / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary | std::ios::trunc)
        .write(reinterpret_cast<const char*>(data), std::streamsize(size));
    return p;
}

/// Runs `f`; btf::Error is the expected way to reject an input.
template <class F>
void expect_btf_errors_only(F&& f) {
    try {
        f();
    } catch (const btf::Error&) {
    }
}

}  // namespace btf::fuzz
