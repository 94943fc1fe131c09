#include "core/atomic_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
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
