#include "dataset/journal.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "core/error.h"
#include "dataset/checksum.h"

namespace btf {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kLineTag = "\tline=";

/// Journal values are single tab-free, newline-free tokens.
std::string clean(std::string s) {
    for (char& c : s)
        if (c == '\t' || c == '\n' || c == '\r') c = ' ';
    return s;
}

bool parse_int(const std::string& s, int* v) {
    auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), *v);
    return ec == std::errc() && end == s.data() + s.size();
}

bool parse_double(const std::string& s, double* v) {
    auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), *v);
    return ec == std::errc() && end == s.data() + s.size();
}

}  // namespace

std::string format_journal_line(const JournalRecord& r) {
    std::string body = fmt::format(
        "sample\tview={}\tlight={}\tstatus={}\tview_theta={}\tview_phi={}\tlight_theta={}"
        "\tlight_phi={}\tfile={}\tchecksum={}\treason={}",
        r.view, r.light, sample_status_name(r.status), format_degrees(r.view_achieved.theta_deg()),
        format_degrees(r.view_achieved.phi_deg()), format_degrees(r.light_achieved.theta_deg()),
        format_degrees(r.light_achieved.phi_deg()), clean(r.file), clean(r.checksum),
        clean(r.reason));
    return body + std::string(kLineTag) + bytes_checksum(body);
}

bool parse_journal_line(const std::string& line, JournalRecord* r, std::string* why) {
    size_t tag = line.rfind(kLineTag);
    if (tag == std::string::npos) return *why = "no line checksum", false;
    std::string body = line.substr(0, tag);
    if (line.substr(tag + kLineTag.size()) != bytes_checksum(body))
        return *why = "line checksum does not match (garbled line)", false;
    std::map<std::string, std::string> f;
    std::stringstream ss(body);
    std::string field;
    bool first = true;
    while (std::getline(ss, field, '\t')) {
        if (first) {
            if (field != "sample") return *why = "unknown record '" + field + "'", false;
            first = false;
            continue;
        }
        size_t eq = field.find('=');
        if (eq == std::string::npos) return *why = "field '" + field + "' has no '='", false;
        f[field.substr(0, eq)] = field.substr(eq + 1);
    }
    for (const char* k : {"view", "light", "status", "view_theta", "view_phi", "light_theta",
                          "light_phi", "file", "checksum", "reason"})
        if (!f.count(k)) return *why = fmt::format("field '{}' missing", k), false;
    double vt, vp, lt, lp;
    if (!parse_int(f["view"], &r->view) || !parse_int(f["light"], &r->light))
        return *why = "bad view or light id", false;
    for (auto [key, id] : {std::pair{"view", r->view}, std::pair{"light", r->light}})
        if (id < 0 || id >= kMaxSamplingDirections)
            return *why =
                       fmt::format("{} id {} is outside [0, {})", key, id, kMaxSamplingDirections),
                   false;
    if (!parse_double(f["view_theta"], &vt) || !parse_double(f["view_phi"], &vp) ||
        !parse_double(f["light_theta"], &lt) || !parse_double(f["light_phi"], &lp))
        return *why = "bad angle", false;
    // from_chars reads "nan" and "inf" too; achieved directions lie on the hemisphere.
    for (auto [key, v] : {std::pair{"view_theta", vt}, std::pair{"light_theta", lt}})
        if (!(v >= 0 && v <= 90))
            return *why = fmt::format("{}={} is outside [0, 90] degrees", key, f[key]), false;
    for (auto [key, v] : {std::pair{"view_phi", vp}, std::pair{"light_phi", lp}})
        if (!(v >= -360 && v <= 360))
            return *why = fmt::format("{}={} is outside [-360, 360] degrees", key, f[key]), false;
    const std::string& st = f["status"];
    if (st == "captured")
        r->status = SampleStatus::Captured;
    else if (st == "missing")
        r->status = SampleStatus::Missing;
    else if (st == "excluded")
        r->status = SampleStatus::Excluded;
    else
        return *why = "unknown status '" + st + "'", false;
    r->view_achieved = Direction::from_spherical(Degrees(vt), Degrees(vp));
    r->light_achieved = Direction::from_spherical(Degrees(lt), Degrees(lp));
    r->file = f["file"];
    r->checksum = f["checksum"];
    r->reason = f["reason"];
    if (r->status == SampleStatus::Captured && (r->file.empty() || r->checksum.empty()))
        return *why = "captured sample without file or checksum", false;
    if (!r->file.empty()) {
        const fs::path p(r->file);
        bool leaves = p.is_absolute();
        for (const auto& part : p) leaves = leaves || part == "..";
        if (leaves)
            return *why = fmt::format("file '{}' is not inside the dataset folder", r->file), false;
    }
    return true;
}

