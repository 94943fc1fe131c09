// Inspecting a dataset folder: a summary for people (`btf dataset info`) and a verification
// of every captured file against its checksum and the manifest (`btf dataset verify`).
#pragma once

#include <string>
#include <vector>

#include "dataset/dataset.h"

namespace btf {

/// A human-readable summary: sampling, image size, counts by status, camera, seed.
std::string describe_dataset(const Dataset& dataset);

struct VerifyOptions {
    /// Read every captured file and check its checksum (false: only that it is there; for a
    /// reader that checks each file's bytes as it reads them, load_checked_sample_image).
    bool checksums = true;
    /// Also decode every image and check its size against the manifest (slower).
    bool decode_images = false;
    bool quiet = false;  ///< no progress bar
    /// A captured sample whose achieved camera or light direction is further than this
    /// (degrees) from its pair's is a problem: taken somewhere else than it is filed under
    /// (the nearest pairs of the built-in samplings are 7.5 degrees or more apart).
    double max_direction_error_deg = 3.0;
    /// Beyond this (degrees) it is a warning: the sample was taken where it is filed, but the
    /// fit, which builds its tensor on the sampling grid (view index x light index), puts it
    /// at its pair's nominal directions; a measuring camera (the perspective path records the
    /// directions measured from the plate's pose) shows how far the rig really was off.
    double grid_warning_deg = 1.0;
};

/// How far the captured samples' achieved directions are from their pairs' nominal ones
/// (degrees): mean and max for the camera and the light, and how many samples exceed the
/// warning threshold.
struct DirectionDeviation {
    size_t samples = 0, over_warning = 0;
    double mean_view_deg = 0, max_view_deg = 0, mean_light_deg = 0, max_light_deg = 0;
};

/// What verification found; one line per problem, naming the file.
struct VerifyReport {
    size_t checked = 0;  ///< captured entries whose file was checked
    size_t captured = 0, missing = 0, excluded = 0;
    std::vector<std::string> problems;           ///< bad or absent files (the dataset is damaged)
    std::vector<std::pair<int, int>> bad_pairs;  ///< (view, light) of each problem
    /// Captured files present but never listed in the manifest (left by an interrupted run),
    /// temporaries included.
    std::vector<std::string> stray_files;
    /// Temporaries of atomic writes whose writer is gone (a killed run), in DIR and
    /// DIR/images, relative to DIR: harmless, removed when a capture next opens the folder
    /// (those in images/ are also among stray_files).
    std::vector<std::string> stale_temporaries;
    DirectionDeviation deviation;
    /// Not damage: samples further than grid_warning_deg from their pair (one line).
    std::vector<std::string> warnings;
    bool intact() const { return problems.empty(); }
    bool complete() const { return intact() && missing == 0; }
};

/// Checks every captured entry: taken at its pair's directions (achieved vs requested), its
/// file present, checksum equal (and decodable at the manifest's size when asked), and sums
/// up the deviation of achieved from nominal directions. Never throws for a bad sample: it
/// is reported.
VerifyReport verify_dataset(const Dataset& dataset, const VerifyOptions& options = {});

}  // namespace btf
