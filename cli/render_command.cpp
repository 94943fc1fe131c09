// `btf render`: simulated captures of a heightfield surface, one view/light pair to a file
// or every pair of a sampling (or schedule) into a folder.
#include <fmt/format.h>

#include <optional>

#include "acquisition/capture_job.h"
#include "cli/commands.h"
#include "cli/option_values.h"
#include "core/error.h"
#include "core/sampling.h"
#include "rig/schedule.h"
#include "simulator/capture_set.h"
#include "simulator/renderer.h"
#include "simulator/surface.h"

namespace btf::cli {

namespace {

struct RenderCommand {
    std::string surface, view, light, output, preview, sampling, schedule;
    std::string pixel_format = "half";
    int size = 256, spp = 4;
    uint64_t seed = kDefaultSeed;
    bool no_shadows = false, interreflection = false, half = false, sensor = false;
    double light_radius_deg = 0, irradiance = 1;
    SensorModel sensor_model;
};

RenderOptions render_options(const RenderCommand& c) {
    RenderOptions o;
    o.size = c.size;
    o.spp = c.spp;
    o.shadows = !c.no_shadows;
    o.interreflection = c.interreflection;
    o.light_radius_deg = c.light_radius_deg;
    o.irradiance = c.irradiance;
    if (c.sensor) o.sensor = c.sensor_model;
    validate(o);
    return o;
}

/// --pixel-format, or half when the old --half flag is given.
PixelFormat pixel_format(const RenderCommand& c) {
    return c.half ? PixelFormat::Half : parse_pixel_format(c.pixel_format, "--pixel-format");
}

/// Every (view, light) pair of a sampling, view-major, as capture jobs.
std::vector<CapturePair> sampling_pairs(const Sampling& sampling) {
    std::vector<CapturePair> jobs;
    for (const SampleDirection& v : sampling.views)
        for (const SampleDirection& l : sampling.lights)
            jobs.push_back({v.id, l.id, v.direction, l.direction});
    return jobs;
}

/// The schedule's steps in execution order (excluded pairs are not captured), at the
/// sampling's nominal directions.
std::vector<CapturePair> schedule_pairs(const Schedule& schedule) {
    std::vector<CapturePair> jobs;
    for (const ScheduleStep& step : schedule.steps)
        jobs.push_back({step.view, step.light, schedule.sampling.views[size_t(step.view)].direction,
                        schedule.sampling.lights[size_t(step.light)].direction});
    return jobs;
}

void run_render_set(const RenderCommand& c, const GlobalOptions& g) {
    const char* option = c.schedule.empty() ? "--sampling" : "--schedule";
    if (!c.sampling.empty() && !c.schedule.empty())
        throw InputError("--schedule", "give either --sampling or --schedule, not both");
    if (!c.view.empty() || !c.light.empty())
        throw InputError(option, "renders a whole set; --view/--light are for a single capture");
    if (!c.preview.empty()) throw InputError("--preview", "is for a single capture");
    Sampling sampling;
    std::vector<CapturePair> jobs;
    if (c.schedule.empty()) {
        sampling = load_sampling(c.sampling);
        jobs = sampling_pairs(sampling);
    } else {
        Schedule schedule = read_schedule(c.schedule);
        sampling = schedule.sampling;
        jobs = schedule_pairs(schedule);
    }
    int light_count = int(sampling.lights.size());
    RenderOptions options = render_options(c);
    Renderer renderer(make_surface(c.surface), options);
    CaptureFileOptions file;
    file.format = pixel_format(c);
    CaptureSetResult r =
        write_capture_set(renderer, jobs, light_count, c.seed, c.output, file, g.quiet);
    if (!g.quiet)
        fmt::print(stderr, "render: {} captures of {} ({}) in {:.1f} s, {:.1f} Mrays/s -> {}\n",
                   r.images, renderer.surface().spec, sampling.name, r.seconds,
                   double(r.stats.rays()) / r.seconds / 1e6, c.output);
}

void run_render(const RenderCommand& c, const GlobalOptions& g) {
    if (!c.sampling.empty() || !c.schedule.empty()) return run_render_set(c, g);
    if (c.view.empty() || c.light.empty())
        throw InputError(
            "btf render",
            "give --view and --light (THETA,PHI in degrees), or --sampling, or --schedule");
    // Check everything before the (slow) surface build and render.
    Direction view = parse_direction("--view", c.view);
    Direction light = parse_direction("--light", c.light);
    RenderOptions options = render_options(c);
    Renderer renderer(make_surface(c.surface), options);
    CaptureFileOptions file;
    file.format = pixel_format(c);
    write_capture(renderer, view, light, c.seed, c.output, c.preview, file);
    if (!g.quiet)
        fmt::print(stderr, "render: {} ({} x {}, {} spp) -> {}\n", renderer.surface().spec,
                   renderer.image_width(), renderer.image_height(), options.spp, c.output);
}

}  // namespace

void setup_render(CLI::App& app, const GlobalOptions& g) {
    auto c = std::make_shared<RenderCommand>();
    CLI::App* sub =
        app.add_subcommand("render", "Render simulated captures of a heightfield surface");
    sub->add_option("--surface", c->surface,
                    "Surface spec (coins:seed=7, vgroove:slope_deg=45,period=16, corn, flat, "
                    "sinusoid, block, heightmap:file=h.png,...) or a surface YAML file")
        ->required();
    sub->add_option("--view", c->view, "View direction THETA,PHI in degrees");
    sub->add_option("--light", c->light, "Light direction THETA,PHI in degrees");
    sub->add_option("--sampling", c->sampling,
                    "Render every view/light pair of a sampling (preset name or YAML file) into "
                    "the folder given by -o");
    sub->add_option("--schedule", c->schedule,
                    "Render the pairs of a schedule.yaml (btf plan) in its order into the folder "
                    "given by -o; excluded pairs are skipped");
    sub->add_option("-o,--out,--output", c->output,
                    "Output OpenEXR file (a folder with --sampling or --schedule)")
        ->required();
    sub->add_option("--preview", c->preview, "Also write an sRGB PNG preview");
    sub->add_option("--size", c->size, "Image width in texels")->capture_default_str();
    sub->add_option("--spp", c->spp, "Stratified samples per texel")->capture_default_str();
    sub->add_option("--seed", c->seed, "Random seed (sampling, sensor noise)")
        ->capture_default_str();
    sub->add_flag("--no-shadows", c->no_shadows, "No shadow rays");
    sub->add_flag("--interreflection", c->interreflection, "Add one bounce of interreflection");
    sub->add_option("--light-radius", c->light_radius_deg,
                    "Angular radius of the lamp in degrees (soft shadows); 0: directional")
        ->capture_default_str();
    sub->add_option("--irradiance", c->irradiance, "Irradiance on a surface facing the light")
        ->capture_default_str();
    sub->add_option("--pixel-format", c->pixel_format, "half | float EXR")
        ->check(CLI::IsMember({"half", "float"}));
    sub->add_flag("--half", c->half, "Same as --pixel-format half");
    sub->add_flag(
        "--sensor", c->sensor,
        "Apply the sensor model (noise, clipping, quantisation); implied by its settings");
    // Any sensor setting turns the sensor model on.
    std::vector<CLI::Option*> sensor_options = {
        sub->add_option("--exposure", c->sensor_model.exposure,
                        "Sensor: radiance x exposure = full well")
            ->capture_default_str(),
        sub->add_option("--full-well", c->sensor_model.full_well_electrons,
                        "Sensor: full well in electrons")
            ->capture_default_str(),
        sub->add_option("--read-noise", c->sensor_model.read_noise_electrons,
                        "Sensor: read noise in electrons (std. dev.)")
            ->capture_default_str(),
        sub->add_option("--bits", c->sensor_model.bits, "Sensor: ADC bits (0: unquantised)")
            ->capture_default_str()};
    sub->callback([c, &g, sensor_options] {
        for (const CLI::Option* o : sensor_options) c->sensor = c->sensor || o->count() > 0;
        run_render(*c, g);
    });
}

}  // namespace btf::cli
