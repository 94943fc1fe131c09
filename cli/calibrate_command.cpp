// btf calibrate camera | render-board | response | render-series: camera intrinsics and
// distortion from ChArUco board images into camera.yaml, an 8-bit camera's response from an
// exposure series, and simulated images to try both on.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>

#include "acquisition/calibration.h"
#include "acquisition/camera_response.h"
#include "acquisition/perspective_capture.h"
#include "cli/commands.h"
#include "core/error.h"

namespace btf::cli {

namespace {

struct BoardOptions {
    int squares_x = kCalibrationBoard.squares_x, squares_y = kCalibrationBoard.squares_y;
    double square_mm = kCalibrationBoard.square_mm, marker_mm = kCalibrationBoard.marker_mm;
    CharucoSpec spec() const {
        if (squares_x < 3 || squares_y < 3)
            throw InputError("--squares",
                             fmt::format("{} x {} needs at least 3 x 3", squares_x, squares_y));
        if (!(marker_mm > 0 && marker_mm < square_mm))
            throw InputError("--marker-mm", fmt::format("{} must lie in (0, --square-mm = {})",
                                                        marker_mm, square_mm));
        return {squares_x, squares_y, square_mm, marker_mm};
    }
};

struct CalibrateOptions {
    std::vector<std::string> images;
    std::string output, base = "default";
    int min_views = 5;
    BoardOptions board;
};

struct RenderBoardOptions {
    std::string out_dir, camera = "default";
    int views = 10;
    uint64_t seed = 1;
    BoardOptions board;
};

struct ResponseOptions {
    std::vector<std::string> images;
    std::vector<double> exposures;
    std::string output, base = "default-srgb";
};

struct RenderSeriesOptions {
    std::string out_dir, camera = "default-srgb";
    std::vector<double> exposures = {1.0 / 16, 1.0 / 8, 1.0 / 4, 1.0 / 2, 1, 2, 4, 8};
    uint64_t seed = 1;
};

void add_board_options(CLI::App* cmd, BoardOptions& b) {
    cmd->add_option("--squares-x", b.squares_x, "ChArUco board squares across");
    cmd->add_option("--squares-y", b.squares_y, "ChArUco board squares down");
    cmd->add_option("--square-mm", b.square_mm, "Chessboard square size (mm)");
    cmd->add_option("--marker-mm", b.marker_mm, "ArUco marker size (mm, DICT_4X4_50)");
}

void run_calibrate(const CalibrateOptions& o, const GlobalOptions& g) {
    CharucoSpec board = o.board.spec();
    std::vector<std::filesystem::path> files(o.images.begin(), o.images.end());
    CalibrationResult r = calibrate_charuco_files(files, board, o.min_views);
    CameraModel model = with_calibration(load_camera_model(o.base), r);
    model.name = std::filesystem::path(o.output).stem().string();
    validate(model, o.output);
    save_camera_model(o.output, model);
    const Intrinsics& k = r.intrinsics;
    fmt::print("calibrated from {} of {} images: RMS reprojection error {:.3f} px\n", r.used.size(),
               o.images.size(), r.rms_px);
    fmt::print("fx {:.2f} fy {:.2f} cx {:.2f} cy {:.2f}  k1 {:.5f} k2 {:.5f} p1 {:.6f} p2 {:.6f}\n",
               k.fx, k.fy, k.cx, k.cy, k.k1, k.k2, k.p1, k.p2);
    for (const std::string& s : r.skipped) fmt::print("skipped {}\n", s);
    if (!g.quiet) fmt::print(stderr, "wrote {}\n", o.output);
}

void run_render_board(const RenderBoardOptions& o, const GlobalOptions& g) {
    CharucoSpec board = o.board.spec();
    CameraModel camera = load_camera_model(o.camera);
    if (o.views < 1 || o.views > 200)
        throw InputError("--views", fmt::format("{} must lie in [1, 200]", o.views));
    std::filesystem::create_directories(o.out_dir);
    std::vector<Image> views = calibration_views(camera, board, o.views, o.seed);
    for (size_t i = 0; i < views.size(); ++i) {
        auto path = std::filesystem::path(o.out_dir) / fmt::format("board_{:03d}.exr", i);
        write_image(path, views[i], {}, {PixelFormat::Float, "zip"});
    }
    if (!g.quiet) fmt::print(stderr, "wrote {} board images to {}\n", views.size(), o.out_dir);
}

void run_response(const ResponseOptions& o, const GlobalOptions& g) {
    CameraModel model = load_camera_model(o.base);
    if (o.exposures.size() != o.images.size())
        throw InputError("--exposures", fmt::format("{} values for {} images (one each)",
                                                    o.exposures.size(), o.images.size()));
    std::vector<Image> frames;
    for (const std::string& f : o.images) {
        frames.push_back(read_image(f));
        if (frames.back().channels() != 3)
            throw InputError(f, fmt::format("has {} channels; the response needs RGB",
                                            frames.back().channels()));
    }
    model.response = recover_camera_response(frames, o.exposures);
    model.name = std::filesystem::path(o.output).stem().string();
    validate(model, o.output);
    save_camera_model(o.output, model);
    const auto& r = model.response;
    fmt::print(
        "camera response from {} exposures: code 64 -> {:.4f}, 128 -> {:.4f}, 192 -> {:.4f} "
        "(green; sRGB: {:.4f}, {:.4f}, {:.4f})\n",
        frames.size(), r[64][1], r[128][1], r[192][1], srgb_response()[64][1],
        srgb_response()[128][1], srgb_response()[192][1]);
    if (!g.quiet) fmt::print(stderr, "wrote {}\n", o.output);
}

void run_render_series(const RenderSeriesOptions& o, const GlobalOptions& g) {
    CameraModel camera = load_camera_model(o.camera);
    if (camera.sensor.encoding != PixelEncoding::Srgb8)
        throw InputError(
            "--camera-model",
            fmt::format("{} stores linear values: its response needs no calibration", o.camera));
    for (double t : o.exposures)
        if (!(t > 0 && t <= 1e4))
            throw InputError("--exposures", fmt::format("{} must lie in (0, 10000]", t));
    std::filesystem::create_directories(o.out_dir);
    std::vector<Image> frames = response_series(camera, o.exposures, o.seed);
    for (size_t i = 0; i < frames.size(); ++i) {
        const Image& f = frames[i];
        std::vector<uint8_t> codes(f.size());
        for (size_t k = 0; k < codes.size(); ++k)
            codes[k] = uint8_t(std::lround(std::clamp(f.values()[k], 0.0f, 1.0f) * 255.0f));
        write_png8(std::filesystem::path(o.out_dir) / fmt::format("series_{:03d}.png", i),
                   f.width(), f.height(), f.channels(), codes);
    }
    if (!g.quiet)
        fmt::print(stderr, "wrote {} frames to {} (exposures in order: --exposures {})\n",
                   frames.size(), o.out_dir, fmt::join(o.exposures, ","));
}

}  // namespace

void setup_calibrate(CLI::App& app, const GlobalOptions& g) {
    CLI::App* cmd =
        app.add_subcommand("calibrate", "Calibrate the rig's camera from ChArUco board images");
    cmd->require_subcommand(1);

    auto c = std::make_shared<CalibrateOptions>();
    CLI::App* cam = cmd->add_subcommand(
        "camera",
        "Fit intrinsics and Brown-Conrady distortion to ChArUco board images (OpenCV) and write "
        "camera.yaml with the RMS reprojection error");
    cam->add_option("IMAGES", c->images, "Board images (any format btf reads; linear or sRGB)")
        ->required();
    cam->add_option("-o,--output", c->output, "camera.yaml to write")->required();
    cam->add_option(
        "--base", c->base,
        "Camera model (built-in name or camera.yaml) whose sensor and rig fields are kept");
    cam->add_option("--min-views", c->min_views, "Fewest usable board images to accept")
        ->check(CLI::Range(3, 1000));
    add_board_options(cam, c->board);
    cam->callback([c, &g] { run_calibrate(*c, g); });

    auto r = std::make_shared<RenderBoardOptions>();
    CLI::App* rb = cmd->add_subcommand(
        "render-board",
        "Render simulated ChArUco board images with a camera model (linear float EXR)");
    rb->add_option("-o,--out-dir", r->out_dir, "Folder for board_NNN.exr")->required();
    rb->add_option("--camera-model", r->camera, "Camera model: built-in name or camera.yaml");
    rb->add_option("--views", r->views, "Number of board images");
    rb->add_option("--seed", r->seed, "Seed of the board poses and sensor noise");
    add_board_options(rb, r->board);
    rb->callback([r, &g] { run_render_board(*r, g); });

    auto resp = std::make_shared<ResponseOptions>();
    CLI::App* rs = cmd->add_subcommand(
        "response",
        "Recover an 8-bit (sRGB/JPEG) camera's response from an exposure series of one static "
        "scene (Debevec-Malik, OpenCV) into camera.yaml; the HDR merge then linearises with it");
    rs->add_option("IMAGES", resp->images, "The series' 8-bit images (PNG/JPEG), any order")
        ->required();
    rs->add_option("--exposures", resp->exposures,
                   "Relative exposure of each image, in the same order (comma-separated)")
        ->required()
        ->delimiter(',');
    rs->add_option("-o,--output", resp->output, "camera.yaml to write")->required();
    rs->add_option("--base", resp->base,
                   "Camera model (built-in name or camera.yaml) whose other fields are kept");
    rs->callback([resp, &g] { run_response(*resp, g); });

    auto ser = std::make_shared<RenderSeriesOptions>();
    CLI::App* se = cmd->add_subcommand(
        "render-series",
        "Render a simulated exposure series of the sample plate with an 8-bit camera model "
        "(series_NNN.png), for `btf calibrate response`");
    se->add_option("-o,--out-dir", ser->out_dir, "Folder for series_NNN.png")->required();
    se->add_option("--camera-model", ser->camera, "Camera model: built-in name or camera.yaml");
    se->add_option("--exposures", ser->exposures, "Relative exposures (comma-separated)")
        ->delimiter(',');
    se->add_option("--seed", ser->seed, "Seed of the pose and sensor noise");
    se->callback([ser, &g] { run_render_series(*ser, g); });
}

}  // namespace btf::cli
