// Fuzz harness: surface specs (simulator/surface_spec.h), as a YAML file and as a spec string,
// with the parameters read the way the surface makers read them.
#include "fuzz/fuzz_input.h"
#include "simulator/surface_spec.h"

namespace {
void read_params(btf::SurfaceSpec& spec) {
    spec.number("slope_deg", 45, 0, 89);
    spec.integer("period", 16, 2, 4096);
    spec.text("material", "");
    spec.file("file");
    spec.canonical();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    btf::fuzz::expect_btf_errors_only([&] {
        btf::SurfaceSpec spec =
            btf::SurfaceSpec::from_yaml_file(btf::fuzz::write_scratch("surface.yaml", data, size));
        read_params(spec);
    });
    btf::fuzz::expect_btf_errors_only([&] {
        btf::SurfaceSpec spec = btf::SurfaceSpec::parse(btf::fuzz::text(data, size));
        read_params(spec);
    });
    return 0;
}
