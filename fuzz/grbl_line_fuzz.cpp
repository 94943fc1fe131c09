// Fuzz harness: the GRBL response parser (rig/grbl_protocol.h), line by line: every parser
// must answer any line (they return nullopt, never throw).
#include "fuzz/fuzz_input.h"
#include "rig/grbl_protocol.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string all = btf::fuzz::text(data, size);
    size_t pos = 0;
    while (pos <= all.size()) {
        size_t nl = all.find('\n', pos);
        if (nl == std::string::npos) nl = all.size();
        const std::string_view line(all.data() + pos, nl - pos);
        btf::parse_grbl_line(line);
        btf::parse_status_report(line);
        btf::parse_setting(line);
        btf::parse_banner(line);
        btf::parse_feedback(line);
        btf::parse_error(line);
        btf::parse_alarm(line);
        btf::parse_build_options(line);
        pos = nl + 1;
    }
    return 0;
}
