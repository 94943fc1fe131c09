// Fuzz harness: the capture journal reader (dataset/journal.h): the input is journal.log of
// a folder; its records are also applied to a small manifest.
#include "dataset/journal.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    btf::fuzz::expect_btf_errors_only([&] {
        const auto file = btf::fuzz::write_scratch("journal/journal.log", data, size);
        std::vector<btf::JournalRecord> records = btf::read_journal(file.parent_path());
        btf::Sampling s = btf::make_ring_sampling(
            "fuzz", {{btf::Degrees(0), 1, btf::Degrees(0)}, {btf::Degrees(30), 4, btf::Degrees(0)}},
            {{btf::Degrees(45), 3, btf::Degrees(0)}});
        btf::Dataset d = btf::make_dataset(file.parent_path(), s, "fuzz", "fuzz", 1, 4, 4, 3);
        btf::apply_journal(d, records);
        for (const auto& r : records) btf::format_journal_line(r);
    });
    return 0;
}
