// btf capture: run a schedule on the rig (or its simulated boards) into a dataset folder,
// render a sampling without a rig (--no-rig), or continue either with --resume. SIGINT finishes the
// current sample and stops (a second SIGINT abandons it); SIGTERM abandons it at once. Either way
// the folder is left consistent and the command says how to resume.
#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <set>
#include <vector>

#include "acquisition/capture_session.h"
#ifdef BTF_HAVE_MPI
#include "acquisition/mpi_render.h"
#endif
#include "cli/commands.h"
#include "cli/option_values.h"
#include "cli/rig_link_options.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/image.h"
#include "core/sampling.h"
#include "dataset/journal.h"
#include "rig/rig_driver.h"
#include "rig/schedule.h"

namespace btf::cli {

namespace {

namespace fs = std::filesystem;

/// A capture stopped on request (SIGINT/SIGTERM): the folder is consistent, the resume
/// command printed; the process exits with this code.
struct CaptureStopped {
    int exit_code;
};

struct CaptureCliOptions {
    std::string schedule, sampling, out, resume;
    bool simulate_rig = false;
    double time_scale = 1;
    RigLinkOptions link;
    std::string rig_fault;
    bool no_rig = false, no_shadows = false, linear = false;
    std::string camera = "simulated", surface = "coins", camera_command, camera_ext = "jpg";
    std::string camera_model = "default";
    int size = 256, spp = 4, camera_attempts = 3;
    double camera_timeout = 30;
    uint64_t seed = kDefaultSeed;
    std::string pixel_format = "half";
    bool stop_on_camera_failure = false;
    bool replace = false;
};

/// Every numeric option in its sane range, before anything is created (a bad one named,
/// exit 2, and no folder left behind).
void check_options(const CaptureCliOptions& o) {
    check_range("--camera-attempts", o.camera_attempts, {1}, {100});
    check_range("--camera-timeout", o.camera_timeout, {0, true}, {86400});
    check_range("--size", o.size, {1}, {kMaxImageSide});
    check_range("--spp", o.spp, {1}, {65536});
    check_range("--time-scale", o.time_scale, {0, true}, {1e6});
}

/// --replace: removes the capture an earlier run left in `dir` (only btfkit's own files;
/// anything else there stops it), saying what it removes.
void replace_capture(const fs::path& dir, bool quiet) {
    std::error_code ec;
    if (!fs::exists(dir, ec)) return;
    if (!fs::is_directory(dir, ec))
        throw InputError("--replace", dir.string() + " is not a folder");
    const std::set<std::string> ours = {"capture.yaml", "dataset.yaml", "journal.log", "inputs",
                                        "images"};
    std::vector<fs::path> remove;
    for (const auto& f : fs::directory_iterator(dir, ec)) {
        const std::string name = f.path().filename().string();
        if (!ours.count(name) && !is_atomic_temporary_name(name))
            throw InputError("--replace", fmt::format("{} holds '{}', which btf capture did not "
                                                      "write; will not remove the folder's "
                                                      "contents",
                                                      dir.string(), name));
        remove.push_back(f.path());
    }
    if (remove.empty()) return;
    size_t images = 0;
    for (const auto& f : fs::directory_iterator(dir / "images", ec)) images += f.is_regular_file();
    size_t journaled = 0;
    try {
        journaled = read_journal(dir).size();
    } catch (const Error&) {
        // a damaged journal is removed all the same
    }
    if (!quiet)
        std::fprintf(stderr, "%s\n",
                     fmt::format("btf: --replace: removing the capture in {} ({} image files, "
                                 "{} journaled samples, its manifest and inputs)",
                                 dir.string(), images, journaled)
                         .c_str());
    for (const fs::path& p : remove) {
        fs::remove_all(p, ec);
        if (ec)
            throw FileError(p.string(), "cannot remove (--replace): " + ec.message(),
                            FileProblem::Unusable);
    }
}

// Signal handlers can reach only globals; this is the one the capture command installs
// for the duration of a run (lock-free atomics are async-signal-safe).
RunControl* g_control = nullptr;
volatile sig_atomic_t g_signal = 0;

void on_signal(int sig) {
    if (!g_control) return;
    g_signal = sig;
    const char* msg;
    if (sig == SIGINT && !g_control->stop) {
        g_control->stop = true;
        msg = "\nbtf: stopping after the current sample (Ctrl-C again to abandon it)\n";
    } else {
        g_control->stop = true;
        g_control->abandon = true;
        msg = "\nbtf: abandoning the current sample and stopping\n";
    }
    ssize_t ignored = ::write(2, msg, std::strlen(msg));
    (void)ignored;
}

/// Installs the handlers for one run and removes them afterwards.
class SignalScope {
  public:
    explicit SignalScope(RunControl& control) {
        g_control = &control;
        struct sigaction sa {};
        sa.sa_handler = on_signal;
        sigemptyset(&sa.sa_mask);
        ::sigaction(SIGINT, &sa, &old_int_);
        ::sigaction(SIGTERM, &sa, &old_term_);
    }
    ~SignalScope() {
        ::sigaction(SIGINT, &old_int_, nullptr);
        ::sigaction(SIGTERM, &old_term_, nullptr);
        g_control = nullptr;
    }

