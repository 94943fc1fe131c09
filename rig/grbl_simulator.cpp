#include "rig/grbl_simulator.h"

#include "rig/controller_settings.h"

#include <fmt/format.h>

#include <algorithm>
#include <mutex>
#include <string_view>
#include <thread>

#include "core/error.h"
#include "rig/grbl_sim_endpoints.h"
#include "rig/grbl_sim_interpreter.h"
#include "rig/grbl_sim_machine.h"

namespace btf {

std::string_view grbl_flavor_name(GrblFlavor flavor) {
    return flavor == GrblFlavor::Grbl11 ? "grbl" : "grblhal";
}

GrblFlavor parse_grbl_flavor(std::string_view text) {
    if (text == "grbl") return GrblFlavor::Grbl11;
    if (text == "grblhal") return GrblFlavor::GrblHal;
    throw InputError("--flavor", fmt::format("expected grbl or grblhal, got '{}'", text));
}

GrblSimulatorOptions simulator_for_rig(const RigModel& rig, const std::string& controller,
                                       const std::string& letters) {
    rig.require_controller(controller);
    GrblSimulatorOptions o;
    for (Axis a : kAllAxes) {
        const AxisSpec& s = rig.axis(a);
        if (s.controller != controller) continue;
        if (!letters.empty() && letters.find(s.letter) == std::string::npos) continue;
        SimulatedAxis sa;
        sa.letter = s.letter;
        sa.steps_per_deg = s.steps_per_deg;
        sa.max_rate_deg_per_min = s.max_rate_deg_per_min;
        sa.accel_deg_per_s2 = s.accel_deg_per_s2;
        sa.travel_deg = s.max_deg - s.min_deg;
        o.axes.push_back(sa);
    }
    for (char c : letters) {
        if (std::string_view("XYZABC").find(c) == std::string_view::npos)
            throw InputError("axes", fmt::format("'{}' is not a GRBL axis letter (XYZABC)", c));
        bool have = false;
        for (const auto& a : o.axes) have |= a.letter == c;
        if (!have) o.axes.push_back(SimulatedAxis{c});
    }
    if (o.axes.empty())
        throw InputError("controller", fmt::format("controller '{}' drives no axis of rig '{}'",
                                                   controller, rig.name));
    const ControllerSpec& spec = rig.require_controller(controller);
    o.homing_enabled = spec.homing;
    o.homing_seek_deg_per_min = spec.homing_seek_deg_per_min;
    o.homing_pulloff_deg = spec.homing_pulloff_deg;
    // $22 is homing_enabled's to say (grblHAL keeps its other bits); the rest as the rig has it.
    for (const ExpectedSetting& e : controller_settings(rig, controller))
        if (e.number < 100 && e.number != 22) o.settings[e.number] = e.value;
    // grblHAL's default cycles ($44=Z, $45=XY) plus every other axis in $46, as `btf rig
    // configure` proposes, so that $H homes the whole board.
    unsigned used = 0;
    for (const auto& a : o.axes) used |= 1u << grbl_axis_index(a.letter);
    o.homing_cycles = {4u, 3u, used & ~7u};
    return o;
}

namespace {

GrblSimulatorOptions checked(GrblSimulatorOptions o) {
    if (!(o.time_scale > 0))
        throw InputError("time scale", fmt::format("{} is not > 0", o.time_scale));
    if (o.axes.empty()) throw InputError("simulator", "needs at least one axis");
    if (!o.pty && !o.tcp) throw InputError("simulator", "serve a pty, TCP or both");
    return o;
}

}  // namespace

// The controller thread's world. Everything but the thread itself is guarded by `m`; the
// endpoints' descriptors change only on the controller thread, which waits on them unlocked.
struct GrblSimulator::Impl {
    explicit Impl(GrblSimulatorOptions options)
        : opt(checked(std::move(options))),
          machine(opt),
          endpoints({opt.pty, opt.pty_link, opt.tcp, opt.tcp_port}),
          interpreter(opt, machine,
                      {[this](std::string_view bytes) { endpoints.write(bytes); },
                       [this] {
                           ++drops;
                           endpoints.drop_connection();
                       }}) {}

