#include "core/capture_header.h"

#include <catch2/catch.hpp>

#include <filesystem>

#include "core/error.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {

CaptureHeader example(uint64_t seed) {
    CaptureHeader h;
    h.view_id = 12;
    h.light_id = 3;
    h.view = Direction::from_spherical(Degrees(30), Degrees(45));
    h.light = Direction::from_spherical(Degrees(60), Degrees(120));
    h.seed = seed;
    return h;
}

std::string read_error(const ImageAttributes& a) {
    try {
        read_capture_header(a, "v.exr");
    } catch (const InputError& e) {
        return e.what();
    }
    return "no error";
}

}  // namespace

TEST_CASE("capture header: an EXR round trip gives the fields back") {
    fs::path dir = fs::temp_directory_path() / "btf_core_test_capture_header";
    fs::remove_all(dir);
    fs::create_directories(dir);
    for (uint64_t seed : {uint64_t(9), uint64_t(12345678901234567ull)}) {
        ImageAttributes a{{"btf:surface", std::string("coins")}};
        add_capture_header(a, example(seed));
        write_image(dir / "c.exr", Image(2, 2, 3), a, {PixelFormat::Half, "zip"});
        ImageAttributes back;
        read_image(dir / "c.exr", &back);
        CaptureHeader h = read_capture_header(back, "c.exr");
        CHECK(h.view_id == 12);
        CHECK(h.light_id == 3);
        CHECK(h.view.theta_deg().value == Approx(30));
        CHECK(h.view.phi_deg().value == Approx(45));
        CHECK(h.light.theta_deg().value == Approx(60));
        CHECK(h.light.phi_deg().value == Approx(120));
        CHECK(h.seed == seed);
        CHECK(std::get<std::string>(back.at("btf:surface")) == "coins");
    }
}

TEST_CASE("capture header: a small seed is an int, a large one decimal text") {
    ImageAttributes small, large;
    add_capture_header(small, example(9));
    add_capture_header(large, example(uint64_t(1) << 40));
    CHECK(std::get<int>(small.at("btf:seed")) == 9);
    CHECK(std::get<std::string>(large.at("btf:seed")) == "1099511627776");
    CHECK(std::get<int>(small.at("btf:view_id")) == 12);
    CHECK(std::get<double>(small.at("btf:light_phi_deg")) == Approx(120));
}

TEST_CASE("capture header: a lone render has no ids") {
    CaptureHeader lone = example(1);
    lone.view_id.reset();
    lone.light_id.reset();
    ImageAttributes a;
    add_capture_header(a, lone);
    CHECK(a.count("btf:view_id") == 0);
    CaptureHeader h = read_capture_header(a, "r.exr");
    CHECK_FALSE(h.view_id);
    CHECK_FALSE(h.light_id);
}

TEST_CASE("capture header: older files still load") {
    // Dataset samples used to store the seed as text whatever its size, and the ids as
    // "btf:view" / "btf:light".
    ImageAttributes a;
    add_direction_attributes(a, "view", example(0).view);
    add_direction_attributes(a, "light", example(0).light);
    a["btf:seed"] = std::string("5");
    a["btf:view"] = 2;
    a["btf:light"] = 1;
    CaptureHeader h = read_capture_header(a, "old.exr");
    CHECK(h.seed == 5);
    CHECK(h.view_id == 2);
    CHECK(h.light_id == 1);
}

TEST_CASE("capture header: a missing or malformed field says which") {
    ImageAttributes a;
    add_capture_header(a, example(5));
    ImageAttributes no_angle = a;
    no_angle.erase("btf:light_phi_deg");
    CHECK(read_error(no_angle) == "v.exr: attribute 'btf:light_phi_deg' is missing");
    ImageAttributes bad_seed = a;
    bad_seed["btf:seed"] = std::string("-3");
    CHECK(read_error(bad_seed) ==
          "v.exr: attribute 'btf:seed': expected an unsigned 64-bit integer");
    ImageAttributes bad_id = a;
    bad_id["btf:view_id"] = 1.5;
    CHECK(read_error(bad_id) == "v.exr: attribute 'btf:view_id': expected an integer");
}

TEST_CASE("parse_seed takes the decimal digits of an unsigned 64-bit integer only") {
    CHECK(parse_seed("0") == uint64_t(0));
    CHECK(parse_seed("18446744073709551615") == UINT64_MAX);
    CHECK_FALSE(parse_seed("18446744073709551616"));
    CHECK_FALSE(parse_seed(""));
    CHECK_FALSE(parse_seed("-1"));
    CHECK_FALSE(parse_seed("12x"));
    CHECK_FALSE(parse_seed(" 5"));
}
