#include "dataset/journal.h"

#include <catch2/catch.hpp>

#include <fstream>

#include "core/error.h"
#include "dataset/checksum.h"
#include "dataset/test_support.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {
JournalRecord record(int view, int light, SampleStatus status) {
    JournalRecord r;
    r.view = view;
    r.light = light;
    r.status = status;
    r.view_achieved = Direction::from_spherical(Degrees(30.000001), Degrees(120));
    r.light_achieved = Direction::from_spherical(Degrees(45), Degrees(359.5));
    if (status == SampleStatus::Captured) {
        r.file = sample_file_name(view, light);
        r.checksum = "fnv1a64:0123456789abcdef";
    } else {
        r.reason = "camera failed:\tno\nimage";
    }
    return r;
}
}  // namespace

TEST_CASE("journal: lines round trip") {
    JournalRecord r = record(3, 4, SampleStatus::Captured), back;
    std::string why;
    REQUIRE(parse_journal_line(format_journal_line(r), &back, &why));
    CHECK(back.view == 3);
    CHECK(back.light == 4);
    CHECK(back.status == SampleStatus::Captured);
    CHECK(back.file == "images/v003_l004.exr");
    CHECK(back.checksum == r.checksum);
    CHECK(back.view_achieved.angle_to(r.view_achieved).value < 1e-12);
    CHECK(back.light_achieved.angle_to(r.light_achieved).value < 1e-12);
    // the same record always gives the same line (resumed runs journal identically)
    CHECK(format_journal_line(back) == format_journal_line(r));

    JournalRecord m = record(1, 0, SampleStatus::Missing);
    REQUIRE(parse_journal_line(format_journal_line(m), &back, &why));
    CHECK(back.status == SampleStatus::Missing);
    CHECK(back.reason == "camera failed: no image");  // tabs/newlines cannot split a line
}

TEST_CASE("journal: a garbled line is recognised") {
    std::string line = format_journal_line(record(3, 4, SampleStatus::Captured));
    line[20] = line[20] == '1' ? '2' : '1';
    JournalRecord back;
    std::string why;
    CHECK_FALSE(parse_journal_line(line, &back, &why));
    CHECK_THAT(why, Catch::Contains("garbled"));
}

TEST_CASE("journal: appended records read back — a torn last line is skipped and cut") {
    fs::path dir = test::fresh_dir("journal");
    CHECK(read_journal(dir).empty());
    {
        JournalWriter w(dir);
        w.append(record(0, 0, SampleStatus::Captured));
        w.append(record(0, 1, SampleStatus::Missing));
    }
    REQUIRE(read_journal(dir).size() == 2);
    // a crash in the middle of the third append
    std::string third = format_journal_line(record(0, 2, SampleStatus::Captured));
    std::ofstream(dir / "journal.log", std::ios::app | std::ios::binary)
        << third.substr(0, third.size() / 2);
    auto recs = read_journal(dir);
    REQUIRE(recs.size() == 2);
    CHECK(recs[1].status == SampleStatus::Missing);
    {
        JournalWriter w(dir);  // resuming cuts the torn tail
        w.append(record(0, 2, SampleStatus::Captured));
    }
    recs = read_journal(dir);
    REQUIRE(recs.size() == 3);
    CHECK(recs[2].view == 0);
    CHECK(recs[2].light == 2);
    CHECK(test::read_bytes(dir / "journal.log").find(third + "\n") != std::string::npos);
}

TEST_CASE("journal: corruption before the last line is an error with the line number") {
    fs::path dir = test::fresh_dir("journal_bad");
    {
        JournalWriter w(dir);
        w.append(record(0, 0, SampleStatus::Captured));
    }
    std::ofstream(dir / "journal.log", std::ios::app) << "sample\tview=x\n";
    {
        JournalWriter w(dir);
        w.append(record(0, 1, SampleStatus::Captured));
    }
    CHECK_THROWS_WITH(read_journal(dir), Catch::Contains("journal.log:2: no line checksum"));
}

