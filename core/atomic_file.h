// AtomicFile: write a file under a temporary name in the same folder and rename it into
// place on commit(), so readers and crashes never see a half-written file.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace btf {

class AtomicFile {
  public:
    /// Picks a temporary name beside `path` that keeps its extension (writers that choose
    /// the format by extension, like OpenImageIO, still work). Throws btf::FileError if the folder
    /// is missing or not writable.
    explicit AtomicFile(std::filesystem::path path);
    ~AtomicFile();  // removes the temporary file unless committed
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    const std::filesystem::path& temp_path() const { return temp_; }
    const std::filesystem::path& path() const { return path_; }

    /// fsyncs the temporary file and renames it over `path`.
    void commit();

  private:
    std::filesystem::path path_, temp_;
    bool committed_ = false;
};

/// True for a name AtomicFile gives its temporaries: ".STEM.tmp-PID-N" plus the target's
/// extension (".dataset.tmp-4711-0.yaml").
bool is_atomic_temporary_name(const std::string& name);

/// The writer's process id in a temporary's name, or 0 if it is not one.
long atomic_temporary_pid(const std::string& name);

/// Temporaries in `dir` (not its subfolders) whose writer is gone: left by a killed run.
/// A temporary of a live process (this one included) is never listed.
std::vector<std::filesystem::path> stale_temporaries(const std::filesystem::path& dir);

/// Removes stale_temporaries(dir); returns what it removed. Files it cannot remove (a
/// read-only folder) are left, silently: they are harmless and `btf dataset verify`
/// reports them.
std::vector<std::filesystem::path> remove_stale_temporaries(const std::filesystem::path& dir);

/// Writes `contents` to `path` atomically (text files: YAML, SVG, HTML).
void write_file_atomically(const std::filesystem::path& path, const std::string& contents);

}  // namespace btf
