// Fuzz harness: the TensorTexture model reader (fitting/ttex.h, owned by the fitting code).
#include "fitting/ttex.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    btf::fuzz::expect_btf_errors_only(
        [&] { btf::read_ttex(btf::fuzz::write_scratch("model.ttex", data, size)); });
    return 0;
}
