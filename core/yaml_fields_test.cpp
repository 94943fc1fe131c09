#include "core/yaml_fields.h"

#include <catch2/catch.hpp>

using namespace btf;

TEST_CASE(
    "YamlMap: reads typed keys and reports unknown, missing and mistyped ones with file:line") {
    YAML::Node n = load_yaml_string("a: 1.5\nb: hello\nc: [1, 2]\n", "t.yaml");
    {
        YamlMap m(n, "t.yaml", "");
        CHECK(m.required<double>("a") == 1.5);
        CHECK(m.required<std::string>("b") == "hello");
        CHECK_THROWS_WITH(m.finish(), "t.yaml:3: unknown key 'c'");
    }
    {
        YamlMap m(n, "t.yaml", "top");
        CHECK_THROWS_WITH(m.required<double>("zz"),
                          Catch::Contains("key 'top.zz': missing required key"));
        CHECK_THROWS_WITH(m.required<double>("b"),
                          "t.yaml:2: key 'top.b': expected a number, got 'hello'");
        CHECK_THROWS_WITH(m.required<double>("c"),
                          Catch::Contains("expected a number, got a list"));
        CHECK(m.optional<int>("missing", 4) == 4);
    }
}

TEST_CASE("load_yaml_string: syntax errors carry the line") {
    CHECK_THROWS_WITH(load_yaml_string("a: 1\nb: [1, 2\n", "bad.yaml"),
                      Catch::StartsWith("bad.yaml:"));
}

TEST_CASE("YamlMap: a key given twice names both lines at any depth") {
    CHECK_THROWS_WITH(YamlMap(load_yaml_string("a: 1\nb: 2\na: 3\n", "t.yaml"), "t.yaml", ""),
                      "t.yaml:3: key 'a' given twice (first at line 1)");
    YAML::Node n = load_yaml_string("top:\n  x: 1\n  y: 2\n  x: 1\n", "t.yaml");
    YamlMap doc(n, "t.yaml", "");
    CHECK_THROWS_WITH(doc.map("top"), "t.yaml:4: key 'top.x' given twice (first at line 2)");
}

TEST_CASE("YamlMap: keys that are lists or mappings are input errors and not bad conversions") {
    CHECK_THROWS_WITH(YamlMap(load_yaml_string("[a, b]: 1\n", "t.yaml"), "t.yaml", ""),
                      "t.yaml:1: a key of 'document' is a list, not a plain name");
    CHECK_THROWS_WITH(YamlMap(load_yaml_string("? {a: 1}\n: 2\n", "t.yaml"), "t.yaml", "top"),
                      "t.yaml:1: a key of 'top' is a mapping, not a plain name");
}

TEST_CASE("YamlMap: number and integer check their range and name the key") {
    YamlMap m(load_yaml_string("a: 1e300\nb: 5\nc: .nan\n", "t.yaml"), "t.yaml", "");
    CHECK_THROWS_WITH(m.number("a", 0, 10), "t.yaml:1: key 'a': 1e+300 is outside [0, 10]");
    CHECK(m.integer("b", 1, 5) == 5);
    CHECK_THROWS_WITH(m.integer("b", 1, 4), "t.yaml:2: key 'b': 5 is outside [1, 4]");
    CHECK_THROWS_WITH(m.number("c", 0, 1), Catch::Contains("expected a finite number"));
    CHECK(m.number_or("zz", 7, 0, 1) == 7);
    CHECK(m.integer_or("zz", 9, 0, 1) == 9);
}

TEST_CASE("yaml_as<std::string>: text must be valid UTF-8 without NUL bytes") {
    YamlMap m(
        load_yaml_string("a: \"caf\\xe9\"\nb: \"tab\\there\"\nc: \"x\\0\"\nd: grün\n", "t.yaml"),
        "t.yaml", "");
    CHECK(m.required<std::string>("a") == "café");
    CHECK(m.required<std::string>("b") == "tab\there");
    CHECK_THROWS_WITH(m.required<std::string>("c"), Catch::Contains("not text"));
    CHECK(m.required<std::string>("d") == "grün");
    const std::string raw = std::string("e: x") + char(0xd3) + char(0xd3) + "y\n";
    YamlMap r(load_yaml_string(raw, "r.yaml"), "r.yaml", "");
    CHECK_THROWS_WITH(r.required<std::string>("e"),
                      "r.yaml:1: key 'e': not text (invalid UTF-8 or a NUL byte)");
}
