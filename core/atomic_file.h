// AtomicFile: write a file under a temporary name in the same folder and rename it into
// place on commit(), so readers and crashes never see a half-written file.
#pragma once

#include <filesystem>
#include <string>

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

/// Writes `contents` to `path` atomically (text files: YAML, SVG, HTML).
void write_file_atomically(const std::filesystem::path& path, const std::string& contents);

}  // namespace btf
