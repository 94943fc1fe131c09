// btf rig show|ports|status|home|goto|simulate: talk to the rig's GRBL controllers, or be one.
#include <fmt/format.h>

#include <pthread.h>
#include <csignal>
#include <cstdio>
#include <memory>

#include "cli/commands.h"
#include "cli/option_values.h"
#include "core/error.h"
#include "rig/grbl_simulator.h"
#include "rig/rig_operations.h"
#include "rig/transport.h"

namespace btf::cli {

namespace {

struct RigOptions {
    std::string rig = "arm4";
    std::vector<std::string> controllers;  // NAME=ADDRESS
    bool ignore_settings = false, char_counting = false, trust_position = false, home = false;
    double reply_timeout_s = 5, connect_wait_s = 1.5;
    std::string view, light;
    // simulate
    std::string board, pty_link, tcp, axes, fault, flavor = "grblhal";
    double time_scale = 1;
    bool no_homing = false, wpos = false;
};

RigDriver make_driver(const RigOptions& o, bool ignore_settings) {
    RigDriverOptions d;
    for (const auto& c : o.controllers) d.addresses.insert(parse_name_address("--controller", c));
    d.mode = o.char_counting ? StreamMode::CharacterCounting : StreamMode::SendAndWait;
    d.ignore_settings_mismatch = ignore_settings || o.ignore_settings;
    d.trust_position = o.trust_position;
    if (!(o.reply_timeout_s > 0)) throw InputError("--reply-timeout", "must be > 0");
    d.timing.reply_timeout = std::chrono::milliseconds(static_cast<long>(o.reply_timeout_s * 1000));
    if (!(o.connect_wait_s >= 0)) throw InputError("--connect-wait", "must be >= 0");
    d.timing.banner_wait = std::chrono::milliseconds(static_cast<long>(o.connect_wait_s * 1000));
    return RigDriver(load_rig(o.rig), d);
}

void add_common(CLI::App* cmd, RigOptions& o) {
    cmd->add_option("--rig", o.rig, "Rig: a built-in name (arm4) or a YAML rig file")
        ->capture_default_str();
    cmd->add_option("--controller", o.controllers,
                    "Override a controller's address: NAME=ADDRESS (/dev/ttyUSB0, a pty, "
                    "tcp:HOST:PORT); repeatable")
        ->default_str("");
    cmd->add_flag("--ignore-settings", o.ignore_settings,
                  "Run although the controller's $$ settings differ from the rig file");
    cmd->add_flag("--char-counting", o.char_counting,
                  "Stream by character counting against the receive buffer (default: "
                  "send-and-wait)");
    cmd->add_option("--reply-timeout", o.reply_timeout_s, "Seconds to wait for each reply")
        ->capture_default_str();
    cmd->add_option("--connect-wait", o.connect_wait_s,
                    "Seconds to wait for the banner of a board that resets when the port opens "
                    "(Arduino) before waking it with a blank line")
        ->capture_default_str();
}

void run_ports() {
    auto ports = list_serial_ports();
    if (ports.empty()) fmt::print("no serial ports found\n");
    for (const auto& p : ports) fmt::print("{}  {} ({})\n", p.name, p.description, p.transport);
}

void run_goto(const RigOptions& o) {
    ViewLight target{parse_direction("--view", o.view), parse_direction("--light", o.light)};
    RigDriver driver = make_driver(o, false);
    driver.connect();
    if (o.home) driver.home();
    fmt::print("{}", rig_goto(driver, target).describe());
}

void run_simulate(const RigOptions& o, const GlobalOptions& g) {
    RigModel rig = load_rig(o.rig);
    std::string board = o.board.empty() ? rig.controllers.at(0).name : o.board;
    GrblSimulatorOptions so = simulator_for_rig(rig, board, o.axes);
    check_range("--time-scale", o.time_scale, {0, true}, {1e6});
    so.time_scale = o.time_scale;
    so.homing_enabled = !o.no_homing;
    so.report_wpos = o.wpos;
    if (o.flavor == "grbl") {
        so.banner = "Grbl 1.1h ['$' for help]";
        so.error_latch = false;
    } else if (o.flavor != "grblhal") {
        throw InputError("--flavor", "expected grblhal or grbl, got '" + o.flavor + "'");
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
        fmt::print(stderr, "simulating controller '{}' of rig '{}' ({}x time); Ctrl-C stops\n",
                   board, rig.name, o.time_scale);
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
        fmt::print("{}", rig_home(d));
    });

    CLI::App* go = rig->add_subcommand("goto", "Move camera and light to sample-frame directions");
    add_common(go, *o);
    go->add_option("--view", o->view, "Camera direction THETA,PHI (degrees)")->required();
    go->add_option("--light", o->light, "Light direction THETA,PHI (degrees)")->required();
    go->add_flag("--home", o->home, "Home first (positions are not trusted after connecting)");
    go->add_flag("--trust-position", o->trust_position,
                 "Trust the controller's position without homing (homed earlier)");
    go->callback([o] { run_goto(*o); });

    CLI::App* sim = rig->add_subcommand(
        "simulate", "Run a virtual grblHAL-compatible controller on a pty and/or loopback TCP");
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
    sim->add_option("--flavor", o->flavor, "grblhal (error latch) or grbl (1.1h)")
        ->capture_default_str();
    sim->add_flag("--no-homing", o->no_homing, "Homing disabled ($22=0): starts Idle");
    sim->add_flag("--wpos", o->wpos, "Report WPos + WCO ($10=0) instead of MPos");
    sim->callback([o, &g] { run_simulate(*o, g); });
}

}  // namespace btf::cli
