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

void set_g_word(SimGcodeBlock& b, double v, bool& other_command) {
    auto modal = [&](int& field) {
        if (field >= 0) b.error = GrblError::GcodeModalGroupViolation;
        field = static_cast<int>(v);
    };
    if (v == 0 || v == 1) {
        modal(b.motion);
    } else if (v == 4) {
        b.g4 = other_command = true;
    } else if (v == 53) {
        b.g53 = true;
    } else if (v == 90 || v == 91) {
        modal(b.distance);
    } else if (v == 20 || v == 21) {
        modal(b.units);
    } else if (v == 17 || v == 54 || v == 94) {
        // Plane, work coordinates and feed mode are GRBL's defaults: accepted.
        other_command = true;
    } else {
        b.error = GrblError::GcodeUnsupportedCommand;
    }
}

void set_m_word(SimGcodeBlock& b, double v, GrblFlavor flavor) {
    bool hal = flavor == GrblFlavor::GrblHal;
    if (v == 8 || v == 9 || (v == 7 && hal))
        b.coolant = static_cast<int>(v);
    else if (v == 3 || v == 4 || v == 5)
        b.spindle = static_cast<int>(v);
    else if (hal && v >= 62 && v <= 65 && v == std::floor(v))
        b.aux = static_cast<int>(v);
    else
        b.error = GrblError::GcodeUnsupportedCommand;
}

struct Parsed {
    SimGcodeBlock block;
    bool m_words = false;        ///< some M word
    bool other_command = false;  ///< a G word a jog may not carry (G4, G17, G54, G94)
};

Parsed parse_words(const std::string& s, std::string_view letters, GrblFlavor flavor) {
    Parsed out;
    SimGcodeBlock& b = out.block;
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
        auto axis = letters.find(letter);
        if (letter == 'G') {
            set_g_word(b, v, out.other_command);
        } else if (letter == 'M') {
            out.m_words = true;
            set_m_word(b, v, flavor);
        } else if (letter == 'F') {
            b.f = v;
        } else if (letter == 'P') {
            b.p = v;
        } else if (letter == 'S') {
            b.s = v;
        } else if (letter == 'N') {
        } else if (axis != std::string_view::npos &&
                   kAxisOrder.find(letter) != std::string_view::npos) {
            b.axes[axis] = v;
        } else {
            b.error = GrblError::GcodeUnsupportedCommand;
        }
    }
    if (!b.error && ((b.f && *b.f < 0) || (b.p && *b.p < 0) || (b.s && *b.s < 0)))
        b.error = GrblError::NegativeValue;
    return out;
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

SimGcodeBlock parse_sim_gcode(const std::string& s, std::string_view letters, GrblFlavor flavor) {
    SimGcodeBlock b = parse_words(s, letters, flavor).block;
    // The checks GRBL makes once the whole block is read.
    if (!b.error && (b.g4 || b.aux >= 0) && !b.p) b.error = GrblError::GcodeValueWordMissing;
    return b;
}

// gcode.c, jog motions: F is checked first (step 3), then the unused value words, then that
// only distance, units and G53 came with the axis words (step 4).
SimGcodeBlock parse_sim_jog(const std::string& words, std::string_view letters, GrblFlavor flavor) {
    Parsed p = parse_words(words, letters, flavor);
    SimGcodeBlock& b = p.block;
    if (b.error) return b;
    if (!b.f)
        b.error = GrblError::GcodeUndefinedFeedRate;
    else if (b.s || b.p)
        b.error = GrblError::GcodeUnusedWords;
    else if (b.motion >= 0 || p.m_words || p.other_command)
        b.error = GrblError::InvalidJogCommand;
    return b;
}

}  // namespace btf
