#include "acquisition/capture_session.h"

#include <fmt/format.h>

#include <unistd.h>

#include <algorithm>
#include <memory>
#include <optional>

#include "acquisition/command_camera.h"
#include "acquisition/grbl_capture_rig.h"
#include "acquisition/perspective_camera.h"
#include "acquisition/sample_writer.h"
#include "acquisition/simulated_camera.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/sampling.h"
#include "dataset/journal.h"
#include "rig/grbl_simulator.h"
#include "rig/schedule.h"
#include "rig/schedule_check.h"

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
    if (spec.kind == "simulated-perspective") {
        PerspectiveSimOptions po;
        po.surface = spec.surface;
        po.camera_model = spec.camera_model;
        po.size = spec.size;
        po.spp = spec.spp;
        po.shadows = spec.shadows;
        return std::make_unique<PerspectiveSimCamera>(po, load_rig("arm4"));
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

/// The simulated boards of a --simulate-rig run, served on ptys for the run's lifetime.
struct SimulatedBoards {
    std::vector<std::unique_ptr<GrblSimulator>> boards;
};

/// The rig side of a rig-mode job: simulated boards if asked for, and the GRBL driver.
std::unique_ptr<GrblCaptureRig> connect_rig(const RigModel& rig, const RigConnectionSpec& spec,
                                            SimulatedBoards& sims) {
    RigDriverOptions ro = spec.link;
    ro.addresses = spec.addresses;
    if (spec.simulate) {
        std::vector<GrblFault> faults = parse_fault_spec(spec.faults);
        for (const ControllerSpec& c : rig.controllers) {
            bool used = false;
            for (Axis a : kAllAxes) used |= rig.axis(a).controller == c.name;
            if (!used) continue;
            GrblSimulatorOptions so = simulator_for_rig(rig, c.name);
            so.time_scale = spec.time_scale;
            // Faults go to the first board; the pty link keeps its address across drops.
            if (sims.boards.empty()) so.faults = faults;
            so.pty_link =
                (fs::temp_directory_path() / fmt::format("btf-capture-{}-{}", ::getpid(), c.name))
                    .string();
            sims.boards.push_back(std::make_unique<GrblSimulator>(so));
            ro.addresses[c.name] = sims.boards.back()->address();
        }
        ro.timing.banner_wait = std::chrono::milliseconds(300);
        ro.timing.poll = std::chrono::milliseconds(20);
        // The boards home time_scale times faster: a homing cycle that stalls (GRBL answers
        // nothing while homing) is found as much sooner.
        ro.timing.homing_timeout_s =
            std::max(10.0, ro.timing.homing_timeout_s / std::max(spec.time_scale, 1.0));
    } else if (!spec.faults.empty()) {
        throw InputError("rig faults", "can only be injected into a simulated rig");
    }
    return std::make_unique<GrblCaptureRig>(rig, ro);
}

/// The dataset a job starts from, before the journal: every pair missing, the schedule's
/// excluded pairs excluded, and the image size known so far (the simulated camera's, or on
/// resume what a command camera reported with its first picture, kept in the manifest).
Dataset base_dataset(const CaptureJob& job, const fs::path& dir, bool resume, const Camera& camera,
                     const Sampling& sampling, const Schedule* schedule) {
    int w = 0, h = 0, c = 0;
    if (auto* sim = dynamic_cast<const SimulatedCamera*>(&camera)) {
        w = sim->width();
        h = sim->height();
        c = 3;
    } else if (auto* persp = dynamic_cast<const PerspectiveSimCamera*>(&camera)) {
        w = persp->width();
        h = persp->height();
        c = 3;
    } else if (resume && fs::exists(dir / "dataset.yaml")) {
        Dataset old = read_dataset(dir);
        w = old.width;
        h = old.height;
        c = old.channels;
    }
    std::string rig_name = schedule ? schedule->rig.name : "none (render-only)";
    Dataset base = make_dataset(dir, sampling, rig_name, camera.description(), job.seed, w, h, c);
    if (!schedule) return base;
    for (const ExcludedPair& x : schedule->excluded) {
        DatasetEntry* e = base.find(x.view, x.light);
        if (!e)
            throw InputError(job.schedule, fmt::format("excluded pair view {} light {} is not "
                                                       "in the sampling",
                                                       x.view, x.light));
        e->status = SampleStatus::Excluded;
        e->reason = x.reason;
    }
    return base;
}

/// The schedule's steps as the runner takes them.
std::vector<CaptureStep> runner_steps(const Schedule& schedule) {
    std::vector<CaptureStep> steps;
    for (const ScheduleStep& st : schedule.steps) {
        CaptureStep cs;
        cs.view = st.view;
        cs.light = st.light;
        cs.axes = st.axes;
        cs.move_s = st.move_s;
        steps.push_back(cs);
    }
    return steps;
}

/// A folder that holds no capture, or one that never journaled a sample (stopped or failed
/// before its first one): a new run may start there.
bool never_started(const fs::path& dir) {
    std::error_code ec;
    if (!fs::exists(dir / "journal.log", ec))
        return !fs::exists(dir / "dataset.yaml", ec) || !fs::exists(dir / "images", ec) ||
               fs::is_empty(dir / "images", ec);
    try {
        return read_journal(dir).empty();
    } catch (const Error&) {
        return false;  // a damaged journal is for --resume to explain
    }
}

/// Removes what a capture that never started wrote: the whole folder if this run made it.
void remove_unstarted(const fs::path& dir, bool created) {
    std::error_code ec;
    if (created) {
        fs::remove_all(dir, ec);
        return;
    }
    for (const char* f : {"capture.yaml", "dataset.yaml", "journal.log", "inputs", "images"})
        fs::remove_all(dir / f, ec);
}

/// A resumed job with its changes applied: new addresses are checked against the schedule's
/// rig and recorded in capture.yaml, so that later resumes use them too.
CaptureJob resumed_job(const fs::path& dir, const ResumeChanges& changes,
                       const SessionOptions& so) {
    CaptureJob job = read_capture_job(dir);
    job.rig.link = changes.link;
    if (changes.addresses.empty()) return job;
    if (job.render_only)
        throw InputError("--controller", "a render-only capture has no controllers");
    RigDriverOptions ro;
    ro.addresses = changes.addresses;
    controller_configs(read_schedule(dir / "inputs" / job.schedule).rig, ro);  // names them
    const CaptureLog log = capture_log_or_stderr(so.log);
    bool changed = false;
    for (const auto& [name, address] : changes.addresses) {
        auto it = job.rig.addresses.find(name);
        if (it != job.rig.addresses.end() && it->second == address) continue;
        log(fmt::format("controller '{}': now at {} (was {}; recorded in capture.yaml)", name,
                        address, it == job.rig.addresses.end() ? "the rig file's" : it->second));
        job.rig.addresses[name] = address;
        changed = true;
    }
    if (changed) write_file_atomically(dir / "capture.yaml", format_capture_job(job));
    return job;
}

CaptureReport run_job(const fs::path& dir, bool resume, const SessionOptions& so, CaptureJob job) {
    std::optional<Schedule> schedule;
    Sampling sampling;
    if (job.render_only) {
        sampling = load_sampling(job.sampling_is_file ? (dir / "inputs" / job.sampling).string()
                                                      : job.sampling);
    } else {
        schedule = read_schedule(dir / "inputs" / job.schedule);
        check_schedule(*schedule, (dir / "inputs" / job.schedule).string());  // before motion
        sampling = schedule->sampling;
    }
    std::unique_ptr<Camera> camera = make_camera(job.camera, dir);
    Dataset base =
        base_dataset(job, dir, resume, *camera, sampling, schedule ? &*schedule : nullptr);
    std::vector<CaptureStep> steps;
    if (schedule) steps = runner_steps(*schedule);
    Dataset d = open_capture_dataset(std::move(base), resume, so.log);

    CaptureOptions o;
    o.camera_attempts = job.camera_attempts;
    o.stop_on_camera_failure = job.stop_on_camera_failure;
    o.pixel_format = job.pixel_format;
    o.quiet = so.quiet;
    o.log = so.log;
    o.control = so.control;
    o.share = so.share;
    if (!schedule) return run_capture(d, {}, *camera, nullptr, o);
    if (so.share) throw InputError("capture", "only a render-only capture can be shared");

    const RigModel& rig = schedule->rig;
    double scale = job.rig.simulate ? job.rig.time_scale : 1.0;
    o.settle_wait_s = rig.settle_s / scale;
    // A real camera exposes while its command runs; the simulated one takes no time.
    o.exposure_wait_s = job.camera.kind != "command" ? rig.exposure_s / scale : 0.0;
    o.capture_estimate_s = rig.settle_s + rig.exposure_s;
    o.rig_backoff_s /= scale;  // a simulated board is back at once
    SimulatedBoards sims;
    std::unique_ptr<GrblCaptureRig> grbl = connect_rig(rig, job.rig, sims);
    RigConnection conn{grbl.get(),
                       [&rig](const AxisPositions& p) { return forward_kinematics(rig, p); }};
    return run_capture(d, steps, *camera, &conn, o);
}

}  // namespace

