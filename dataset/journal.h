// Journal: the capture's append-only record, DIR/journal.log, one line per finished sample,
// written and fsynced before the next sample starts. It is the source of truth after a crash:
// the manifest is rebuilt from it. A torn last line (a crash mid-append) is ignored.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "dataset/dataset.h"

namespace btf {

/// The largest journal read (a line is ~300 bytes; kMaxSamplingPairs pairs redone twice).
inline constexpr std::uintmax_t kMaxJournalBytes = std::uintmax_t(1) << 29;

/// One finished sample as the journal records it.
struct JournalRecord {
    int view = 0, light = 0;
    SampleStatus status = SampleStatus::Missing;
    Direction view_achieved, light_achieved;
    std::string file, checksum, reason;
};

/// The journal's text line for a record (no newline). Fields are tab-separated key=value
/// pairs ending in a checksum of the line, so a garbled line is recognised.
std::string format_journal_line(const JournalRecord& record);

/// Parses one line; returns false (and says why in `why`) for a malformed or garbled line,
/// or one whose values are out of range: ids, angles (theta in [0, 90], phi in [-360, 360],
/// finite), a file outside the dataset folder.
bool parse_journal_line(const std::string& line, JournalRecord* record, std::string* why);

/// All complete records of DIR/journal.log (none if the file does not exist). A last line
/// without its newline is a torn append and is skipped; any other bad line (or a file named
/// by two pairs) is an InputError "journal.log:N: ...".
std::vector<JournalRecord> read_journal(const std::filesystem::path& dir);

/// Appends records to DIR/journal.log, fsyncing each line. Opening truncates a torn last line
/// so that new records start on a line of their own.
class JournalWriter {
  public:
    explicit JournalWriter(const std::filesystem::path& dir);
    ~JournalWriter();
    JournalWriter(const JournalWriter&) = delete;
    JournalWriter& operator=(const JournalWriter&) = delete;

    /// Writes the line and fsyncs; throws btf::Error (e.g. disk full) leaving the journal
    /// with at most a torn last line.
    void append(const JournalRecord& record);

  private:
    std::filesystem::path path_;
    int fd_ = -1;
};

/// Applies records to a manifest in order (a later record of a pair replaces an earlier one).
/// Records of pairs the sampling lacks are an InputError naming the journal.
void apply_journal(Dataset& dataset, const std::vector<JournalRecord>& records);

}  // namespace btf
