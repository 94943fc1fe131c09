#include "rig/grbl_protocol.h"

#include <charconv>
#include <cstdlib>

namespace btf {

namespace {

std::optional<double> to_double(std::string_view s) {
    if (s.empty()) return std::nullopt;
    std::string tmp(s);
    char* end = nullptr;
    double v = std::strtod(tmp.c_str(), &end);
    if (end != tmp.c_str() + tmp.size()) return std::nullopt;
    return v;
}

std::optional<long> to_long(std::string_view s) {
    long v = 0;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || p != s.data() + s.size() || s.empty()) return std::nullopt;
    return v;
}

std::vector<std::string_view> split(std::string_view s, char sep) {
    std::vector<std::string_view> out;
    size_t start = 0;
    for (;;) {
        size_t pos = s.find(sep, start);
        out.push_back(s.substr(start, pos == std::string_view::npos ? pos : pos - start));
        if (pos == std::string_view::npos) return out;
        start = pos + 1;
    }
}

std::optional<std::vector<double>> to_doubles(std::string_view s) {
    std::vector<double> v;
    for (auto part : split(s, ',')) {
        auto d = to_double(part);
        if (!d) return std::nullopt;
        v.push_back(*d);
    }
    return v;
}

std::optional<int> code_after(std::string_view line, std::string_view prefix) {
    if (!line.starts_with(prefix)) return std::nullopt;
    auto v = to_long(line.substr(prefix.size()));
    if (!v || *v < 0 || *v > 100000) return std::nullopt;
    return static_cast<int>(*v);
}

struct StateName {
    std::string_view name;
    GrblState state;
};
constexpr StateName kStates[] = {
    {"Idle", GrblState::Idle},   {"Run", GrblState::Run},     {"Hold", GrblState::Hold},
    {"Jog", GrblState::Jog},     {"Alarm", GrblState::Alarm}, {"Door", GrblState::Door},
    {"Check", GrblState::Check}, {"Home", GrblState::Home},   {"Sleep", GrblState::Sleep},
    {"Tool", GrblState::Tool},
};

}  // namespace

std::string_view grbl_state_name(GrblState s) {
    for (const auto& n : kStates)
        if (n.state == s) return n.name;
    return "Unknown";
}

std::optional<double> GrblSetting::number_value() const {
    return to_double(value);
}

bool parse_ok(std::string_view line) {
    return line == "ok";
}

std::optional<int> parse_error(std::string_view line) {
    return code_after(line, "error:");
}

std::optional<int> parse_alarm(std::string_view line) {
    return code_after(line, "ALARM:");
}

std::optional<GrblStatus> parse_status_report(std::string_view line) {
    if (line.size() < 3 || line.front() != '<' || line.back() != '>') return std::nullopt;
    auto fields = split(line.substr(1, line.size() - 2), '|');
    GrblStatus st;
    // The state, with an optional ":substate" (Hold:0, Door:1).
    std::string_view state = fields[0], sub;
    if (auto colon = state.find(':'); colon != std::string_view::npos) {
        sub = state.substr(colon + 1);
        state = state.substr(0, colon);
    }
    for (const auto& n : kStates)
        if (n.name == state) st.state = n.state;
    if (st.state == GrblState::Unknown) return std::nullopt;
    if (!sub.empty()) {
        auto v = to_long(sub);
        if (!v || *v < 0 || *v > 1000) return std::nullopt;
        st.substate = static_cast<int>(*v);
    }
    for (size_t i = 1; i < fields.size(); ++i) {
        auto f = fields[i];
        auto colon = f.find(':');
        if (colon == std::string_view::npos || colon == 0) return std::nullopt;
        std::string_view key = f.substr(0, colon), value = f.substr(colon + 1);
        auto numbers = [&](std::vector<double>& out, size_t min_count) {
            auto v = to_doubles(value);
            if (!v || v->size() < min_count) return false;
            out = *v;
            return true;
        };
        // Counts (buffer room, override percentages): small non-negative integers, or
        // the report is not GRBL's (and no conversion to int overflows).
        auto counts = [&](std::vector<int>& out, size_t count) {
            auto v = to_doubles(value);
            if (!v || v->size() < count) return false;
            out.clear();
            for (double d : *v) {
                if (!(d >= 0 && d <= 1e6)) return false;
                out.push_back(static_cast<int>(d));
            }
            return true;
        };
        std::vector<double> tmp;
        std::vector<int> ints;
        if (key == "MPos") {
            if (!numbers(st.mpos, 1)) return std::nullopt;
        } else if (key == "WPos") {
            if (!numbers(st.wpos, 1)) return std::nullopt;
        } else if (key == "WCO") {
            if (!numbers(st.wco, 1)) return std::nullopt;
        } else if (key == "FS") {
            if (!numbers(tmp, 2)) return std::nullopt;
            st.feed = tmp[0];
            st.spindle = tmp[1];
        } else if (key == "F") {
            if (!numbers(tmp, 1)) return std::nullopt;
            st.feed = tmp[0];
        } else if (key == "Bf") {
            if (!counts(ints, 2)) return std::nullopt;
            st.planner_free = ints[0];
            st.rx_free = ints[1];
        } else if (key == "Ln") {
            auto v = to_long(value);
            if (!v) return std::nullopt;
            st.line_number = *v;
        } else if (key == "Pn") {
            st.pins = std::string(value);
        } else if (key == "Ov") {
            if (!counts(ints, 3)) return std::nullopt;
            st.overrides = ints;
        } else if (key == "A") {
            st.accessories = std::string(value);
            st.has_accessories = true;
        } else {
            st.extra[std::string(key)] = std::string(value);
        }
    }
    if (st.mpos.empty() && st.wpos.empty()) return std::nullopt;  // GRBL always sends one
    return st;
}

