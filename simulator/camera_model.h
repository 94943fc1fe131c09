// CameraModel: a real camera as the rig holds it, for the simulated perspective camera and
// the acquisition side that undoes it: pinhole intrinsics with Brown-Conrady distortion, the
// sensor (size, full well, noise, black level, bits, output encoding), vignetting, and the
// rig geometry around it (camera and lamp distances, small mounting errors). Stored as
// camera.yaml; `btf calibrate camera` writes the calibrated part back.
#pragma once

#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace btf {

/// Pinhole intrinsics in pixels and Brown-Conrady distortion (OpenCV's k1 k2 p1 p2 k3 order
/// is used when handing them to OpenCV).
struct Intrinsics {
    int width = 640, height = 480;  ///< sensor size in pixels
    double fx = 1800, fy = 1800, cx = 320, cy = 240;
    double k1 = 0, k2 = 0, k3 = 0, p1 = 0, p2 = 0;
};

/// Normalised image coordinates (x/z, y/z) to distorted ones (Brown-Conrady).
std::array<double, 2> distort(const Intrinsics& k, double x, double y);

/// How the sensor turns irradiance into stored values.
enum class PixelEncoding { Linear, Srgb8 };

struct SensorOptics {
    double full_well_electrons = 20000;
    double read_noise_electrons = 4;
    /// Dark offset added to every pixel, as a fraction of full scale (removed by a dark frame).
    double black_level = 0.01;
    int bits = 12;  ///< ADC bits of a linear raw frame (0: unquantised float)
    PixelEncoding encoding = PixelEncoding::Linear;
    /// Radial vignetting V(r) = 1 + v1 r^2 + v2 r^4, r from the principal point in units of
    /// the sensor's half diagonal.
    double vignetting_v1 = -0.3, vignetting_v2 = 0.05;
};

/// Vignetting factor at pixel (u, v) (pixel centres at integers, as in OpenCV).
double vignetting(const Intrinsics& k, const SensorOptics& s, double u, double v);

/// Where the rig puts the camera and lamp, and how far it misses: the commanded pose plus
/// these errors is the true one.
struct RigGeometry {
    double camera_distance_mm = 600;
    double lamp_distance_mm = 1500;
    /// Radiance scale: irradiance at the plate centre from a lamp facing it, before drift.
    double lamp_irradiance = 1.0;
    /// Systematic mounting errors (degrees): arm and turntable encoder offsets, and the
    /// camera's rotation on its mount (pan, tilt, roll about its optical centre).
    double tilt_offset_deg = 0.3, turntable_offset_deg = -0.4;
    double camera_pan_deg = 0.2, camera_tilt_deg = -0.15, camera_roll_deg = 0.5;
    /// Per-capture repeatability of the axes (degrees, standard deviation).
    double axis_jitter_deg = 0.05;
};

struct CameraModel {
    std::string name = "default";
    Intrinsics intrinsics;
    SensorOptics sensor;
    RigGeometry rig;
    /// Filled by calibration: RMS reprojection error (px) and the number of views used.
    std::optional<double> calibration_rms_px;
    int calibration_views = 0;
    /// For sRGB cameras: the recovered inverse response (256 linear values per channel,
    /// 3 channels), when calibrated.
    std::vector<std::array<float, 3>> response;
};

/// The built-in camera models by name ("default": 640 x 480, 12-bit linear raw;
/// "default-srgb": the same with 8-bit sRGB output).
std::vector<std::string> camera_model_names();

/// A built-in name or a camera.yaml path. Throws InputError naming the file:line and key
/// (or the unknown name).
CameraModel load_camera_model(const std::string& name_or_path);

/// Writes camera.yaml atomically (every field, so it round-trips).
void save_camera_model(const std::filesystem::path& path, const CameraModel& model);

/// Throws InputError naming the field for non-physical values.
void validate(const CameraModel& model, const std::string& source);

}  // namespace btf
