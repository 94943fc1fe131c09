#include "acquisition/capture_session.h"

#include <fmt/format.h>

#include <memory>

#include "acquisition/command_camera.h"
#include "acquisition/simulated_camera.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "rig/sampling.h"

namespace btf {

namespace fs = std::filesystem;

namespace {

std::unique_ptr<Camera> make_camera(const CameraSpec& spec, const fs::path& dir) {
    if (spec.kind == "simulated") {
        RenderOptions ro;
        ro.size = spec.size;
        ro.spp = spec.spp;
        ro.shadows = spec.shadows;
        return std::make_unique<SimulatedCamera>(spec.surface, ro);
    }
    CommandCameraOptions co;
    co.command_template = spec.command;
    co.scratch_dir = dir / "images";
    co.extension = spec.extension;
    co.timeout_s = spec.timeout_s;
    co.srgb = spec.srgb;
    return std::make_unique<CommandCamera>(co);
}

bool is_sampling_preset(const std::string& name) {
    for (const std::string& preset : sampling_preset_names())
        if (preset == name) return true;
    return false;
}

CaptureReport run_job(const fs::path& dir, bool resume, const SessionOptions& so) {
    CaptureJob job = read_capture_job(dir);
    Sampling sampling = load_sampling(
        job.sampling_is_file ? (dir / "inputs" / job.sampling).string() : job.sampling);
    std::unique_ptr<Camera> camera = make_camera(job.camera, dir);
    int w = 0, h = 0, c = 0;
    if (auto* sim = dynamic_cast<SimulatedCamera*>(camera.get())) {
        w = sim->width();
        h = sim->height();
        c = 3;
    } else if (resume) {
        // A command camera's image size is learnt from its first picture, kept in the manifest.
        Dataset old = read_dataset(dir);
        w = old.width;
        h = old.height;
        c = old.channels;
    }
    Dataset base =
        make_dataset(dir, sampling, "none (render-only)", camera->description(), job.seed, w, h, c);
    Dataset d = open_capture_dataset(std::move(base), resume, so.log);

    CaptureOptions o;
    o.camera_attempts = job.camera_attempts;
    o.stop_on_camera_failure = job.stop_on_camera_failure;
    o.pixel_format = job.pixel_format;
    o.quiet = so.quiet;
    o.log = so.log;
    o.control = so.control;
    return run_capture(d, {}, *camera, nullptr, o);
}

}  // namespace

CaptureReport start_capture(CaptureJob job, const std::string& sampling_source, const fs::path& dir,
                            const SessionOptions& options) {
    std::error_code ec;
    for (const char* f : {"capture.yaml", "dataset.yaml", "journal.log"})
        if (fs::exists(dir / f, ec))
            throw InputError(dir.string(),
                             "already holds a capture; use --resume to continue it "
                             "or choose a new folder");
    // Check the inputs before anything is written.
    load_sampling(sampling_source);
    make_camera(job.camera, dir);
    fs::create_directories(dir / "inputs", ec);
    if (ec) throw InputError(dir.string(), "cannot create the dataset folder: " + ec.message());
    job.sampling = sampling_source;
    job.sampling_is_file = !is_sampling_preset(sampling_source);
    if (job.sampling_is_file) {
        fs::path src(sampling_source);
        fs::copy_file(src, dir / "inputs" / src.filename(), fs::copy_options::overwrite_existing,
                      ec);
        if (ec)
            throw InputError(sampling_source,
                             "cannot copy into the dataset folder: " + ec.message());
        job.sampling = src.filename().string();
    }
    write_file_atomically(dir / "capture.yaml", format_capture_job(job));
    return run_job(dir, false, options);
}

CaptureReport resume_capture(const fs::path& dir, const SessionOptions& options) {
    return run_job(dir, true, options);
}

}  // namespace btf
