#include "acquisition/capture_job.h"

#include <fmt/format.h>

#include <optional>

#include "core/capture_header.h"
#include "core/error.h"
#include "core/yaml_fields.h"
#include "core/yaml_text.h"

namespace btf {

namespace fs = std::filesystem;

std::string pixel_format_name(PixelFormat f) {
    return f == PixelFormat::Half ? "half" : "float";
}

PixelFormat parse_pixel_format(const std::string& text, const std::string& where) {
    if (text == "half") return PixelFormat::Half;
    if (text == "float") return PixelFormat::Float;
    throw InputError(where, fmt::format("'{}' is not half or float", text));
}

std::string format_capture_job(const CaptureJob& j) {
    std::string s = "format: btfkit.capture/1\n";
    s += fmt::format("mode: {}\n", j.render_only ? "render-only" : "rig");
    if (j.render_only) {
        s += fmt::format("sampling: {{{}: {}}}\n", j.sampling_is_file ? "file" : "preset",
                         yaml_quoted(j.sampling));
    } else {
        s += fmt::format("schedule: {}\n", yaml_quoted(j.schedule));
        s += fmt::format("rig: {{simulate: {}, time_scale: {}, faults: {}, controllers: {{",
                         j.rig.simulate, yaml_number(j.rig.time_scale), yaml_quoted(j.rig.faults));
        std::string sep;
        for (const auto& [name, address] : j.rig.addresses) {
            s += fmt::format("{}{}: {}", sep, yaml_quoted(name), yaml_quoted(address));
            sep = ", ";
        }
        s += "}}\n";
    }
    s += fmt::format("seed: {}\n", j.seed);
    s += fmt::format("pixel_format: {}\n", pixel_format_name(j.pixel_format));
    const CameraSpec& c = j.camera;
    if (c.kind == "simulated")
        s += fmt::format(
            "camera: {{kind: simulated, surface: {}, size: {}, spp: {}, shadows: {}}}\n",
            yaml_quoted(c.surface), c.size, c.spp, c.shadows);
    else if (c.kind == "simulated-perspective")
        s += fmt::format(
            "camera: {{kind: simulated-perspective, surface: {}, camera_model: {}, size: {}, spp: "
            "{}, "
            "shadows: {}}}\n",
            yaml_quoted(c.surface), yaml_quoted(c.camera_model), c.size, c.spp, c.shadows);
    else
        s += fmt::format(
            "camera: {{kind: command, command: {}, extension: {}, timeout_s: {}, srgb: {}}}\n",
            yaml_quoted(c.command), yaml_quoted(c.extension), c.timeout_s, c.srgb);
    s += fmt::format("camera_attempts: {}\n", j.camera_attempts);
    s += fmt::format("stop_on_camera_failure: {}\n", j.stop_on_camera_failure);
    return s;
}

CaptureJob read_capture_job(const fs::path& dir) {
    fs::path file = dir / "capture.yaml";
    std::error_code ec;
    if (!fs::exists(file, ec))
        throw InputError(dir.string(), "no capture.yaml: not a folder made by btf capture");
    YamlMap top(load_yaml_file(file), file.string(), "");
    CaptureJob j;
    std::string format = top.required<std::string>("format");
    if (format != "btfkit.capture/1")
        top.fail("format", "'" + format + "' is not btfkit.capture/1");
    std::string mode = top.required<std::string>("mode");
    if (mode != "render-only" && mode != "rig")
        top.fail("mode", "'" + mode + "' is not render-only or rig");
    j.render_only = mode == "render-only";
    if (j.render_only) {
        YamlMap s = top.map("sampling");
        j.sampling_is_file = s.has("file");
        j.sampling = j.sampling_is_file ? s.required<std::string>("file")
                                        : s.required<std::string>("preset");
        s.finish();
    } else {
        j.schedule = top.required<std::string>("schedule");
        YamlMap r = top.map("rig");
        j.rig.simulate = r.required<bool>("simulate");
        j.rig.time_scale = r.required<double>("time_scale");
        if (!(j.rig.time_scale > 0)) r.fail("time_scale", "must be positive");
        j.rig.faults = r.required<std::string>("faults");
        YamlMap c = r.map("controllers");
        for (const std::string& name : c.keys())
            j.rig.addresses[name] = c.required<std::string>(name);
        c.finish();
        r.finish();
    }
    std::string seed = top.required<std::string>("seed");
    std::optional<uint64_t> parsed = parse_seed(seed);
    if (!parsed) top.fail("seed", "'" + seed + "' is not an unsigned 64-bit integer");
    j.seed = *parsed;
    j.pixel_format = parse_pixel_format(top.required<std::string>("pixel_format"), file.string());
    {
        YamlMap c = top.map("camera");
        j.camera.kind = c.required<std::string>("kind");
        if (j.camera.kind == "simulated" || j.camera.kind == "simulated-perspective") {
            j.camera.surface = c.required<std::string>("surface");
            if (j.camera.kind == "simulated-perspective")
                j.camera.camera_model = c.required<std::string>("camera_model");
            j.camera.size = c.required<int>("size");
            j.camera.spp = c.required<int>("spp");
            j.camera.shadows = c.required<bool>("shadows");
        } else if (j.camera.kind == "command") {
            j.camera.command = c.required<std::string>("command");
            j.camera.extension = c.required<std::string>("extension");
            j.camera.timeout_s = c.required<double>("timeout_s");
            j.camera.srgb = c.required<bool>("srgb");
        } else {
            c.fail("kind",
                   "'" + j.camera.kind + "' is not simulated, simulated-perspective or command");
        }
        c.finish();
    }
    j.camera_attempts = top.required<int>("camera_attempts");
    if (j.camera_attempts < 1) top.fail("camera_attempts", "must be at least 1");
    j.stop_on_camera_failure = top.required<bool>("stop_on_camera_failure");
    top.finish();
    return j;
}

}  // namespace btf
