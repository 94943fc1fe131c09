// SVG text for plots and charts.
#include "core/svg.h"

#include <fmt/format.h>

#include <cmath>

namespace btf {

std::string xml_escape(std::string_view text) {
    std::string out;
    out.reserve(text.size());
    for (char c : text) {
        switch (c) {
            case '&':
                out += "&amp;";
                break;
            case '<':
                out += "&lt;";
                break;
            case '>':
                out += "&gt;";
                break;
            case '"':
                out += "&quot;";
                break;
            case '\'':
                out += "&#39;";
                break;
            default:
                out += c;
        }
    }
    return out;
}

std::string svg_number(double value) {
    std::string s = fmt::format("{:.2f}", value);
    s.erase(s.find_last_not_of('0') + 1);
    if (s.back() == '.') s.pop_back();
    return s == "-0" ? "0" : s;
}

SvgAttribute::SvgAttribute(std::string n, std::string v)
    : name(std::move(n)), value(std::move(v)) {}
SvgAttribute::SvgAttribute(std::string n, const char* v) : name(std::move(n)), value(v) {}
SvgAttribute::SvgAttribute(std::string n, double v) : name(std::move(n)), value(svg_number(v)) {}
SvgAttribute::SvgAttribute(std::string n, int v) : name(std::move(n)), value(std::to_string(v)) {}

SvgDocument::SvgDocument(double width, double height, const SvgAttributes& root) {
    SvgAttributes a{{"xmlns", "http://www.w3.org/2000/svg"},
                    {"width", width},
                    {"height", height},
                    {"viewBox", fmt::format("0 0 {} {}", svg_number(width), svg_number(height))}};
    a.insert(a.end(), root.begin(), root.end());
    open("svg", a);
}

void SvgDocument::start_tag(std::string_view name, const SvgAttributes& attributes) {
    text_ += '<';
    text_ += name;
    for (const SvgAttribute& a : attributes)
        text_ += fmt::format(" {}=\"{}\"", a.name, xml_escape(a.value));
}

SvgDocument& SvgDocument::element(std::string_view name, const SvgAttributes& attributes) {
    start_tag(name, attributes);
    text_ += "/>\n";
    return *this;
}

SvgDocument& SvgDocument::text_element(std::string_view name, const SvgAttributes& attributes,
                                       std::string_view text) {
    start_tag(name, attributes);
    text_ += fmt::format(">{}</{}>\n", xml_escape(text), name);
    return *this;
}

SvgDocument& SvgDocument::open(std::string_view name, const SvgAttributes& attributes) {
    start_tag(name, attributes);
    text_ += ">\n";
    open_.emplace_back(name);
    return *this;
}

SvgDocument& SvgDocument::close() {
    if (open_.size() > 1) {  // the root closes only in str()
        text_ += fmt::format("</{}>\n", open_.back());
        open_.pop_back();
    }
    return *this;
}

std::string SvgDocument::str() const {
    std::string s = text_;
    for (auto it = open_.rbegin(); it != open_.rend(); ++it) s += fmt::format("</{}>\n", *it);
    return s;
}

}  // namespace btf
