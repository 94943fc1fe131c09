// The sensor model: shot and read noise statistics, clipping, quantisation, determinism.
#include "simulator/sensor.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <set>

#include "core/error.h"
#include "simulator/renderer.h"

using namespace btf;

namespace {
void moments(const Image& img, double& mean, double& var) {
    double s = 0, s2 = 0;
    for (float v : img.values()) {
        s += v;
        s2 += double(v) * v;
    }
    double n = double(img.size());
    mean = s / n;
    var = s2 / n - mean * mean;
}
}  // namespace

TEST_CASE("Sensor: Poisson shot noise plus read noise, in radiance units") {
    SensorModel s;
    s.exposure = 2.0;
    s.full_well_electrons = 1000;
    Image img(128, 128, 3, 0.1f);  // 0.1 * 2 * 1000 = 200 electrons
    apply_sensor(img, s, 5);
    double mean, var;
    moments(img, mean, var);
    CHECK(mean == Approx(0.1).epsilon(0.005));
    CHECK(var == Approx(200.0 / (2000.0 * 2000.0)).epsilon(0.05));

    s.read_noise_electrons = 20;
    Image noisy(128, 128, 3, 0.1f);
    apply_sensor(noisy, s, 5);
    moments(noisy, mean, var);
    CHECK(var == Approx((200.0 + 400.0) / (2000.0 * 2000.0)).epsilon(0.05));

    // Few electrons: the exact Poisson branch.
    Image dim(128, 128, 1, 0.002f);  // 4 electrons
    apply_sensor(dim, SensorModel{2.0, 1000, 0, 0}, 1);
    moments(dim, mean, var);
    CHECK(mean * 2000 == Approx(4).epsilon(0.02));
    CHECK(var * 2000 * 2000 == Approx(4).epsilon(0.05));
}

TEST_CASE("Sensor: clipping at the full well and quantisation to the ADC bits") {
    SensorModel s{1.0, 4000, 0, 8};
    Image img(64, 64, 1, 0.5f);
    img.at(0, 0, 0) = 3.0f;  // saturates
    apply_sensor(img, s, 2);
    CHECK(img.at(0, 0, 0) == 1.0f);
    std::set<float> levels;
    for (float v : img.values()) {
        double code = v * 255.0;
        REQUIRE(code == Approx(std::round(code)).margin(1e-3));
        levels.insert(v);
    }
    CHECK(levels.size() > 3);  // noise spreads the codes
}

TEST_CASE("Sensor: deterministic per seed, through the renderer, and validated") {
    Image a(16, 16, 3, 0.2f), b = a, c = a;
    apply_sensor(a, SensorModel{}, 7);
    apply_sensor(b, SensorModel{}, 7);
    apply_sensor(c, SensorModel{}, 8);
    CHECK(a.values() == b.values());
    CHECK(a.values() != c.values());

    RenderOptions o;
    o.size = 64;
    o.spp = 1;
    o.sensor = SensorModel{1.0, 500, 0, 0};
    Renderer r(make_surface("flat:size=64,albedo=1"), o);
    Direction up;
    Image img = r.render(up, up, 3);
    double mean, var;
    moments(img, mean, var);
    double radiance = 1 / 3.14159265358979;
    CHECK(mean == Approx(radiance).epsilon(0.01));
    CHECK(var == Approx(radiance * 500 / (500.0 * 500.0)).epsilon(0.06));
    CHECK(img.values() == r.render(up, up, 3).values());

    CHECK_THROWS_AS(apply_sensor(a, SensorModel{0.0, 100, 0, 0}, 1), InputError);
    CHECK_THROWS_AS(apply_sensor(a, SensorModel{1.0, 100, -1, 0}, 1), InputError);
    CHECK_THROWS_AS(apply_sensor(a, SensorModel{1.0, 100, 0, 40}, 1), InputError);
}
