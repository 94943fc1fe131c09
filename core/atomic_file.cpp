#include "core/atomic_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "core/error.h"

namespace btf {

namespace fs = std::filesystem;

namespace {

std::atomic<unsigned> temp_counter{0};

void fsync_path(const fs::path& p, const fs::path& reported) {
    int fd = ::open(p.c_str(), O_RDONLY);
    if (fd < 0)
        throw FileError(reported.string(),
                        fmt::format("cannot reopen to flush: {}", std::strerror(errno)),
                        FileProblem::Failed);
    int rc = ::fsync(fd);
    int err = errno;
    ::close(fd);
    if (rc != 0)
        throw FileError(reported.string(),
                        fmt::format("cannot flush to disk: {}", std::strerror(err)),
                        FileProblem::Failed);
}

}  // namespace

AtomicFile::AtomicFile(fs::path path) : path_(std::move(path)) {
    fs::path dir = path_.parent_path();
    if (dir.empty()) dir = ".";
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        throw FileError(path_.string(), fmt::format("folder {} does not exist", dir.string()),
                        FileProblem::Missing);
    if (::access(dir.c_str(), W_OK) != 0)
        throw FileError(path_.string(), fmt::format("folder {} is not writable", dir.string()),
                        FileProblem::Unusable);
    temp_ = dir / fmt::format(".{}.tmp-{}-{}{}", path_.stem().string(), ::getpid(),
                              temp_counter.fetch_add(1), path_.extension().string());
}

AtomicFile::~AtomicFile() {
    if (!committed_) {
        std::error_code ec;
        fs::remove(temp_, ec);
    }
}

void AtomicFile::commit() {
    fsync_path(temp_, path_);
    std::error_code ec;
    fs::rename(temp_, path_, ec);
    if (ec)
        throw FileError(path_.string(), "cannot rename into place: " + ec.message(),
                        FileProblem::Failed);
    committed_ = true;
}

long atomic_temporary_pid(const std::string& name) {
    // ".STEM.tmp-PID-N[.EXT]": the last ".tmp-" starts the tail (a stem may hold one too).
    if (name.size() < 2 || name[0] != '.') return 0;
    const size_t tag = name.rfind(".tmp-");
    if (tag == std::string::npos || tag == 0) return 0;
    size_t i = tag + 5;
    auto digits = [&](long* value) {
        const size_t start = i;
        long v = 0;
        while (i < name.size() && std::isdigit(static_cast<unsigned char>(name[i])) &&
               i - start < 18)
            v = v * 10 + (name[i++] - '0');
        *value = v;
        return i > start;
    };
    long pid = 0, counter = 0;
    if (!digits(&pid) || i >= name.size() || name[i++] != '-' || !digits(&counter)) return 0;
    // What is left is the target's extension: empty, or "." and no further dot.
    if (i < name.size() && (name[i] != '.' || name.find('.', i + 1) != std::string::npos)) return 0;
    return pid > 0 ? pid : 0;
}

bool is_atomic_temporary_name(const std::string& name) {
    return atomic_temporary_pid(name) > 0;
}

std::vector<fs::path> stale_temporaries(const fs::path& dir) {
    std::vector<fs::path> out;
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
        const long pid = atomic_temporary_pid(it->path().filename().string());
        if (pid <= 0 || !it->is_regular_file(ec)) continue;
        // kill(pid, 0) fails with ESRCH only when no such process exists (EPERM: it does).
        if (pid != ::getpid() && ::kill(pid_t(pid), 0) != 0 && errno == ESRCH)
            out.push_back(it->path());
    }
    std::sort(out.begin(), out.end());
    return out;
}

std::vector<fs::path> remove_stale_temporaries(const fs::path& dir) {
    std::vector<fs::path> removed;
    for (const fs::path& p : stale_temporaries(dir)) {
        std::error_code ec;
        if (fs::remove(p, ec)) removed.push_back(p);
    }
    return removed;
}

void write_file_atomically(const fs::path& path, const std::string& contents) {
    AtomicFile file(path);
    {
        std::ofstream out(file.temp_path(), std::ios::binary);
        out.write(contents.data(), std::streamsize(contents.size()));
        out.flush();
        if (!out) throw FileError(path.string(), "write failed (disk full?)", FileProblem::Failed);
    }
    file.commit();
}

}  // namespace btf
