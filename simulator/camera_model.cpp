#include "simulator/camera_model.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/yaml_fields.h"

namespace btf {

std::array<double, 2> distort(const Intrinsics& k, double x, double y) {
    double r2 = x * x + y * y;
    double radial = 1 + r2 * (k.k1 + r2 * (k.k2 + r2 * k.k3));
    return {x * radial + 2 * k.p1 * x * y + k.p2 * (r2 + 2 * x * x),
            y * radial + k.p1 * (r2 + 2 * y * y) + 2 * k.p2 * x * y};
}

double vignetting(const Intrinsics& k, const SensorOptics& s, double u, double v) {
    double x = u - k.cx, y = v - k.cy;
    double r2 =
        (x * x + y * y) / (0.25 * (double(k.width) * k.width + double(k.height) * k.height));
    return 1 + r2 * (s.vignetting_v1 + r2 * s.vignetting_v2);
}

std::vector<std::string> camera_model_names() {
    return {"default", "default-srgb"};
}

namespace {

CameraModel builtin(const std::string& name) {
    CameraModel m;
    m.name = name;
    // A 640 x 480 crop of a machine-vision sensor behind a long lens, mildly barrel
    // distorted and slightly off-centre, as a real one is.
    m.intrinsics = {640, 480, 2900, 2894, 322.5, 237.0, -0.12, 0.08, 0.0, 0.0006, -0.0004};
    if (name == "default-srgb") {
        m.sensor.encoding = PixelEncoding::Srgb8;
        m.sensor.bits = 8;
    }
    return m;
}

PixelEncoding parse_encoding(YamlMap& m, const std::string& key) {
    std::string v = m.optional<std::string>(key, "linear");
    if (v == "linear") return PixelEncoding::Linear;
    if (v == "srgb8") return PixelEncoding::Srgb8;
    m.fail(key, fmt::format("'{}' is not an encoding (linear, srgb8)", v));
}

}  // namespace

void validate(const CameraModel& m, const std::string& source) {
    auto bad = [&](const std::string& field, const std::string& what) {
        throw InputError(source, fmt::format("{}: {}", field, what));
    };
    const Intrinsics& k = m.intrinsics;
    if (k.width < 16 || k.height < 16 || k.width > 16384 || k.height > 16384)
        bad("intrinsics.width/height",
            fmt::format("{} x {} must lie in [16, 16384]", k.width, k.height));
    if (!(k.fx > 0) || !(k.fy > 0) || !std::isfinite(k.fx) || !std::isfinite(k.fy))
        bad("intrinsics.fx/fy", "must be positive");
    for (double d : {k.cx, k.cy, k.k1, k.k2, k.k3, k.p1, k.p2})
        if (!std::isfinite(d)) bad("intrinsics", "values must be finite");
    const SensorOptics& s = m.sensor;
    if (!(s.full_well_electrons >= 1)) bad("sensor.full_well_electrons", "must be at least 1");
    if (!(s.read_noise_electrons >= 0)) bad("sensor.read_noise_electrons", "must be >= 0");
    if (!(s.black_level >= 0 && s.black_level < 0.5))
        bad("sensor.black_level", "must lie in [0, 0.5)");
    if (s.bits < 0 || s.bits > 16)
        bad("sensor.bits", fmt::format("{} must lie in [0, 16]", s.bits));
    if (s.encoding == PixelEncoding::Srgb8 && s.bits != 8)
        bad("sensor.bits", "an srgb8 camera has 8 bits");
    if (vignetting(k, s, 0, 0) <= 0.05 || vignetting(k, s, k.width, k.height) <= 0.05)
        bad("sensor.vignetting_v1/v2", "darken the corners below 5 %");
    const RigGeometry& r = m.rig;
    if (!(r.camera_distance_mm > 10)) bad("rig.camera_distance_mm", "must exceed 10");
    if (!(r.lamp_distance_mm > 10)) bad("rig.lamp_distance_mm", "must exceed 10");
    if (!(r.lamp_irradiance > 0)) bad("rig.lamp_irradiance", "must be positive");
    for (double e : {r.tilt_offset_deg, r.turntable_offset_deg, r.camera_pan_deg, r.camera_tilt_deg,
                     r.camera_roll_deg})
        if (!(std::abs(e) <= 5)) bad("rig mounting errors", "must lie within +-5 degrees");
    if (!(r.axis_jitter_deg >= 0 && r.axis_jitter_deg <= 1))
        bad("rig.axis_jitter_deg", "must lie in [0, 1]");
    if (!m.response.empty() && m.response.size() != 256) bad("response", "needs 256 entries");
}

CameraModel load_camera_model(const std::string& name_or_path) {
    for (const std::string& n : camera_model_names())
        if (n == name_or_path) return builtin(n);
    const std::string& src = name_or_path;
    if (!std::filesystem::exists(name_or_path)) {
        std::string known;
        for (const std::string& n : camera_model_names()) known += (known.empty() ? "" : ", ") + n;
        throw InputError(src,
                         fmt::format("no such camera model file (built-in models: {})", known));
    }
    YamlMap root(load_yaml_file(name_or_path), src, "");
    CameraModel m = builtin("default");
    m.name = root.optional<std::string>("name", std::filesystem::path(src).stem().string());
    {
        YamlMap k = root.map("intrinsics");
        Intrinsics& i = m.intrinsics;
        i.width = k.required<int>("width");
        i.height = k.required<int>("height");
        i.fx = k.required<double>("fx");
        i.fy = k.required<double>("fy");
        i.cx = k.required<double>("cx");
        i.cy = k.required<double>("cy");
        i.k1 = k.optional<double>("k1", 0);
        i.k2 = k.optional<double>("k2", 0);
        i.k3 = k.optional<double>("k3", 0);
        i.p1 = k.optional<double>("p1", 0);
        i.p2 = k.optional<double>("p2", 0);
        k.finish();
    }
    if (root.has("sensor")) {
        YamlMap s = root.map("sensor");
        SensorOptics& o = m.sensor;
        o.full_well_electrons = s.optional<double>("full_well_electrons", o.full_well_electrons);
        o.read_noise_electrons = s.optional<double>("read_noise_electrons", o.read_noise_electrons);
        o.black_level = s.optional<double>("black_level", o.black_level);
        o.encoding = parse_encoding(s, "encoding");
        o.bits = s.optional<int>("bits", o.encoding == PixelEncoding::Srgb8 ? 8 : o.bits);
        o.vignetting_v1 = s.optional<double>("vignetting_v1", o.vignetting_v1);
        o.vignetting_v2 = s.optional<double>("vignetting_v2", o.vignetting_v2);
        s.finish();
    }
    if (root.has("rig")) {
        YamlMap r = root.map("rig");
        RigGeometry& g = m.rig;
        g.camera_distance_mm = r.optional<double>("camera_distance_mm", g.camera_distance_mm);
        g.lamp_distance_mm = r.optional<double>("lamp_distance_mm", g.lamp_distance_mm);
        g.lamp_irradiance = r.optional<double>("lamp_irradiance", g.lamp_irradiance);
        g.tilt_offset_deg = r.optional<double>("tilt_offset_deg", g.tilt_offset_deg);
        g.turntable_offset_deg = r.optional<double>("turntable_offset_deg", g.turntable_offset_deg);
        g.camera_pan_deg = r.optional<double>("camera_pan_deg", g.camera_pan_deg);
        g.camera_tilt_deg = r.optional<double>("camera_tilt_deg", g.camera_tilt_deg);
        g.camera_roll_deg = r.optional<double>("camera_roll_deg", g.camera_roll_deg);
        g.axis_jitter_deg = r.optional<double>("axis_jitter_deg", g.axis_jitter_deg);
        r.finish();
    }
    if (root.has("calibration")) {
        YamlMap c = root.map("calibration");
        m.calibration_rms_px = c.required<double>("rms_px");
        m.calibration_views = c.required<int>("views");
        c.finish();
    }
    if (root.has("response")) {
        YAML::Node r = root.child("response");
        if (!r.IsSequence() || r.size() != 256)
            throw InputError(yaml_where(src, r), "key 'response': needs a list of 256 [r, g, b]");
        for (const YAML::Node& e : r) {
            if (!e.IsSequence() || e.size() != 3)
                throw InputError(yaml_where(src, e), "key 'response': each entry is [r, g, b]");
            m.response.push_back({float(yaml_as<double>(e[0], src, "response")),
                                  float(yaml_as<double>(e[1], src, "response")),
                                  float(yaml_as<double>(e[2], src, "response"))});
        }
    }
    root.finish();
    validate(m, src);
    return m;
}

void save_camera_model(const std::filesystem::path& path, const CameraModel& m) {
    YAML::Emitter out;
    out.SetDoublePrecision(10);
    out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << m.name;
    const Intrinsics& i = m.intrinsics;
    out << YAML::Key << "intrinsics" << YAML::Value << YAML::BeginMap;
    out << YAML::Key << "width" << YAML::Value << i.width << YAML::Key << "height" << YAML::Value
        << i.height;
    for (auto [k, v] : {std::pair{"fx", i.fx},
                        {"fy", i.fy},
                        {"cx", i.cx},
                        {"cy", i.cy},
                        {"k1", i.k1},
                        {"k2", i.k2},
                        {"k3", i.k3},
                        {"p1", i.p1},
                        {"p2", i.p2}})
        out << YAML::Key << k << YAML::Value << v;
    out << YAML::EndMap;
    const SensorOptics& s = m.sensor;
    out << YAML::Key << "sensor" << YAML::Value << YAML::BeginMap;
    for (auto [k, v] : {std::pair{"full_well_electrons", s.full_well_electrons},
                        {"read_noise_electrons", s.read_noise_electrons},
                        {"black_level", s.black_level},
                        {"vignetting_v1", s.vignetting_v1},
                        {"vignetting_v2", s.vignetting_v2}})
        out << YAML::Key << k << YAML::Value << v;
    out << YAML::Key << "bits" << YAML::Value << s.bits;
    out << YAML::Key << "encoding" << YAML::Value
        << (s.encoding == PixelEncoding::Srgb8 ? "srgb8" : "linear");
    out << YAML::EndMap;
    const RigGeometry& g = m.rig;
    out << YAML::Key << "rig" << YAML::Value << YAML::BeginMap;
    for (auto [k, v] : {std::pair{"camera_distance_mm", g.camera_distance_mm},
                        {"lamp_distance_mm", g.lamp_distance_mm},
                        {"lamp_irradiance", g.lamp_irradiance},
                        {"tilt_offset_deg", g.tilt_offset_deg},
                        {"turntable_offset_deg", g.turntable_offset_deg},
                        {"camera_pan_deg", g.camera_pan_deg},
                        {"camera_tilt_deg", g.camera_tilt_deg},
                        {"camera_roll_deg", g.camera_roll_deg},
                        {"axis_jitter_deg", g.axis_jitter_deg}})
        out << YAML::Key << k << YAML::Value << v;
    out << YAML::EndMap;
    if (m.calibration_rms_px) {
        out << YAML::Key << "calibration" << YAML::Value << YAML::BeginMap;
        out << YAML::Key << "rms_px" << YAML::Value << *m.calibration_rms_px;
        out << YAML::Key << "views" << YAML::Value << m.calibration_views;
        out << YAML::EndMap;
    }
    if (!m.response.empty()) {
        out << YAML::Key << "response" << YAML::Value << YAML::BeginSeq;
        for (const auto& e : m.response)
            out << YAML::Flow << YAML::BeginSeq << e[0] << e[1] << e[2] << YAML::EndSeq;
        out << YAML::EndSeq;
    }
    out << YAML::EndMap;
    write_file_atomically(path, std::string(out.c_str()) + "\n");
}

}  // namespace btf
