// Dataset: a captured (or rendered, or imported) BTF on disk and its manifest.
// Layout: DIR/dataset.yaml (format btfkit.dataset/1), DIR/journal.log, DIR/images/*.exr.
// The manifest is the journal folded over the sampling's pairs and is rewritten atomically;
// readers (fitting/, `btf dataset`) use read_dataset and load_sample_image only.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/direction.h"
#include "core/error.h"
#include "core/image.h"
#include "core/sampling.h"

namespace btf {

/// What the dataset holds for one (view, light) pair.
enum class SampleStatus { Captured, Missing, Excluded };

/// "captured", "missing", "excluded" (the manifest's words).
std::string_view sample_status_name(SampleStatus status);

/// One (view, light) pair of the sampling.
struct DatasetEntry {
    int view = 0, light = 0;
    Direction view_requested, light_requested, view_achieved, light_achieved;
    /// Relative to the dataset folder, e.g. "images/v012_l003.exr"; empty unless captured.
    std::string file;
    /// "fnv1a64:<16 hex digits>" of the file's bytes; empty unless captured.
    std::string checksum;
    SampleStatus status = SampleStatus::Missing;
    /// Why a sample is missing or excluded (e.g. "camera failed: ..."); empty otherwise.
    std::string reason;
};

/// A dataset folder's manifest in memory.
struct Dataset {
    std::filesystem::path dir;
    Sampling sampling;
    /// Free-text descriptions: the rig, and the camera (the surface spec for the simulator).
    std::string rig_name, camera;
    uint64_t seed = 0;
    int width = 0, height = 0, channels = 0;
    /// One per (view, light) pair of the sampling, in the order view-major, light-minor.
    std::vector<DatasetEntry> entries;

    /// The entry for a pair, or nullptr when the sampling has no such pair.
    const DatasetEntry* find(int view, int light) const;
    DatasetEntry* find(int view, int light);
    /// Number of entries with this status.
    size_t count(SampleStatus status) const;
};

/// The manifest format tag written to and required in dataset.yaml.
inline constexpr std::string_view kDatasetFormat = "btfkit.dataset/1";

/// Reads DIR/dataset.yaml strictly: every problem is an InputError "dataset.yaml:line: ...",
/// a missing folder or manifest a FileError.
Dataset read_dataset(const std::filesystem::path& dir);

/// Reads the EXR of a captured entry; InputError if it is not captured, missing, or its size
/// differs from the dataset's.
Image load_sample_image(const Dataset& dataset, const DatasetEntry& entry);

/// A captured file whose bytes are not the ones the manifest's checksum records.
class ChecksumMismatch : public Error {
  public:
    using Error::Error;
};

/// The same, reading the file once: its bytes are checked against the entry's checksum
/// (ChecksumMismatch naming the file when they differ) and decoded from memory.
Image load_checked_sample_image(const Dataset& dataset, const DatasetEntry& entry);

/// A new manifest: one Missing entry per (view, light) pair, requested = achieved =
/// the sampling's directions.
Dataset make_dataset(std::filesystem::path dir, Sampling sampling, std::string rig_name,
                     std::string camera, uint64_t seed, int width, int height, int channels);

/// The relative file name of a pair's image: "images/v012_l003.exr".
std::string sample_file_name(int view, int light);

/// The EXR header attributes of a sample: the capture header (core/capture_header.h: ids,
/// achieved angles, seed) plus the requested angles and the camera.
ImageAttributes sample_attributes(const Dataset& dataset, const DatasetEntry& entry);

/// An angle as manifests and journals write it: 12 significant digits, so that
/// text -> Direction -> text is stable. For angles in [0, 360]; 360 is written 0 (an
/// azimuth that wraps).
std::string format_degrees(Degrees angle);

/// dataset.yaml's text for a dataset (deterministic: no timestamps, angles by
/// format_degrees), so an interrupted and resumed run writes the same bytes as an
/// uninterrupted one.
std::string format_dataset_manifest(const Dataset& dataset);

/// Writes DIR/dataset.yaml atomically (creating DIR and DIR/images if needed), first
/// removing the temporaries killed runs left in DIR (remove_stale_temporaries).
void write_dataset_manifest(const Dataset& dataset);

}  // namespace btf
