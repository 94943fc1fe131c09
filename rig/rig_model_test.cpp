#include "rig/rig_model.h"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/yaml_fields.h"

using namespace btf;

namespace {

std::string edit(std::string text, const std::string& from, const std::string& to) {
    auto pos = text.find(from);
    if (pos == std::string::npos) throw std::logic_error("test edit: no '" + from + "'");
    text.replace(pos, from.size(), to);
    return text;
}

// A valid rig file (arm4 with the light axes on a second controller, so letters repeat
// across controllers); the error cases below each change one thing in it.
const std::string kGood =
    edit(edit(edit(std::string(builtin_rig_yaml("arm4")), "name: arm4", "name: test-rig"),
              "controller: main, letter: Z", "controller: lights, letter: X"),
         "controller: main, letter: A", "controller: lights, letter: Y") +
    "  lights: {address: \"tcp:localhost:2300\"}\n";

RigModel parse(const std::string& text) {
    return rig_from_yaml(load_yaml_string(text, "r.yaml"), "r.yaml", "");
}

}  // namespace

TEST_CASE("arm4 is built in with the documented axes and timing") {
    RigModel r = load_rig("arm4");
    CHECK(r.name == "arm4");
    CHECK(r.kinematics == "arm4");
    CHECK(r.min_separation_deg == 6);
    CHECK(r.settle_s == 0.25);
    CHECK(r.exposure_s == 0.1);
    CHECK(r.capture_s() == Approx(0.35));
    CHECK(r.axis(Axis::Turntable).min_deg == -360);
    CHECK(r.axis(Axis::Turntable).max_deg == 360);
    CHECK(r.axis(Axis::Turntable).dynamics().max_rate == Approx(60));
    CHECK(r.axis(Axis::Turntable).dynamics().accel == 90);
    CHECK(r.axis(Axis::CameraTilt).max_deg == 80);
    CHECK(r.axis(Axis::CameraTilt).dynamics().max_rate == Approx(20));
    CHECK(r.axis(Axis::LightAzimuth).max_rate_deg_per_min == 2400);
    CHECK(r.axis(Axis::LightAzimuth).accel_deg_per_s2 == 60);
    CHECK(r.axis(Axis::LightTilt).max_deg == 85);
    CHECK(r.axis(Axis::LightTilt).letter == 'A');
    REQUIRE(r.controllers.size() == 1);
    CHECK(r.controllers[0].name == "main");
    CHECK(r.controllers[0].address == "/dev/ttyUSB0");
    CHECK(r.controllers[0].trigger == TriggerKind::Coolant);
    CHECK(r.controllers[0].trigger_pulse_s == 0.05);
    CHECK(axis_name(Axis::LightAzimuth) == "light_azimuth");
    CHECK(axis_from_name("camera_tilt") == Axis::CameraTilt);
    CHECK_FALSE(axis_from_name("tilt").has_value());
}

TEST_CASE("rig files parse, default optional controller keys, and round-trip through YAML text") {
    RigModel r = parse(kGood);
    CHECK(r.name == "test-rig");
    REQUIRE(r.controllers.size() == 2);
    CHECK(r.controller("lights")->address == "tcp:localhost:2300");
    CHECK(r.controller("lights")->baud == 115200);
    CHECK(r.controller("lights")->trigger == TriggerKind::None);
    CHECK(r.controller("nope") == nullptr);
    CHECK(r.axis(Axis::LightAzimuth).controller == "lights");

    RigModel back = parse(rig_to_yaml(r));
    CHECK(rig_to_yaml(back) == rig_to_yaml(r));
    CHECK(back.axis(Axis::LightTilt).max_deg == 85);
    CHECK(back.controller("main")->trigger_pulse_s == 0.05);

    // Indented output nests under a key and reads back with that key prefix.
    YAML::Node doc = load_yaml_string("rig:\n" + rig_to_yaml(r, "  "), "s.yaml");
    CHECK(rig_to_yaml(rig_from_yaml(doc["rig"], "s.yaml", "rig")) == rig_to_yaml(r));

    auto path = std::filesystem::temp_directory_path() / "btf_rig_model_test.yaml";
    std::ofstream(path) << kGood;
    CHECK(load_rig(path.string()).name == "test-rig");
    std::filesystem::remove(path);
}

