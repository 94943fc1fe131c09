// The capture header: the EXR attributes every btfkit capture image shares, whoever made it
// (`btf render`, a rendered sampling folder, a dataset sample, an import): the sampling ids,
// the view and light directions the image was taken with, and the seed. One writer and one
// reader, so that every folder of captures describes its images the same way.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "core/direction.h"
#include "core/image.h"

namespace btf {

/// The shared fields of a capture's header.
struct CaptureHeader {
    /// The pair's ids in its sampling; absent for a lone render.
    std::optional<int> view_id, light_id;
    /// The directions the image was taken with (for a rig: those reached, not requested).
    Direction view, light;
    uint64_t seed = 0;
};

/// Adds the header to `attributes` (replacing fields of the same name): "btf:view_id" and
/// "btf:light_id" (when set), "btf:view_theta_deg", "btf:view_phi_deg",
/// "btf:light_theta_deg", "btf:light_phi_deg", and "btf:seed" (an int, or decimal text
/// beyond int range).
void add_capture_header(ImageAttributes& attributes, const CaptureHeader& header);

/// Reads the header back; InputError(where, "attribute 'btf:...': ...") when a field is
/// missing or has the wrong type. Older files still load: a seed stored as decimal text
/// whatever its size, ids stored as "btf:view" / "btf:light".
CaptureHeader read_capture_header(const ImageAttributes& attributes, const std::string& where);

/// A seed as files write it in text (YAML, older headers): the decimal digits of an unsigned
/// 64-bit integer; nullopt for anything else.
std::optional<uint64_t> parse_seed(std::string_view text);

/// "btf:NAME_theta_deg" and "btf:NAME_phi_deg" in degrees, the form of every direction in a
/// capture header (e.g. NAME = "view_requested").
void add_direction_attributes(ImageAttributes& attributes, const std::string& name,
                              const Direction& direction);

}  // namespace btf
