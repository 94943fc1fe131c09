// Fuzz harness: the rig file reader (rig/rig_model.h), then the rig written back and read
// again (what the reader accepts must round-trip).
#include "core/yaml_fields.h"
#include "fuzz/fuzz_input.h"
#include "rig/rig_model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    btf::fuzz::expect_btf_errors_only([&] {
        const std::string source = "rig.yaml";
        btf::RigModel rig = btf::rig_from_yaml(
            btf::load_yaml_string(btf::fuzz::text(data, size), source), source, "");
        const std::string again = btf::rig_to_yaml(rig);
        if (!(btf::rig_from_yaml(btf::load_yaml_string(again, "again"), "again", "") == rig))
            __builtin_trap();
    });
    return 0;
}
