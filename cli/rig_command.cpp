// btf rig show|ports|status|configure|home|unlock|goto|jog|watch|console|simulate: talk to the
// rig's GRBL controllers like an operator at the machine, or be one.
#include <fmt/format.h>

#include <pthread.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "cli/commands.h"
#include "cli/option_values.h"
#include "cli/rig_link_options.h"
#include "core/error.h"
#include "rig/grbl_simulator.h"
#include "rig/rig_console.h"
#include "rig/rig_operations.h"
#include "rig/transport.h"

namespace btf::cli {

namespace {

struct RigOptions {
    std::string rig = "arm4";
    RigLinkOptions link;
    bool home = false, yes = false;
    std::string view, light;
    // jog / watch / console
    std::string axis, controller;
    double delta = 0, feed = 0, interval = 0.25;
    int count = 0;
    // simulate
    std::string board, pty_link, tcp, axes, fault, flavor = "grblhal";
    std::vector<std::string> set;
    double time_scale = 1;
    bool no_homing = false, wpos = false;
};

// Signal handlers can reach only globals: the stop request of the one motion command this
// process runs (a lock-free atomic is async-signal-safe).
std::atomic<bool> g_stop_motion{false};

void on_stop_signal(int) {
    g_stop_motion = true;
}

/// For a command that moves the rig: SIGINT and SIGTERM stop the motion the safe way (feed
/// hold, then reset: GrblController::halt) instead of leaving the board to finish its queue.
void stop_motion_on_signals(RigDriver& driver) {
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    ::sigaction(SIGINT, &sa, nullptr);
    ::sigaction(SIGTERM, &sa, nullptr);
    OperatorHooks hooks;
    hooks.abort = [] { return g_stop_motion.load(); };
    driver.set_operator(hooks);
}

RigDriver make_driver(const RigOptions& o, bool ignore_settings) {
    RigDriverOptions d = rig_driver_options(o.link);
    d.ignore_settings_mismatch |= ignore_settings;
    return RigDriver(load_rig(o.rig), d);
}

void add_common(CLI::App* cmd, RigOptions& o) {
    cmd->add_option("--rig", o.rig, "Rig: a built-in name (arm4) or a YAML rig file")
        ->capture_default_str();
    add_rig_link_options(cmd, o.link);
}

void run_ports() {
    auto ports = list_serial_ports();
    if (ports.empty()) fmt::print("no serial ports found\n");
    for (const auto& p : ports) fmt::print("{}  {} ({})\n", p.name, p.description, p.transport);
}

void run_goto(const RigOptions& o) {
    ViewLight target{parse_direction("--view", o.view), parse_direction("--light", o.light)};
    RigDriver driver = make_driver(o, false);
    stop_motion_on_signals(driver);
    driver.connect();
    if (o.home) driver.home();
    fmt::print("{}", rig_goto(driver, target).describe());
}

/// Asks on the terminal; false without one (then --yes is needed).
bool confirmed(const std::string& question) {
    if (!::isatty(0)) return false;
    fmt::print("{} [y/N] ", question);
    std::fflush(stdout);
    std::string answer;
    if (!std::getline(std::cin, answer)) return false;
    return answer == "y" || answer == "Y" || answer == "yes";
}

void run_configure(const RigOptions& o) {
    RigDriver driver = make_driver(o, true);
    std::vector<ConfigurePlan> plans = plan_configure(driver);
    size_t lines = 0;
    for (const auto& p : plans) {
        fmt::print("{}", p.describe());
        lines += p.lines.size();
    }
    if (lines == 0) return;
    if (!o.yes && !confirmed(fmt::format("write these {} setting(s)?", lines))) {
        if (!::isatty(0))
            throw InputError("configure", "not a terminal to ask on: pass --yes to write them");
        fmt::print("nothing written\n");
        return;
    }
    fmt::print("{}", apply_configure(driver, plans));
}

void run_jog(const RigOptions& o) {
    auto axis = axis_from_name(o.axis);
    if (!axis)
        throw InputError("AXIS", fmt::format("'{}' is not an axis (turntable, camera_tilt, "
                                             "light_azimuth, light_tilt)",
                                             o.axis));
    check_range("--feed", o.feed, {0}, {1e6});
    RigDriver driver = make_driver(o, false);
    stop_motion_on_signals(driver);
    driver.connect();
    if (o.home) driver.home();
    fmt::print("{}", rig_jog(driver, *axis, o.delta, o.feed));
}

void run_watch(const RigOptions& o) {
    check_range("--interval", o.interval, {0.02}, {3600});
    RigDriver driver = make_driver(o, true);
    driver.connect();
    bool tty = ::isatty(1);
    for (int n = 0; o.count == 0 || n < o.count; ++n) {
        std::string line = watch_line(driver);
        if (tty)
            fmt::print("\r{}\x1b[K", line);
        else
            fmt::print("{}\n", line);
        std::fflush(stdout);
        if (o.count == 0 || n + 1 < o.count)
            std::this_thread::sleep_for(std::chrono::duration<double>(o.interval));
    }
    if (tty) fmt::print("\n");
}

void run_console_command(const RigOptions& o) {
    RigDriver driver = make_driver(o, true);
    RigModel rig = load_rig(o.rig);
    std::string name = o.controller.empty() ? rig.controllers.at(0).name : o.controller;
    rig.require_controller(name);
    GrblController* c = nullptr;
    for (GrblController* k : driver.controllers())
        if (k->config().name == name) c = k;
    if (!c) throw InputError("--board", fmt::format("controller '{}' drives no axis", name));
    c->connect();
    ConsoleOptions co;
    co.prompt = ::isatty(0);
    if (const char* home = std::getenv("HOME"); home && co.prompt)
        co.history_file = std::string(home) + "/.btf_rig_history";
    run_console(*c, 0, stdout, co);
}

void run_simulate(const RigOptions& o, const GlobalOptions& g) {
    RigModel rig = load_rig(o.rig);
    std::string board = o.board.empty() ? rig.controllers.at(0).name : o.board;
    GrblSimulatorOptions so = simulator_for_rig(rig, board, o.axes);
    check_range("--time-scale", o.time_scale, {0, true}, {1e6});
    so.time_scale = o.time_scale;
    so.homing_enabled = !o.no_homing;
    so.report_wpos = o.wpos;
    so.flavor = parse_grbl_flavor(o.flavor);
    for (const std::string& kv : o.set) {
        auto eq = kv.find('=');
        char* end = nullptr;
        long n = eq == std::string::npos ? -1 : std::strtol(kv.c_str(), &end, 10);
        double v = n < 0 || end != kv.c_str() + eq ? 0 : std::strtod(kv.c_str() + eq + 1, &end);
        if (n < 0 || eq + 1 == kv.size() || *end != '\0')
            throw InputError("--set", fmt::format("'{}' is not N=VALUE (e.g. 20=1)", kv));
        so.settings[static_cast<int>(n)] = v;
    }
    if (!o.fault.empty())
        so.faults = for_option("--fault", [&] { return parse_fault_spec(o.fault); });
    so.pty_link = o.pty_link;
    so.pty = !o.pty_link.empty() || o.tcp.empty();
    if (!o.tcp.empty()) {
        auto colon = o.tcp.rfind(':');
        std::string host = colon == std::string::npos ? "" : o.tcp.substr(0, colon);
        if (host != "127.0.0.1" && host != "localhost")
            throw InputError("--tcp",
                             "the simulator binds loopback only: give 127.0.0.1:PORT, "
                             "got '" +
                                 o.tcp + "'");
        char* end = nullptr;
        long port = std::strtol(o.tcp.c_str() + colon + 1, &end, 10);
        if (*end != '\0' || port < 0 || port > 65535)
            throw InputError("--tcp", "port must be 0..65535, got '" + o.tcp + "'");
        so.tcp = true;
        so.tcp_port = static_cast<int>(port);
    }
    // Block the stop signals before the simulator thread starts so that only sigwait sees them.
    sigset_t stop;
    sigemptyset(&stop);
    sigaddset(&stop, SIGINT);
    sigaddset(&stop, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &stop, nullptr);
    GrblSimulator sim(so);
    if (so.pty) fmt::print("pty {}\n", sim.pty_path());
    if (so.tcp) fmt::print("tcp {}\n", sim.tcp_address());
    std::fflush(stdout);
    if (!g.quiet)
        fmt::print(stderr, "simulating {} controller '{}' of rig '{}' ({}x time); Ctrl-C stops\n",
                   o.flavor, board, rig.name, o.time_scale);
    int sig = 0;
    sigwait(&stop, &sig);
}

}  // namespace

void setup_rig(CLI::App& app, const GlobalOptions& g) {
    auto o = std::make_shared<RigOptions>();
    CLI::App* rig = app.add_subcommand("rig",
                                       "Drive the rig's GRBL/grblHAL controllers, or "
                                       "simulate one");
    rig->require_subcommand(1);

    CLI::App* show = rig->add_subcommand(
        "show", "Print a rig as commented YAML, every key explained (a start for your own)");
    show->add_option("--rig", o->rig, "Rig: a built-in name (arm4) or a YAML rig file")
        ->capture_default_str();
    show->callback([o] { fmt::print("{}", rig_to_commented_yaml(load_rig(o->rig))); });

    CLI::App* ports = rig->add_subcommand("ports", "List serial ports");
    ports->callback([] { run_ports(); });

    CLI::App* status = rig->add_subcommand(
        "status", "Connect, check settings against the rig, report state and positions");
    add_common(status, *o);
    status->callback([o] {
        RigDriver d = make_driver(*o, true);
        fmt::print("{}", rig_status(d));
    });

    CLI::App* home = rig->add_subcommand("home", "Home every controller ($H)");
    add_common(home, *o);
    home->callback([o] {
        RigDriver d = make_driver(*o, false);
        stop_motion_on_signals(d);
        fmt::print("{}", rig_home(d));
    });

    CLI::App* go = rig->add_subcommand("goto", "Move camera and light to sample-frame directions");
    add_common(go, *o);
    go->add_option("--view", o->view, "Camera direction THETA,PHI (degrees)")->required();
    go->add_option("--light", o->light, "Light direction THETA,PHI (degrees)")->required();
    go->add_flag("--home", o->home, "Home first (when positions are not trusted)");
    go->callback([o] { run_goto(*o); });

    CLI::App* configure = rig->add_subcommand(
        "configure",
        "Write the rig file's $ settings to each controller (shows the changes first)");
    add_common(configure, *o);
    configure->add_flag("--yes", o->yes, "Write without asking");
    configure->callback([o] { run_configure(*o); });

    CLI::App* unlock = rig->add_subcommand(
        "unlock", "Clear an Alarm ($X), saying why it happened and whether that is safe");
    add_common(unlock, *o);
    unlock->callback([o] {
        RigDriver d = make_driver(*o, true);
        d.connect();
        fmt::print("{}", rig_unlock(d));
    });

    CLI::App* jog = rig->add_subcommand(
        "jog", "Jog one axis by DELTA degrees ($J=), within its limits and the minimum separation");
    add_common(jog, *o);
    jog->add_option("AXIS", o->axis, "turntable, camera_tilt, light_azimuth or light_tilt")
        ->required();
    jog->add_option("DELTA", o->delta, "Degrees to move (negative: the other way)")->required();
    jog->add_option("--feed", o->feed, "Jog rate in deg/min (default: a quarter of max rate)");
    jog->add_flag("--home", o->home, "Home first (when positions are not trusted)");
    jog->callback([o] { run_jog(*o); });

    CLI::App* watch =
        rig->add_subcommand("watch", "A live status line of every controller (Ctrl-C stops)");
    add_common(watch, *o);
    watch->add_option("--interval", o->interval, "Seconds between updates")->capture_default_str();
    watch->add_option("--count", o->count, "Stop after this many updates (0: never)");
    watch->callback([o] { run_watch(*o); });

    CLI::App* console = rig->add_subcommand(
        "console", "An interactive line console to one controller (? ! ~ ^X, errors in words)");
    add_common(console, *o);
    console->add_option("--board", o->controller, "Which controller (default: the first)");
    console->callback([o] { run_console_command(*o); });

    CLI::App* sim = rig->add_subcommand(
        "simulate", "Run a virtual grblHAL or GRBL 1.1 controller on a pty and/or loopback TCP");
    sim->add_option("--rig", o->rig, "Rig whose settings the board reports")->capture_default_str();
    sim->add_option("--board", o->board,
                    "Which controller of the rig to simulate (default: the "
                    "first)");
    sim->add_option("--pty-link", o->pty_link, "Publish the pty as this symlink");
    sim->add_option("--tcp", o->tcp, "Also (or only) serve TCP on 127.0.0.1:PORT (0: any port)");
    sim->add_option("--axes", o->axes, "Board axis letters, e.g. XYZA (default: the rig's)");
    sim->add_option("--time-scale", o->time_scale, "Run motion this many times faster")
        ->capture_default_str();
    sim->add_option("--fault", o->fault,
                    "Inject faults: 'KIND:key=value,...; ...' with KIND drop|error|alarm|garbage|"
                    "stall|lose-steps and keys line|match|nth|code|seconds|axis|deg");
    sim->add_option("--flavor", o->flavor,
                    "grblhal (silent on connect, error latch, $44.. homing cycles) or grbl "
                    "(1.1h on an Arduino: resets when the port opens)")
        ->capture_default_str();
    sim->add_option("--set", o->set,
                    "A $ setting to start with, N=VALUE (repeatable), e.g. --set 20=0");
    sim->add_flag("--no-homing", o->no_homing, "Homing disabled ($22=0): starts Idle");
    sim->add_flag("--wpos", o->wpos, "Report WPos + WCO ($10=0) instead of MPos");
    sim->callback([o, &g] { run_simulate(*o, g); });
}

}  // namespace btf::cli