TEST_CASE("journal: applied over a manifest, the last record of a pair wins") {
    fs::path dir = test::fresh_dir("apply");
    Dataset d = make_dataset(dir, test::small_sampling(2, 3), "arm4", "cam", 1, 8, 8, 3);
    apply_journal(d, {record(1, 2, SampleStatus::Missing), record(1, 2, SampleStatus::Captured),
                      record(0, 1, SampleStatus::Missing)});
    CHECK(d.find(1, 2)->status == SampleStatus::Captured);
    CHECK(d.find(1, 2)->file == "images/v001_l002.exr");
    CHECK(d.find(1, 2)->reason.empty());
    CHECK(d.find(0, 1)->status == SampleStatus::Missing);
    CHECK_THAT(d.find(0, 1)->reason, Catch::StartsWith("camera failed:"));
    CHECK(d.find(1, 2)->view_achieved.theta_deg().value == Approx(30.000001));
    CHECK_THROWS_WITH(apply_journal(d, {record(5, 0, SampleStatus::Captured)}),
                      Catch::Contains("view 5 light 0 is not a pair of the sampling"));
}

namespace {
/// `line` with its body edited and the line checksum made valid again (a tampered line).
std::string retagged(const std::string& line, const std::string& from, const std::string& to) {
    std::string body = line.substr(0, line.rfind("\tline="));
    body.replace(body.find(from), from.size(), to);
    // format_journal_line would rewrite the values: tag the tampered body directly.
    return body + "\tline=" + bytes_checksum(body);
}
}  // namespace

TEST_CASE("journal: out-of-range values with a valid checksum are rejected with file:line") {
    const std::string good = format_journal_line(record(1, 2, SampleStatus::Missing));
    JournalRecord r;
    std::string why;
    REQUIRE(parse_journal_line(good, &r, &why));
    auto reason = [&](const std::string& line) {
        JournalRecord back;
        std::string w;
        CHECK_FALSE(parse_journal_line(line, &back, &w));
        return w;
    };
    CHECK(reason(retagged(good, "view_theta=30.000001", "view_theta=95")) ==
          "view_theta=95 is outside [0, 90] degrees");
    CHECK(reason(retagged(good, "light_theta=45", "light_theta=nan")) ==
          "light_theta=nan is outside [0, 90] degrees");
    CHECK(reason(retagged(good, "view_phi=120", "view_phi=1e300")) ==
          "view_phi=1e300 is outside [-360, 360] degrees");
    CHECK(reason(retagged(good, "view=1", "view=-4")) == "view id -4 is outside [0, 4096)");

    const fs::path dir = test::fresh_dir("journal-range");
    {
        std::ofstream out(dir / "journal.log");
        out << good << "\n" << retagged(good, "light_theta=45", "light_theta=nan") << "\n";
    }
    CHECK_THROWS_WITH(read_journal(dir), (dir / "journal.log").string() +
                                             ":2: light_theta=nan is outside [0, 90] degrees");
}

TEST_CASE("journal: two pairs naming one file or a file outside the folder are rejected") {
    const fs::path dir = test::fresh_dir("journal-files");
    JournalRecord a = record(0, 0, SampleStatus::Captured),
                  b = record(1, 1, SampleStatus::Captured);
    b.file = a.file;
    {
        std::ofstream out(dir / "journal.log");
        out << format_journal_line(a) << "\n" << format_journal_line(b) << "\n";
    }
    CHECK_THROWS_WITH(read_journal(dir),
                      Catch::EndsWith(":2: file 'images/v000_l000.exr' of view 1 light 1 is also "
                                      "the file of view 0 light 0 (line 1): one file per pair"));
    // A pair redone under the same name, or a file freed by a later record, is fine.
    JournalRecord a_missing = record(0, 0, SampleStatus::Missing);
    {
        std::ofstream out(dir / "journal.log");
        out << format_journal_line(a) << "\n"
            << format_journal_line(a) << "\n"
            << format_journal_line(a_missing) << "\n"
            << format_journal_line(b) << "\n";
    }
    CHECK(read_journal(dir).size() == 4);

    JournalRecord escape = record(2, 2, SampleStatus::Captured), back;
    escape.file = "../outside.exr";
    std::string why;
    CHECK_FALSE(parse_journal_line(format_journal_line(escape), &back, &why));
    CHECK(why == "file '../outside.exr' is not inside the dataset folder");
}