CaptureCamera camera_of_capture(const fs::path& dir) {
    const CaptureJob job = read_capture_job(dir);
    return {make_camera(job.camera, dir), job.camera_attempts};
}

CaptureReport start_capture(CaptureJob job, const std::string& source, const fs::path& dir,
                            const SessionOptions& options) {
    std::error_code ec;
    bool unstarted = never_started(dir);
    for (const char* f : {"capture.yaml", "dataset.yaml", "journal.log"})
        if (fs::exists(dir / f, ec) && !unstarted)
            throw InputError(dir.string(),
                             "already holds a capture; use --resume to continue it "
                             "or choose a new folder");
    bool created = !fs::exists(dir, ec);
    // Check every input before anything is written.
    bool copy = true;
    if (job.render_only) {
        load_sampling(source);
        copy = !is_sampling_preset(source);
    } else {
        Schedule schedule = read_schedule(source);
        check_schedule(schedule, source);
        RigDriverOptions ro;
        ro.addresses = job.rig.addresses;
        controller_configs(schedule.rig, ro);  // names every override's controller
        parse_fault_spec(job.rig.faults);
        if (!job.rig.simulate && !job.rig.faults.empty())
            throw InputError("rig faults", "can only be injected into a simulated rig");
    }
    make_camera(job.camera, dir);
    fs::create_directories(dir / "inputs", ec);
    if (ec) throw InputError(dir.string(), "cannot create the dataset folder: " + ec.message());
    std::string stored = source;
    if (copy) {
        fs::path src(source);
        fs::copy_file(src, dir / "inputs" / src.filename(), fs::copy_options::overwrite_existing,
                      ec);
        if (ec) throw InputError(source, "cannot copy into the dataset folder: " + ec.message());
        stored = src.filename().string();
    }
    if (job.render_only) {
        job.sampling = stored;
        job.sampling_is_file = copy;
    } else {
        job.schedule = stored;
    }
    if (unstarted && fs::exists(dir / "capture.yaml", ec)) {
        capture_log_or_stderr(options.log)(
            fmt::format("{}: replacing a capture that never took a sample", dir.string()));
        remove_unstarted(dir, false);
        fs::create_directories(dir / "inputs", ec);
    }
    write_file_atomically(dir / "capture.yaml", format_capture_job(job));
    try {
        CaptureJob recorded = read_capture_job(dir);  // a start runs exactly what a resume would
        recorded.rig.link = job.rig.link;
        return run_job(dir, false, options, recorded);
    } catch (const Error& e) {
        // A run that failed before its first sample (a missing port, a controller that
        // refuses) leaves nothing behind that would block the retry.
        if (!never_started(dir)) throw;
        remove_unstarted(dir, created);
        std::string message = e.what(), hint = resume_hint(dir);
        auto at = message.find(hint);
        if (at != std::string::npos)
            message.replace(at, hint.size(),
                            "run the same command again (nothing was captured, so the folder "
                            "was removed)");
        else
            message +=
                "; nothing was captured, so the folder was removed: fix that and run the "
                "same command again";
        throw Error(message, e.kind());
    }
}

std::vector<std::string> capture_input_problems(const fs::path& dir) {
    std::error_code ec;
    if (!fs::exists(dir / "capture.yaml", ec)) return {};
    CaptureJob job = read_capture_job(dir);
    if (job.render_only) return {};
    fs::path file = dir / "inputs" / job.schedule;
    std::vector<std::string> out;
    for (const std::string& p : schedule_problems(read_schedule(file)))
        out.push_back(file.string() + ": " + p);
    return out;
}

CaptureReport resume_capture(const fs::path& dir, const SessionOptions& options,
                             const ResumeChanges& changes) {
    CaptureJob job = resumed_job(dir, changes, options);  // says first if there is no capture
    require_writable_capture(dir);
    return run_job(dir, true, options, job);
}

}  // namespace btf
