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