  private:
    struct sigaction old_int_ {
    }, old_term_{};
};

/// True when the operator pressed Enter on this terminal (consumes the line): the go-ahead to
/// continue after the machine's own feed hold. Never true without a terminal.
bool enter_pressed() {
    if (!::isatty(0)) return false;
    pollfd p{0, POLLIN, 0};
    if (::poll(&p, 1, 0) <= 0 || !(p.revents & POLLIN)) return false;
    char buf[256];
    ssize_t n = ::read(0, buf, sizeof buf);
    return n > 0;
}

void run(const CaptureCliOptions& o, const GlobalOptions& g, RenderShare* share) {
    RunControl control;
    control.operator_continue = enter_pressed;
    RigDriverOptions link = rig_driver_options(o.link);
    SessionOptions so;
    so.quiet = g.quiet;
    so.control = &control;
    so.share = share;
    std::string dir = o.resume.empty() ? o.out : o.resume;
    check_options(o);
    if (o.replace && !o.resume.empty())
        throw InputError("--replace", "starts a new capture; it cannot be used with --resume");
    CaptureReport r;
    {
        SignalScope signals(control);
        if (!o.resume.empty()) {
            r = resume_capture(o.resume, so, {link.addresses, link});
        } else {
            if (o.out.empty()) throw InputError("--out", "the dataset folder is required");
            CaptureJob job;
            job.render_only = o.no_rig;
            if (o.no_rig) {
                if (o.sampling.empty()) throw InputError("--sampling", "required with --no-rig");
                if (!o.schedule.empty())
                    throw InputError("--no-rig", "renders a sampling (--sampling), not a schedule");
            } else {
                if (o.schedule.empty())
                    throw InputError("SCHEDULE",
                                     "a schedule.yaml (btf plan) is required; for a "
                                     "render-only capture pass --no-rig --sampling");
                if (!o.sampling.empty())
                    throw InputError("--sampling",
                                     "the schedule holds the sampling; use it "
                                     "only with --no-rig");
                job.rig.simulate = o.simulate_rig;
                job.rig.time_scale = o.time_scale;
                job.rig.faults = o.rig_fault;
                job.rig.addresses = link.addresses;
                job.rig.link = link;
            }
            job.seed = o.seed;
            job.pixel_format = parse_pixel_format(o.pixel_format, "--pixel-format");
            job.camera.kind = o.camera;
            job.camera.surface = o.surface;
            job.camera.camera_model = o.camera_model;
            job.camera.size = o.size;
            job.camera.spp = o.spp;
            job.camera.shadows = !o.no_shadows;
            job.camera.command = o.camera_command;
            job.camera.extension = o.camera_ext;
            job.camera.timeout_s = o.camera_timeout;
            job.camera.srgb = !o.linear;
            job.camera_attempts = o.camera_attempts;
            job.stop_on_camera_failure = o.stop_on_camera_failure;
            if (o.replace) {
                // The new inputs must be good before the old capture goes.
                if (o.no_rig)
                    load_sampling(o.sampling);
                else
                    read_schedule(o.schedule);
                replace_capture(o.out, g.quiet);
            }
            r = start_capture(job, o.no_rig ? o.sampling : o.schedule, o.out, so);
        }
    }
    fmt::print("{} captured in {:.1f} s ({} already there, {} missing){}\n", r.captured,
               r.elapsed_s, r.already, r.missing,
               r.redone ? fmt::format(", {} damaged files redone", r.redone) : "");
    if (r.stopped) {
        std::fprintf(
            stderr, "btf: capture stopped; %s\n",
            fmt::format("resume with: {}btf capture --resume {}", share ? "mpirun ... " : "", dir)
                .c_str());
        std::fflush(stdout);
        throw CaptureStopped{g_signal == SIGTERM ? 143 : 130};
    }
}

#ifdef BTF_HAVE_MPI
/// Under mpirun: only a render-only capture with a simulated camera is shared.
void check_shareable(const CaptureCliOptions& o) {
    bool render_only = o.no_rig, simulated = o.camera != "command";
    if (!o.resume.empty()) {
        CaptureJob job = read_capture_job(o.resume);
        render_only = job.render_only;
        simulated = job.camera.kind != "command";
    }
    if (!render_only)
        throw InputError("mpirun", "only a render-only capture (--no-rig) is shared across ranks");
    if (!simulated) throw InputError("mpirun", "a command camera cannot be shared across ranks");
}

/// Rank 0 runs the capture and owns the dataset; the other ranks render their share.
void run_shared(const CaptureCliOptions& o, const GlobalOptions& g) {
    MpiSession mpi;
    const fs::path dir = o.resume.empty() ? o.out : o.resume;
    if (mpi.rank() != 0) {
        try {
            CaptureOptions co;
            co.quiet = true;
            MpiRenderReport r = render_share_of_rank(mpi, dir, co);
            if (!g.quiet && r.rendered + r.failed > 0)
                fmt::print(stderr, "rank {} of {}: rendered {} pairs ({} failed) in {:.1f} s\n",
                           mpi.rank(), mpi.size(), r.rendered, r.failed, r.seconds);
        } catch (const std::exception& e) {
            fmt::print(stderr, "btf: error: rank {}: {}\n", mpi.rank(), e.what());
            mpi.abort(1);
        }
        return;
    }
    MpiRenderShare share(mpi);
    int code = 0;
    std::string error;
    try {
        check_shareable(o);
        run(o, g, &share);
    } catch (const CaptureStopped& stopped) {
        code = stopped.exit_code;
    } catch (const Error& e) {
        code = e.exit_code();
        error = e.what();
    } catch (const std::exception& e) {
        code = 1;
        error = e.what();
    }
    // The others end by themselves when they were told there is nothing to do or every
    // picture was taken; otherwise they wait on rank 0 and the whole job is ended.
    const bool others_done = share.finish();
    if (!error.empty()) fmt::print(stderr, "btf: error: {}\n", error);
    std::fflush(stdout);
    if (!others_done || code != 0) mpi.abort(code ? code : 1);
}
#endif

}  // namespace

void setup_capture(CLI::App& app, const GlobalOptions& g) {
    auto o = std::make_shared<CaptureCliOptions>();
    CLI::App* cmd = app.add_subcommand(
        "capture", "Capture a dataset (render-only with --no-rig), or continue one with --resume");
    cmd->add_option("SCHEDULE", o->schedule, "schedule.yaml from btf plan (rig mode)");
    cmd->add_option("--resume", o->resume, "Continue the capture in this dataset folder");
    cmd->add_flag("--simulate-rig", o->simulate_rig,
                  "Run the rig's boards as simulated grblHAL controllers in-process (on ptys)");
    cmd->add_option("--time-scale", o->time_scale,
                    "Simulated rig: motion, settle and exposure run this many times faster")
        ->check(CLI::PositiveNumber);
    add_rig_link_options(cmd, o->link);
    cmd->add_option("--rig-fault", o->rig_fault,
                    "Simulated rig: faults to inject (drop|error|alarm|stall|...:match=G0,nth=3)");
    cmd->add_option("-o,--out", o->out, "New dataset folder");
    cmd->add_flag("--replace", o->replace,
                  "Remove the capture an earlier run left in --out (says what it removes) and "
                  "start afresh");
    cmd->add_option("--sampling", o->sampling,
                    "Sampling preset (tensortextures-777, bonn-81) or ring-list YAML file");
    cmd->add_flag("--no-rig", o->no_rig, "Render-only: no motion, all pairs in parallel");
    cmd->add_option("--camera", o->camera, "simulated | simulated-perspective | command")
        ->check(CLI::IsMember({"simulated", "simulated-perspective", "command"}));
    cmd->add_option(
        "--camera-model", o->camera_model,
        "simulated-perspective: camera.yaml or a built-in model (default, default-srgb)");
    cmd->add_option("--surface", o->surface, "Simulated camera: surface spec (coins:seed=7, ...)");
    cmd->add_option("--size", o->size, "Simulated camera: image width in texels");
    cmd->add_option("--spp", o->spp, "Simulated camera: samples per texel");
    cmd->add_flag("--no-shadows", o->no_shadows, "Simulated camera: no shadow rays");
    cmd->add_option("--camera-command", o->camera_command,
                    "Command camera: template with {path} {view} {light} {step}");
    cmd->add_option("--camera-ext", o->camera_ext, "Command camera: extension of its files");
    cmd->add_option("--camera-timeout", o->camera_timeout, "Command camera: seconds per capture");
    cmd->add_flag("--linear", o->linear, "Command camera: files are linear (not sRGB)");
    cmd->add_option("--camera-attempts", o->camera_attempts, "Tries per sample before missing");
    cmd->add_flag("--stop-on-camera-failure", o->stop_on_camera_failure,
                  "Stop the run when a sample fails every attempt (default: mark it missing)");
    cmd->add_option("--seed", o->seed, "Seed of the simulated captures");
    cmd->add_option("--pixel-format", o->pixel_format, "half | float EXR")
        ->check(CLI::IsMember({"half", "float"}));
    cmd->callback([o, &g] {
#ifdef BTF_HAVE_MPI
        if (launched_by_mpi()) return run_shared(*o, g);
#endif
        try {
            run(*o, g, nullptr);
        } catch (const CaptureStopped& stopped) {
            std::exit(stopped.exit_code);
        }
    });
}

}  // namespace btf::cli
