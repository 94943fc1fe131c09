#include "rig/rig_driver.h"

#include <fmt/format.h>

#include "rig/motion.h"

namespace btf {

std::vector<GrblControllerConfig> controller_configs(const RigModel& rig,
                                                     const RigDriverOptions& options) {
    for (const auto& [name, address] : options.addresses) rig.require_controller(name);
    std::vector<GrblControllerConfig> out;
    for (const ControllerSpec& spec : rig.controllers) {
        GrblControllerConfig c;
        c.timing = options.timing;
        c.name = spec.name;
        auto it = options.addresses.find(spec.name);
        c.address = it != options.addresses.end() ? it->second : spec.address;
        c.baud = spec.baud;
        c.trigger = spec.trigger;
        c.trigger_pin = spec.trigger_pin;
        c.trigger_pulse_s = spec.trigger_pulse_s;
        c.expected_settings = controller_settings(rig, spec.name);
        c.mode = options.mode;
        c.ignore_settings_mismatch = options.ignore_settings_mismatch;
        c.trust_position = options.trust_position;
        for (Axis a : kAllAxes) {
            const AxisSpec& s = rig.axis(a);
            if (s.controller != spec.name) continue;
            c.axes.push_back({std::string(axis_name(a)), s.letter, s.steps_per_deg,
                              s.max_rate_deg_per_min, s.accel_deg_per_s2, s.min_deg, s.max_deg,
                              s.home_deg});
        }
        if (!c.axes.empty()) out.push_back(std::move(c));  // a board with no rig axes idles
    }
    return out;
}

RigDriver::RigDriver(RigModel rig, RigDriverOptions options) : rig_(std::move(rig)) {
    for (auto& c : controller_configs(rig_, options))
        controllers_.push_back(std::make_unique<GrblController>(std::move(c)));
    for (Axis a : kAllAxes)
        for (size_t i = 0; i < controllers_.size(); ++i)
            if (controllers_[i]->config().name == rig_.axis(a).controller) board_of_[size_t(a)] = i;
}

std::vector<GrblController*> RigDriver::controllers() {
    std::vector<GrblController*> v;
    for (auto& c : controllers_) v.push_back(c.get());
    return v;
}

GrblController& RigDriver::controller_of(Axis axis) {
    return *controllers_[board_of_[size_t(axis)]];
}

void RigDriver::connect() {
    known_.reset();
    for (auto& c : controllers_) c->connect();
}

void RigDriver::disconnect() {
    for (auto& c : controllers_) c->disconnect();
    known_.reset();
}

void RigDriver::reconnect() {
    disconnect();
    connect();
}

void RigDriver::home() {
    for (auto& c : controllers_) {
        if (c->state() == ControllerState::Disconnected) c->connect();
        if (c->state() == ControllerState::Alarm || c->state() == ControllerState::Init)
            c->soft_reset();
        c->home();
    }
    known_ = position();
}

std::string RigDriver::description() const {
    std::string s;
    for (const auto& c : controllers_) {
        const auto& b = c->banner();
        s += fmt::format("{}{}: {} at {} ({})", s.empty() ? "" : "; ", c->config().name,
                         b ? b->firmware + " " + b->version : "GRBL", c->config().address,
                         controller_state_name(c->state()));
    }
    return s;
}

bool RigDriver::positions_trusted() const {
    for (const auto& c : controllers_)
        if (!c->positions_trusted()) return false;
    return !controllers_.empty();
}

AxisPositions RigDriver::position() {
    AxisPositions p;
    std::vector<std::map<char, double>> per_board;
    for (auto& c : controllers_) per_board.push_back(c->position());
    for (Axis a : kAllAxes) p[a] = per_board[board_of_[size_t(a)]].at(rig_.axis(a).letter);
    known_ = p;
    return p;
}

void RigDriver::move_to(const AxisPositions& target) {
    for (auto& c : controllers_)
        if (!c->positions_trusted())
            throw Error(
                fmt::format("{}: positions are not trusted after a connect, reset or "
                            "alarm: home first (btf rig home), or pass --trust-position",
                            c->config().name));
    AxisPositions from = known_ ? *known_ : position();
    // Start every board first, then wait: boards move at the same time.
    std::vector<double> expected(controllers_.size(), -1);
    for (size_t b = 0; b < controllers_.size(); ++b) {
        std::map<char, double> targets;
        std::vector<double> delta;
        std::vector<AxisDynamics> dyn;
        for (Axis a : kAllAxes) {
            if (board_of_[size_t(a)] != b) continue;
            targets[rig_.axis(a).letter] = target[a];
            delta.push_back(target[a] - from[a]);
            dyn.push_back(rig_.axis(a).dynamics());
        }
        bool moves = false;
        for (double d : delta) moves |= std::abs(d) > 1e-9;
        if (!moves) continue;
        expected[b] = coordinated_move_time(delta, dyn);
        try {
            controllers_[b]->start_move(targets);
        } catch (...) {
            halt_others(b);
            throw;
        }
    }
    known_.reset();  // unknown until every board confirms
    for (size_t b = 0; b < controllers_.size(); ++b) {
        if (expected[b] < 0) continue;
        try {
            controllers_[b]->wait_motion(expected[b]);
        } catch (...) {
            halt_others(b);
            throw;
        }
    }
    known_ = target;
}

void RigDriver::halt_others(size_t failed) noexcept {
    for (size_t b = 0; b < controllers_.size(); ++b)
        if (b != failed && controllers_[b]->state() == ControllerState::Run)
            controllers_[b]->halt();
}

std::string RigDriver::halt() noexcept {
    std::string out;
    for (auto& c : controllers_)
        out += (out.empty() ? "" : "; ") + c->config().name + ": " + c->halt();
    known_.reset();
    return out;
}

void RigDriver::set_operator(const OperatorHooks& hooks) {
    for (auto& c : controllers_) c->set_operator(hooks);
}

void RigDriver::trigger() {
    for (auto& c : controllers_)
        if (c->config().trigger != TriggerKind::None) c->trigger();
}

void RigDriver::feed_hold() {
    for (auto& c : controllers_) c->feed_hold();
}

void RigDriver::resume() {
    for (auto& c : controllers_) c->resume();
}

void RigDriver::soft_reset() {
    for (auto& c : controllers_) c->soft_reset();
    known_.reset();
}

}  // namespace btf