    GrblSimulatorOptions opt;
    SimMachine machine;
    SimEndpoints endpoints;
    SimInterpreter interpreter;
    mutable std::mutex m;
    std::thread thread;
    bool stop = false;
    int drops = 0;

    /// Real-time input from this side of the link (the pendant), then a wake-up for the thread.
    template <class F>
    void act(F&& f) {
        {
            std::lock_guard lock(m);
            auto now = SimClock::now();
            machine.update(now);
            f(now);
        }
        endpoints.wake();
    }

    /// Runs what is due; returns when the thread next has something to do.
    SimClock::time_point step(SimClock::time_point now) {
        machine.update(now);
        interpreter.service(now);
        machine.update(now);
        auto next = now + std::chrono::milliseconds(50);
        if (auto e = interpreter.next_event()) next = std::min(next, *e);
        return next;
    }

    void loop() {
        for (;;) {
            SimClock::time_point next;
            {
                std::lock_guard lock(m);
                if (stop) return;
                next = step(SimClock::now());
            }
            SimEndpoints::Ready ready = endpoints.wait(next);
            if (!ready.any()) continue;
            std::lock_guard lock(m);
            auto now = SimClock::now();
            machine.update(now);
            endpoints.serve(
                ready, [&](std::string_view bytes) { interpreter.on_bytes(bytes, now); },
                [&] { interpreter.on_connect(now); });
        }
    }
};

GrblSimulator::GrblSimulator(GrblSimulatorOptions options)
    : impl_(std::make_unique<Impl>(std::move(options))) {
    Impl& s = *impl_;
    s.interpreter.boot();
    s.thread = std::thread([&s] { s.loop(); });
}

GrblSimulator::~GrblSimulator() {
    Impl& s = *impl_;
    {
        std::lock_guard lock(s.m);
        s.stop = true;
    }
    s.endpoints.wake();
    if (s.thread.joinable()) s.thread.join();
}

std::string GrblSimulator::pty_path() const {
    std::lock_guard lock(impl_->m);
    return impl_->endpoints.pty_path();
}

int GrblSimulator::tcp_port() const {
    return impl_->endpoints.tcp_port();
}

std::string GrblSimulator::tcp_address() const {
    return fmt::format("tcp:127.0.0.1:{}", tcp_port());
}

std::string GrblSimulator::address() const {
    return impl_->opt.pty ? pty_path() : tcp_address();
}

void GrblSimulator::press_feed_hold() {
    impl_->act([&](SimClock::time_point now) { impl_->interpreter.on_bytes("!", now); });
}

void GrblSimulator::press_cycle_start() {
    impl_->act([&](SimClock::time_point now) { impl_->interpreter.on_bytes("~", now); });
}

void GrblSimulator::set_safety_door(bool open) {
    impl_->act([&](SimClock::time_point now) { impl_->interpreter.door(open, now); });
}

void GrblSimulator::power_cycle() {
    impl_->act([&](SimClock::time_point now) { impl_->interpreter.power_up(now); });
}

std::map<int, double> GrblSimulator::settings() const {
    std::lock_guard lock(impl_->m);
    return impl_->machine.settings().values();
}

std::vector<SimulatedOutputEvent> GrblSimulator::output_events() const {
    std::lock_guard lock(impl_->m);
    return impl_->machine.outputs().events();
}

std::vector<double> GrblSimulator::machine_position() const {
    std::lock_guard lock(impl_->m);
    return impl_->machine.position(SimClock::now());
}

GrblState GrblSimulator::state() const {
    std::lock_guard lock(impl_->m);
    return impl_->machine.state();
}

long GrblSimulator::lines_received() const {
    std::lock_guard lock(impl_->m);
    return impl_->interpreter.lines_received();
}

int GrblSimulator::connections_dropped() const {
    std::lock_guard lock(impl_->m);
    return impl_->drops;
}

}  // namespace btf