TEST_CASE("rig file errors: one line with file:line and the key") {
    auto fails = [](const std::string& text) {
        try {
            parse(text);
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        FAIL("no error");
        return std::string();
    };
    // unknown key
    CHECK(fails(kGood + "colour: red\n") == "r.yaml:15: unknown key 'colour'");
    CHECK(fails(edit(kGood, "home: min, controller: main, letter: Y",
                     "home: min, hom: 1, controller: main, letter: Y")) ==
          "r.yaml:9: unknown key 'axes.camera_tilt.hom'");
    CHECK(fails(edit(kGood, "  light_tilt: ", "  tilt: {}\n  light_tilt: ")) ==
          "r.yaml:11: unknown key 'axes.tilt'");
    // missing key
    CHECK(fails(edit(kGood, "settle_s: 0.25\n", "")) ==
          "r.yaml:1: key 'settle_s': missing required key");
    CHECK(fails(edit(kGood, "min: 0, max: 85, ", "min: 0, ")) ==
          "r.yaml:11: key 'axes.light_tilt.max': missing required key");
    CHECK(fails(edit(kGood, "  camera_tilt: ", "  camera_tiltx: ")) ==
          "r.yaml:8: key 'axes.camera_tilt': missing required key");
    // wrong type
    CHECK(fails(edit(kGood, "exposure_s: 0.1", "exposure_s: fast")) ==
          "r.yaml:6: key 'exposure_s': expected a number, got 'fast'");
    CHECK(fails(edit(kGood, "max: 360, max_rate", "max: [360], max_rate")) ==
          "r.yaml:8: key 'axes.turntable.max': expected a number, got a list");
    CHECK(fails(edit(kGood, "baud: 115200", "baud: 9600.5")) ==
          "r.yaml:13: key 'controllers.main.baud': expected an integer, got '9600.5'");
    // min >= max
    CHECK(fails(edit(kGood, "min: -360, max: 360", "min: 360, max: -360")) ==
          "r.yaml:8: key 'axes.turntable.max': max (-360) must be greater than min (360)");
    CHECK(fails(edit(kGood, "min: 0, max: 80", "min: 80, max: 80")) ==
          "r.yaml:9: key 'axes.camera_tilt.max': max (80) must be greater than min (80)");
    // non-positive rate and acceleration
    CHECK(fails(edit(kGood, "max_rate_deg_per_min: 2400", "max_rate_deg_per_min: 0")) ==
          "r.yaml:10: key 'axes.light_azimuth.max_rate_deg_per_min': 0 is outside [1, 1e+06]");
    CHECK(fails(edit(kGood, "accel_deg_per_s2: 90", "accel_deg_per_s2: -5")) ==
          "r.yaml:8: key 'axes.turntable.accel_deg_per_s2': -5 is outside [0.01, 1e+06]");
    // home outside the limits
    CHECK(fails(edit(kGood, "max: 85, max_rate_deg_per_min: 1200, accel_deg_per_s2: 40, home: min",
                     "max: 85, max_rate_deg_per_min: 1200, accel_deg_per_s2: 40, home: 90")) ==
          "r.yaml:11: key 'axes.light_tilt.home': 90 is outside [0, 85] (or give min or max)");
    // unknown controller
    CHECK(fails(edit(kGood, "controller: lights, letter: Y", "controller: light, letter: Y")) ==
          "r.yaml:11: key 'axes.light_tilt.controller': 'light' is not a controller (known: main, "
          "lights)");
    // duplicate letter on one controller (X on two controllers is fine, see kGood)
    CHECK(fails(edit(kGood, "controller: main, letter: Y", "controller: main, letter: X")) ==
          "r.yaml:9: key 'axes.camera_tilt.letter': letter X is used twice on controller 'main'");
    CHECK(fails(edit(kGood, "letter: Y, steps_per_deg: 80}\n  light_azimuth",
                     "letter: Q, steps_per_deg: 80}\n  light_azimuth")) ==
          "r.yaml:9: key 'axes.camera_tilt.letter': 'Q' is not one of X Y Z A B C");
    // bad trigger mode
    CHECK(fails(edit(kGood, "trigger: coolant", "trigger: flash")) ==
          "r.yaml:13: key 'controllers.main.trigger': 'flash' is not one of none, coolant, aux");
    CHECK(fails(edit(kGood, "kinematics: arm4", "kinematics: delta")) ==
          "r.yaml:2: key 'kinematics': 'delta' is not a known kinematics (known: arm4)");
    CHECK(fails(edit(kGood, "min_separation_deg: 6", "min_separation_deg: -1")) ==
          "r.yaml:4: key 'min_separation_deg': -1 is outside [0, 180]");
    CHECK(fails(edit(kGood, "steps_per_deg: 80}\n  camera", "steps_per_deg: 0}\n  camera")) ==
          "r.yaml:8: key 'axes.turntable.steps_per_deg': 0 must be positive");

    CHECK_THROWS_WITH(
        load_rig("/nonexistent/rig.yaml"),
        "rig '/nonexistent/rig.yaml': neither a built-in rig (arm4) nor a readable file");
}

TEST_CASE("the commented rig (btf rig show) reads back to an equal rig") {
    for (const RigModel& r : {load_rig("arm4"), parse(kGood)}) {
        std::string text = rig_to_commented_yaml(r);
        INFO(text);
        CHECK(parse(text) == r);
        // Every key line explains itself.
        size_t start = 0;
        while (start < text.size()) {
            size_t end = text.find('\n', start);
            std::string line = text.substr(start, end - start);
            start = end + 1;
            if (!line.empty()) CHECK(line.find('#') != std::string::npos);
        }
    }
    RigModel aux = parse(kGood);
    aux.controllers[1].trigger = TriggerKind::Aux;
    aux.controllers[1].trigger_pin = 3;
    aux.name = "a # tricky: name";
    CHECK(parse(rig_to_commented_yaml(aux)) == aux);
    CHECK_THAT(rig_to_commented_yaml(aux), Catch::Contains("trigger: aux"));
}
