// The check a consumer of a dataset's images runs before it uses them (btf fit): every
// captured file against its checksum in the manifest, so that a changed or damaged image is
// never learnt from without a word.
#pragma once

#include <cstddef>

#include "dataset/dataset.h"

namespace btf {

/// Checks every captured image's checksum (a progress bar unless `quiet`); returns how many
/// were checked. Throws btf::Error naming the first bad file, how many there are, and the
/// two ways on (redo them, or `skip_option` to use them as they are). Without `checksums`
/// only the manifest's own checks and each file's presence, for a reader that checks the
/// bytes as it reads them (load_checked_sample_image).
size_t require_intact_images(const Dataset& dataset, bool quiet, const char* skip_option,
                             bool checksums = true);

}  // namespace btf
