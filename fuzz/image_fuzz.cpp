// Fuzz harness: the image loader (core/image.h) that reads samples, height maps and imports:
// the first byte picks the file's extension, the rest is the file (read from disk and
// from memory).
#include <array>
#include <string_view>

#include "core/image.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1) return 0;
    static const std::array<const char*, 5> kExt = {"png", "exr", "jpg", "tif", "hdr"};
    const std::string name = std::string("image.") + kExt[data[0] % kExt.size()];
    btf::fuzz::expect_btf_errors_only([&] {
        const auto file = btf::fuzz::write_scratch(name, data + 1, size - 1);
        btf::read_image_info(file);
        btf::ImageAttributes attributes;
        btf::read_image(file, &attributes);
        // The same bytes from memory (how a checked read decodes them).
        btf::read_image_bytes(file,
                              std::string_view(reinterpret_cast<const char*>(data + 1), size - 1));
    });
    return 0;
}