std::vector<JournalRecord> read_journal(const fs::path& dir) {
    fs::path path = dir / "journal.log";
    std::vector<JournalRecord> out;
    std::error_code ec;
    if (!fs::exists(path, ec)) return out;
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path.string(), "cannot open");
    const std::uintmax_t bytes = fs::file_size(path, ec);
    if (!ec && bytes > kMaxJournalBytes)
        throw InputError(path.string(), fmt::format("{} bytes is more than a journal holds (at "
                                                    "most {} MiB)",
                                                    bytes, kMaxJournalBytes >> 20));
    std::stringstream ss;
    ss << in.rdbuf();
    std::string text = ss.str();
    size_t pos = 0;
    int line_no = 0;
    // One file per pair: the file each pair's latest record names, and where.
    std::map<std::pair<int, int>, std::string> file_of;
    std::map<std::string, std::pair<std::pair<int, int>, int>> owner;  // file -> (pair, line)
    while (pos < text.size()) {
        size_t nl = text.find('\n', pos);
        ++line_no;
        if (nl == std::string::npos) break;  // torn last append: the sample is redone
        std::string line = text.substr(pos, nl - pos);
        pos = nl + 1;
        if (line.empty() || line[0] == '#') continue;
        JournalRecord r;
        std::string why;
        if (!parse_journal_line(line, &r, &why))
            throw InputError(fmt::format("{}:{}", path.string(), line_no), why);
        const std::pair pair{r.view, r.light};
        if (auto old = file_of.find(pair); old != file_of.end()) {
            owner.erase(old->second);
            file_of.erase(old);
        }
        if (!r.file.empty()) {
            const std::string key = fs::path(r.file).lexically_normal().string();
            auto [it, fresh] = owner.emplace(key, std::pair{pair, line_no});
            if (!fresh)
                throw InputError(fmt::format("{}:{}", path.string(), line_no),
                                 fmt::format("file '{}' of view {} light {} is also the file of "
                                             "view {} light {} (line {}): one file per pair",
                                             r.file, r.view, r.light, it->second.first.first,
                                             it->second.first.second, it->second.second));
            file_of.emplace(pair, key);
        }
        out.push_back(std::move(r));
    }
    return out;
}

JournalWriter::JournalWriter(const fs::path& dir) : path_(dir / "journal.log") {
    fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0)
        throw Error(
            fmt::format("{}: cannot open for appending: {}", path_.string(), std::strerror(errno)),
            errno == EACCES || errno == ENOENT ? ErrorKind::Input : ErrorKind::Runtime);
    // Cut a torn last line (no newline) so the next record starts cleanly.
    off_t size = ::lseek(fd_, 0, SEEK_END);
    off_t keep = size;
    char c;
    while (keep > 0 && ::pread(fd_, &c, 1, keep - 1) == 1 && c != '\n') --keep;
    if (keep != size) {
        if (::ftruncate(fd_, keep) != 0 || ::fsync(fd_) != 0)
            throw Error(fmt::format("{}: cannot repair a torn last line: {}", path_.string(),
                                    std::strerror(errno)));
    }
    ::lseek(fd_, 0, SEEK_END);
}

JournalWriter::~JournalWriter() {
    if (fd_ >= 0) ::close(fd_);
}

void JournalWriter::append(const JournalRecord& record) {
    std::string line = format_journal_line(record) + "\n";
    const char* p = line.data();
    size_t left = line.size();
    while (left > 0) {
        ssize_t n = ::write(fd_, p, left);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0)
            throw Error(fmt::format("{}: cannot append: {}", path_.string(), std::strerror(errno)));
        p += n;
        left -= size_t(n);
    }
    if (::fsync(fd_) != 0)
        throw Error(
            fmt::format("{}: cannot flush to disk: {}", path_.string(), std::strerror(errno)));
}

void apply_journal(Dataset& dataset, const std::vector<JournalRecord>& records) {
    for (const auto& r : records) {
        DatasetEntry* e = dataset.find(r.view, r.light);
        if (!e)
            throw InputError(
                (dataset.dir / "journal.log").string(),
                fmt::format("view {} light {} is not a pair of the sampling", r.view, r.light));
        e->status = r.status;
        e->view_achieved = r.view_achieved;
        e->light_achieved = r.light_achieved;
        e->file = r.file;
        e->checksum = r.checksum;
        e->reason = r.reason;
    }
}

}  // namespace btf
