// Fuzz harness: the ring-list sampling reader (core/sampling.h) and the held-out sampling
// built from what it accepts.
#include "core/sampling.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    btf::fuzz::expect_btf_errors_only([&] {
        btf::Sampling s = btf::parse_sampling_yaml(btf::fuzz::text(data, size), "sampling.yaml");
        btf::heldout_sampling(s);
    });
    return 0;
}
