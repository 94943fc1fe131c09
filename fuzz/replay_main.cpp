// The fuzz harnesses without libFuzzer: runs LLVMFuzzerTestOneInput once on each file named
// (or each file in each folder named), so the normal build replays the seed corpus and every
// input that ever crashed or hung (fuzz/regressions/) as a ctest.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "fuzz/fuzz_input.h"

namespace {
void replay(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                               std::istreambuf_iterator<char>());
    LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
}
}  // namespace

int main(int argc, char** argv) {
    size_t n = 0;
    for (int i = 1; i < argc; ++i) {
        const std::filesystem::path arg(argv[i]);
        if (std::filesystem::is_directory(arg)) {
            std::vector<std::filesystem::path> files;
            for (const auto& f : std::filesystem::recursive_directory_iterator(arg))
                if (f.is_regular_file()) files.push_back(f.path());
            std::sort(files.begin(), files.end());
            for (const auto& f : files) replay(f), ++n;
        } else if (std::filesystem::is_regular_file(arg)) {
            replay(arg), ++n;
        }
    }
    std::printf("replayed %zu inputs\n", n);
    return 0;
}
