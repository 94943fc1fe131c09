#include "dataset/manifest_rebuild.h"

#include <filesystem>

#include "core/error.h"
#include "dataset/journal.h"

namespace btf {

namespace {

bool same_direction(const Direction& a, const Direction& b) {
    return a.x() == b.x() && a.y() == b.y() && a.z() == b.z();
}

bool same_entry(const DatasetEntry& a, const DatasetEntry& b) {
    return a.status == b.status && a.file == b.file && a.checksum == b.checksum &&
           a.reason == b.reason && same_direction(a.view_achieved, b.view_achieved) &&
           same_direction(a.light_achieved, b.light_achieved);
}

/// A camera that reports its size with its first picture: a manifest written before that
/// picture has none; the first captured image says it.
void learn_image_size(Dataset& d) {
    if (d.width > 0) return;
    for (const DatasetEntry& e : d.entries) {
        if (e.status != SampleStatus::Captured || e.file.empty()) continue;
        try {
            Image img = read_image(d.dir / e.file);
            d.width = img.width();
            d.height = img.height();
            d.channels = img.channels();
        } catch (const Error&) {
            continue;  // a damaged file: verify reports it
        }
        return;
    }
}

}  // namespace

size_t rebuild_manifest_from_journal(Dataset& d, bool rewrite) {
    std::error_code ec;
    if (!std::filesystem::exists(d.dir / "journal.log", ec)) return 0;
    Dataset rebuilt = d;
    try {
        // Only where the manifest has not recorded the pair yet (missing, no reason): an
        // entry it did record (a sample found damaged at resume, one set missing on purpose)
        // stands.
        std::vector<JournalRecord> behind;
        for (const JournalRecord& r : read_journal(d.dir)) {
            const DatasetEntry* e = d.find(r.view, r.light);
            if (e && e->status == SampleStatus::Missing && e->reason.empty()) behind.push_back(r);
        }
        apply_journal(rebuilt, behind);
    } catch (const Error&) {
        return 0;
    }
    size_t changed = 0;
    for (size_t i = 0; i < d.entries.size(); ++i)
        changed += !same_entry(d.entries[i], rebuilt.entries[i]);
    if (changed == 0) return 0;
    learn_image_size(rebuilt);
    d = std::move(rebuilt);
    if (rewrite) {
        try {
            write_dataset_manifest(d);
        } catch (const Error&) {
            // Read-only or full: the next reader folds the journal in again.
        }
    }
    return changed;
}

}  // namespace btf
