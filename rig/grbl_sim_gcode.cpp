#include "rig/grbl_sim_gcode.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <set>

namespace btf {

namespace {

constexpr std::string_view kAxisOrder = "XYZABC";

bool number_char(char c) {
    return std::isdigit(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '+';
}

void set_g_word(SimGcodeBlock& b, double v) {
    if (v == 0 || v == 1) {
        if (b.motion >= 0) b.error = GrblError::GcodeModalGroupViolation;
        b.motion = static_cast<int>(v);
    } else if (v == 4) {
        b.g4 = true;
    } else if (v == 53) {
        b.g53 = true;
    } else if (v == 90 || v == 91) {
        if (b.distance >= 0) b.error = GrblError::GcodeModalGroupViolation;
        b.distance = static_cast<int>(v);
    } else if (v == 17 || v == 21 || v == 54 || v == 94) {
        // Plane, units, work coordinates and feed mode are GRBL's defaults: accepted.
    } else {
        b.error = GrblError::GcodeUnsupportedCommand;
    }
}

void set_m_word(SimGcodeBlock& b, double v) {
    if (v == 7 || v == 8 || v == 9)
        b.coolant = static_cast<int>(v);
    else if (v >= 62 && v <= 65 && v == std::floor(v))
        b.aux = static_cast<int>(v);
    else
        b.error = GrblError::GcodeUnsupportedCommand;
}

void set_word(SimGcodeBlock& b, char letter, double v, std::string_view letters) {
    auto axis = letters.find(letter);
    if (letter == 'G')
        set_g_word(b, v);
    else if (letter == 'M')
        set_m_word(b, v);
    else if (letter == 'F')
        b.f = v;
    else if (letter == 'P')
        b.p = v;
    else if (letter == 'N')
        return;
    else if (axis != std::string_view::npos && kAxisOrder.find(letter) != std::string_view::npos)
        b.axes[axis] = v;
    else
        b.error = GrblError::GcodeUnsupportedCommand;
}

/// The checks GRBL makes once the whole block is read.
void check_block(SimGcodeBlock& b) {
    if (b.error) return;
    if ((b.g4 || b.aux >= 0) && !b.p)
        b.error = GrblError::GcodeValueWordMissing;
    else if ((b.f && *b.f < 0) || (b.p && *b.p < 0))
        b.error = GrblError::NegativeValue;
}

}  // namespace

std::string normalize_gcode_line(const std::string& raw) {
    std::string s;
    bool comment = false;
    for (char c : raw) {
        if (c == '(')
            comment = true;
        else if (c == ')')
            comment = false;
        else if (c == ';')
            break;
        else if (!comment && !std::isspace(static_cast<unsigned char>(c)))
            s += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    }
    return s;
}

SimGcodeBlock parse_sim_gcode(const std::string& s, std::string_view letters) {
    SimGcodeBlock b;
    std::set<char> seen;
    size_t i = 0;
    while (i < s.size() && !b.error) {
        char letter = s[i++];
        if (!std::isalpha(static_cast<unsigned char>(letter))) {
            b.error = GrblError::ExpectedCommandLetter;
            break;
        }
        size_t j = i;
        while (j < s.size() && number_char(s[j])) ++j;
        char* end = nullptr;
        std::string num = s.substr(i, j - i);
        double v = std::strtod(num.c_str(), &end);
        if (num.empty() || *end != '\0') {
            b.error = GrblError::BadNumberFormat;
            break;
        }
        i = j;
        if (letter != 'G' && letter != 'M' && !seen.insert(letter).second) {
            b.error = GrblError::GcodeWordRepeated;
            break;
        }
        set_word(b, letter, v, letters);
    }
    check_block(b);
    return b;
}

}  // namespace btf