std::optional<GrblFeedback> parse_feedback(std::string_view line) {
    if (line.size() < 3 || line.front() != '[' || line.back() != ']') return std::nullopt;
    auto body = line.substr(1, line.size() - 2);
    auto colon = body.find(':');
    if (colon == std::string_view::npos || colon == 0) return std::nullopt;
    return GrblFeedback{std::string(body.substr(0, colon)), std::string(body.substr(colon + 1))};
}

std::optional<GrblSetting> parse_setting(std::string_view line) {
    if (line.size() < 4 || line[0] != '$') return std::nullopt;
    auto eq = line.find('=');
    if (eq == std::string_view::npos) return std::nullopt;
    auto n = to_long(line.substr(1, eq - 1));
    if (!n || *n < 0) return std::nullopt;
    auto value = line.substr(eq + 1);
    // Some firmwares append a description in parentheses: "$0=10 (step pulse, usec)".
    if (auto paren = value.find(" ("); paren != std::string_view::npos)
        value = value.substr(0, paren);
    return GrblSetting{static_cast<int>(*n), std::string(value)};
}

std::optional<GrblBanner> parse_banner(std::string_view line) {
    // "Grbl 1.1h ['$' for help]" / "GrblHAL 1.1f ['$' or '$HELP' for help]"
    for (std::string_view fw : {"GrblHAL ", "Grbl "}) {
        if (!line.starts_with(fw)) continue;
        auto rest = line.substr(fw.size());
        auto space = rest.find(' ');
        auto version = rest.substr(0, space);
        if (version.empty() || version[0] < '0' || version[0] > '9') return std::nullopt;
        if (rest.find("for help]") == std::string_view::npos) return std::nullopt;
        return GrblBanner{std::string(fw.substr(0, fw.size() - 1)), std::string(version)};
    }
    return std::nullopt;
}

GrblLine parse_grbl_line(std::string_view line) {
    GrblLine l;
    l.text = std::string(line);
    if (line.empty()) {
        l.kind = GrblLineKind::Empty;
    } else if (parse_ok(line)) {
        l.kind = GrblLineKind::Ok;
    } else if (auto e = parse_error(line)) {
        l.kind = GrblLineKind::Error;
        l.code = *e;
    } else if (auto a = parse_alarm(line)) {
        l.kind = GrblLineKind::Alarm;
        l.code = *a;
    } else if (auto s = parse_status_report(line)) {
        l.kind = GrblLineKind::Status;
        l.status = std::move(*s);
    } else if (auto f = parse_feedback(line)) {
        l.kind = GrblLineKind::Feedback;
        l.feedback = std::move(*f);
    } else if (auto st = parse_setting(line)) {
        l.kind = GrblLineKind::Setting;
        l.setting = std::move(*st);
    } else if (auto b = parse_banner(line)) {
        l.kind = GrblLineKind::Banner;
        l.banner = std::move(*b);
    }
    return l;
}

std::optional<GrblBuildOptions> parse_build_options(std::string_view body) {
    auto parts = split(body, ',');
    GrblBuildOptions o;
    o.codes = std::string(parts[0]);
    if (parts.size() >= 2) {
        auto v = to_long(parts[1]);
        if (!v) return std::nullopt;
        o.planner_blocks = static_cast<int>(*v);
    }
    if (parts.size() >= 3) {
        auto v = to_long(parts[2]);
        if (!v) return std::nullopt;
        o.rx_buffer_bytes = static_cast<int>(*v);
    }
    return o;
}

}  // namespace btf
