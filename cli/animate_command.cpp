// btf animate: a TensorTexture on a plane, cylinder or box under an orbiting camera and/or
// light, ray traced frame by frame (cli/animate.h).
#include <fmt/format.h>

#include <memory>
#include <tuple>

#include "cli/commands.h"
#include "cli/option_values.h"
#include "pipeline/animate.h"

namespace btf::cli {

void setup_animate(CLI::App& app, const GlobalOptions& g) {
    auto o = std::make_shared<AnimateOptions>();
    auto exposure = std::make_shared<double>(0);
    auto size = std::make_shared<std::string>(fmt::format("{}x{}", o->width, o->height));
    CLI::App* cmd = app.add_subcommand(
        "animate",
        "Render a TensorTexture mapped on a plane, cylinder or box (Embree), "
        "with per-pixel view and light directions, as frames and an animated GIF");
    cmd->add_option("--model", o->model, "Model file (.ttex)")->required();
    cmd->add_option("-o,--out,--output", o->out, "Folder for frame_####.png and animation.gif")
        ->required();
    cmd->add_option("--shape", o->shape, "plane, cylinder or box")->capture_default_str();
    cmd->add_option("--frames", o->frames, "Frames over one full orbit (360 degrees)")
        ->capture_default_str();
    cmd->add_option("--orbit", o->orbit, "What orbits the shape's axis: camera, light or both")
        ->capture_default_str();
    cmd->add_option("--size", *size, "Image size WIDTHxHEIGHT in pixels")->capture_default_str();
    cmd->add_option("--fov", o->fov_deg, "Vertical field of view in degrees")
        ->capture_default_str();
    cmd->add_option("--camera-theta", o->camera_theta_deg,
                    "Camera angle from the shape's axis in degrees")
        ->capture_default_str();
    cmd->add_option("--light-theta", o->light_theta_deg, "Light angle from the axis in degrees")
        ->capture_default_str();
    cmd->add_option("--tiles", o->tiles_per_unit, "Texture tiles per unit length")
        ->capture_default_str();
    cmd->add_flag("--open", o->open, "Cylinder without caps (its inside shows, with shadows)");
    cmd->add_flag("--point-light", o->point_light,
                  "A point light at three bounding radii instead of a directional light");
    cmd->add_flag("--exr", o->exr, "Also write linear half-float EXR frames");
    cmd->add_option(
           "--exposure", *exposure,
           "Linear scale before sRGB (default: 0.9 over the 99th percentile of the brightest of "
           "four previews spread over the orbit)")
        ->default_str("auto");
    cmd->add_option("--fps", o->fps, "GIF frame rate")->capture_default_str();
    cmd->callback([o, exposure, size, cmd, &g] {
        if (cmd->count("--exposure")) o->exposure = *exposure;
        std::tie(o->width, o->height) = parse_image_size("--size", *size);
        o->quiet = g.quiet;
        const AnimateResult r = run_animate(*o);
        fmt::print("wrote {} frames ({} ... {}) and {} in {:.1f} s (exposure {:.3g})\n",
                   r.frames.size(), r.frames.front().filename().string(),
                   r.frames.back().filename().string(), r.gif.string(), r.seconds, r.exposure);
    });
}

}  // namespace btf::cli
