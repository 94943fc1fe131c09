#include "dataset/manifest_rebuild.h"

#include <catch2/catch.hpp>

#include <fstream>

#include "core/atomic_file.h"
#include "dataset/journal.h"
#include "dataset/test_support.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {

JournalRecord captured(int view, int light) {
    JournalRecord r;
    r.view = view;
    r.light = light;
    r.status = SampleStatus::Captured;
    r.view_achieved = Direction::from_spherical(Degrees(30), Degrees(90));
    r.light_achieved = Direction::from_spherical(Degrees(45), Degrees(180));
    r.file = sample_file_name(view, light);
    r.checksum = "fnv1a64:0123456789abcdef";
    return r;
}

}  // namespace

TEST_CASE("manifest rebuild: a manifest behind its journal is brought up to date on reading") {
    fs::path dir = test::fresh_dir("rebuild");
    Dataset d = make_dataset(dir, test::small_sampling(3, 2), "rig", "camera", 1, 8, 6, 3);
    write_dataset_manifest(d);  // 0 captured, as a run that could not rewrite it left it
    {
        JournalWriter j(dir);
        j.append(captured(1, 0));
        j.append(captured(2, 1));
    }
    std::string stale = test::read_bytes(dir / "dataset.yaml");
    Dataset back = read_dataset(dir);
    CHECK(back.count(SampleStatus::Captured) == 2);
    CHECK(back.find(2, 1)->checksum == "fnv1a64:0123456789abcdef");
    // ... and the file now says what the journal says.
    std::string now = test::read_bytes(dir / "dataset.yaml");
    CHECK(now != stale);
    apply_journal(d, read_journal(dir));
    CHECK(now == format_dataset_manifest(d));
    // In agreement, nothing changes.
    Dataset again = read_dataset(dir);
    CHECK(rebuild_manifest_from_journal(again) == 0);
    CHECK(test::read_bytes(dir / "dataset.yaml") == now);
}

TEST_CASE("manifest rebuild: no journal, or one that cannot be read, leaves the manifest") {
    fs::path dir = test::fresh_dir("rebuild_none");
    Dataset d = make_dataset(dir, test::small_sampling(3, 2), "rig", "camera", 1, 8, 6, 3);
    write_dataset_manifest(d);
    Dataset a = read_dataset(dir);
    CHECK(rebuild_manifest_from_journal(a) == 0);
    write_file_atomically(dir / "journal.log", "not a journal line\nnor this\n");
    Dataset b = read_dataset(dir);
    CHECK(rebuild_manifest_from_journal(b) == 0);
    CHECK(b.count(SampleStatus::Captured) == 0);
}
