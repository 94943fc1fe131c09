// Helpers shared by acquisition's tests: fresh temporary folders and small samplings.
#pragma once

#include <filesystem>
#include <map>
#include <string>

#include "dataset/dataset.h"

namespace btf::test {

/// An empty folder under the system temp dir, unique per test name and process.
std::filesystem::path fresh_dir(const std::string& name);

/// A small sampling: `views` directions on a ring at 30 degrees and `lights` at 45 degrees
/// (plus the pole first), ids in order.
Sampling small_sampling(int views, int lights);

/// The bytes of every file of a finished dataset that must match between runs:
/// dataset.yaml, journal.log and each image.
std::map<std::string, std::string> dataset_bytes(const std::filesystem::path& dir);

/// The complete lines of DIR/journal.log (0 when there is none).
size_t journal_lines(const std::filesystem::path& dir);

/// Reads a whole file as bytes.
std::string read_bytes(const std::filesystem::path& path);

}  // namespace btf::test
