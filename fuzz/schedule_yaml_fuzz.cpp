// Fuzz harness: the schedule reader (rig/schedule.h) and its summary.
#include "fuzz/fuzz_input.h"
#include "rig/schedule.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    btf::fuzz::expect_btf_errors_only([&] {
        btf::Schedule s = btf::parse_schedule_yaml(btf::fuzz::text(data, size), "schedule.yaml");
        btf::schedule_summary(s, std::nullopt);
    });
    return 0;
}
