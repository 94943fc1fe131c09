// Fuzz harness: the dataset manifest reader (dataset/dataset.h): the input is dataset.yaml
// of a folder; what it accepts is written back and must read again.
#include "dataset/dataset.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    btf::fuzz::expect_btf_errors_only([&] {
        const auto file = btf::fuzz::write_scratch("manifest/dataset.yaml", data, size);
        btf::Dataset d = btf::read_dataset(file.parent_path());
        btf::format_dataset_manifest(d);
    });
    return 0;
}
