#include "rig/grbl_fault.h"

#include <fmt/format.h>

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <string_view>

#include "core/error.h"

namespace btf {

namespace {

std::string trim(std::string s) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.erase(0, 1);
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
    return s;
}

/// The `sep`-separated, trimmed parts of `text`; a separator at the end adds no part.
std::vector<std::string> split_trimmed(const std::string& text, char sep) {
    std::vector<std::string> parts;
    size_t start = 0;
    while (start < text.size()) {
        size_t end = text.find(sep, start);
        parts.push_back(trim(text.substr(start, end == std::string::npos ? end : end - start)));
        start = end == std::string::npos ? text.size() : end + 1;
    }
    return parts;
}

/// Parses one "KIND[:key=value,...]" item.
class FaultItemParser {
  public:
    explicit FaultItemParser(std::string item) : item_(std::move(item)) {}

    GrblFault parse() {
        std::string kind = item_.substr(0, item_.find(':'));
        set_kind(kind);
        std::string args = item_.size() > kind.size() ? item_.substr(kind.size() + 1) : "";
        for (const std::string& kv : split_trimmed(args, ',')) set_key(kv);
        if (f_.line == 0 && f_.match.empty()) fail("needs line=N or match=TEXT");
        if (f_.kind == GrblFault::Kind::LoseSteps && f_.deg == 0) fail("needs deg=D (non-zero)");
        return f_;
    }

  private:
    [[noreturn]] void fail(const std::string& what) const {
        throw InputError("fault", fmt::format("'{}': {}", item_, what));
    }

    void set_kind(const std::string& kind) {
        using K = GrblFault::Kind;
        if (kind == "drop") {
            f_.kind = K::Drop;
        } else if (kind == "error") {
            f_.kind = K::Error;
            f_.code = wire_code(GrblError::GcodeUnsupportedCommand);
        } else if (kind == "alarm") {
            f_.kind = K::Alarm;
            f_.code = wire_code(GrblAlarm::HardLimit);
        } else if (kind == "garbage") {
            f_.kind = K::Garbage;
        } else if (kind == "stall") {
            f_.kind = K::Stall;
            f_.seconds = 3600;
        } else if (kind == "lose-steps") {
            f_.kind = K::LoseSteps;
        } else {
            fail("unknown fault kind '" + kind +
                 "' (expected drop, error, alarm, garbage, stall or lose-steps)");
        }
    }

    double number(const std::string& key, const std::string& value) const {
        char* end = nullptr;
        double num = std::strtod(value.c_str(), &end);
        if (value.empty() || *end != '\0' || !std::isfinite(num))
            fail("key '" + key + "' needs a number, got '" + value + "'");
        return num;
    }

    void set_key(const std::string& kv) {
        auto eq = kv.find('=');
        if (eq == std::string::npos) fail("expected key=value, got '" + kv + "'");
        std::string key = kv.substr(0, eq), value = kv.substr(eq + 1);
        if (key == "match") {
            f_.match = value;
        } else if (key == "line" || key == "nth" || key == "code") {
            // Bounded before the conversion: a double beyond int's range does not convert.
            constexpr double kMaxCount = 1e9;
            double num = number(key, value);
            if (num < 1 || num > kMaxCount || num != std::floor(num))
                fail(fmt::format("'{}' must be a whole number in [1, {:g}]", key, kMaxCount));
            (key == "line" ? f_.line : key == "nth" ? f_.nth : f_.code) = static_cast<int>(num);
        } else if (key == "seconds") {
            f_.seconds = number(key, value);
            if (!(f_.seconds > 0 && f_.seconds <= 86400)) fail("'seconds' must be in (0, 86400]");
        } else if (key == "deg") {
            f_.deg = number(key, value);
            if (!(std::abs(f_.deg) <= 720)) fail("'deg' must be in [-720, 720]");
        } else if (key == "axis") {
            if (value.size() != 1 ||
                std::string_view("XYZABC").find(value[0]) == std::string_view::npos)
                fail("'axis' must be one of X Y Z A B C");
            f_.axis = value[0];
        } else {
            fail("unknown key '" + key + "' (line, match, nth, code, seconds, axis, deg)");
        }
    }

    std::string item_;
    GrblFault f_;
};

}  // namespace

std::vector<GrblFault> parse_fault_spec(const std::string& spec) {
    std::vector<GrblFault> faults;
    for (const std::string& item : split_trimmed(spec, ';'))
        if (!item.empty()) faults.push_back(FaultItemParser(item).parse());
    return faults;
}

FaultSchedule::FaultSchedule(std::vector<GrblFault> faults)
    : faults_(std::move(faults)), match_counts_(faults_.size(), 0) {}

std::vector<GrblFault> FaultSchedule::triggered(long line_number, const std::string& text) {
    std::vector<GrblFault> hit;
    for (size_t i = 0; i < faults_.size(); ++i) {
        const GrblFault& f = faults_[i];
        bool match = f.line
                         ? f.line == line_number
                         : text.find(f.match) != std::string::npos && ++match_counts_[i] == f.nth;
        if (match) hit.push_back(f);
    }
    return hit;
}

}  // namespace btf
