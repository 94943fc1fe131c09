// SvgDocument: SVG text written one element at a time, attribute values and text escaped,
// numbers in one format. The one place btfkit writes SVG (plan plots, report charts).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace btf {

/// Escapes &, <, >, " and ' for XML/HTML text and attribute values.
std::string xml_escape(std::string_view text);

/// A number as SVG writes it: at most two decimals, no trailing zeros ("12", "0.5", "-3.25").
std::string svg_number(double value);

/// One attribute: its name and its value, text (escaped when written) or a number.
struct SvgAttribute {
    SvgAttribute(std::string name, std::string value);
    SvgAttribute(std::string name, const char* value);
    SvgAttribute(std::string name, double value);
    SvgAttribute(std::string name, int value);
    std::string name, value;
};
using SvgAttributes = std::vector<SvgAttribute>;

class SvgDocument {
  public:
    /// An <svg> of width × height user units (its viewBox the same), with `root` attributes
    /// added (e.g. font-family).
    SvgDocument(double width, double height, const SvgAttributes& root = {});

    /// An empty element: <name a="v" .../>.
    SvgDocument& element(std::string_view name, const SvgAttributes& attributes);
    /// An element holding text: <name ...>text</name>.
    SvgDocument& text_element(std::string_view name, const SvgAttributes& attributes,
                              std::string_view text);
    /// Opens a container (<g>, <clipPath>) that close() ends.
    SvgDocument& open(std::string_view name, const SvgAttributes& attributes);
    SvgDocument& close();

    /// The document text, containers still open closed.
    std::string str() const;

  private:
    void start_tag(std::string_view name, const SvgAttributes& attributes);
    std::string text_;
    std::vector<std::string> open_;
};

}  // namespace btf
