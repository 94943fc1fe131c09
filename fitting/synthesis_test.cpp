#include "fitting/synthesis.h"

#include <catch2/catch.hpp>
#include <random>

using namespace btf;
namespace fs = std::filesystem;

namespace {

TensorTexture ring_model(int pixel_rank) {
    std::vector<Direction> views, lights;
    views.push_back(Direction::from_spherical(Degrees(0), Degrees(0)));
    for (int i = 0; i < 6; ++i)
        views.push_back(Direction::from_spherical(Degrees(30), Degrees(60.0 * i)));
    for (int i = 0; i < 8; ++i)
        views.push_back(Direction::from_spherical(Degrees(60), Degrees(45.0 * i)));
    lights.push_back(Direction::from_spherical(Degrees(0), Degrees(0)));
    for (int i = 0; i < 5; ++i)
        lights.push_back(Direction::from_spherical(Degrees(45), Degrees(72.0 * i)));
    const int V = int(views.size()), L = int(lights.size());
    DataTensor D(V, L, 8, 8, 3, 64);
    // A smooth "BRDF-like" field: the value varies with the cosines of view and light.
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l)
            for (size_t p = 0; p < D.pixels(); ++p)
                D.at(v, l, p) = float((1 + 0.01 * double(p)) * (0.3 + views[v].z()) *
                                      (0.5 + lights[l].z() + 0.2 * lights[l].x() * (p % 3)));
    TuckerOptions o;
    o.ranks = TuckerRanks{5, 4, pixel_rank};
    return fit_tensor_texture(D, views, lights, o);
}

}  // namespace

TEST_CASE("Synthesis at sample directions reproduces the model's reconstruction") {
    for (int rp : {0, 6}) {
        const TensorTexture m = ring_model(rp);
        Synthesizer s(m);
        std::vector<float> want(m.pixels());
        for (int v : {0, 3, 11})
            for (int l : {0, 2, 5}) {
                m.tucker.reconstruct(v, l, want.data());
                const Image got = s.render(m.views[size_t(v)], m.lights[size_t(l)]);
                REQUIRE(got.width() == 8);
                for (size_t p = 0; p < m.pixels(); ++p)
                    REQUIRE(got.data()[p] == Approx(want[p]).margin(1e-4));
            }
    }
}

TEST_CASE("Synthesis between samples blends the neighbouring reconstructions") {
    const TensorTexture m = ring_model(0);
    Synthesizer s(m, InterpolationScheme::Triangulation);
    // Halfway (on the great circle) between view 1 (30°, 0°) and view 2 (30°, 60°), at light 0.
    const Direction a = m.views[1], b = m.views[2];
    const Direction mid(a.x() + b.x(), a.y() + b.y(), a.z() + b.z());
    const InterpolationWeights w = s.view_interpolator().weights(mid);
    std::vector<float> ra(m.pixels()), rb(m.pixels()), got(m.pixels());
    m.tucker.reconstruct(1, 0, ra.data());
    m.tucker.reconstruct(2, 0, rb.data());
    s.render(mid, m.lights[0], got.data());
    double wa = 0, wb = 0;
    for (int k = 0; k < w.count; ++k) {
        if (w.index[k] == 1) wa += w.weight[k];
        if (w.index[k] == 2) wb += w.weight[k];
    }
    CHECK(wa == Approx(0.5).margin(1e-6));
    CHECK(wb == Approx(0.5).margin(1e-6));
    for (size_t p = 0; p < m.pixels(); ++p)
        CHECK(got[p] == Approx(0.5 * (ra[p] + rb[p])).margin(1e-4));
}

TEST_CASE("Synthesis on rings weighs the reconstructions as the ring interpolation does") {
    const TensorTexture m = ring_model(6);
    Synthesizer s(m);
    REQUIRE(s.view_interpolator().scheme() == InterpolationScheme::Rings);
    REQUIRE(s.light_interpolator().scheme() == InterpolationScheme::Rings);
    const Direction view = Direction::from_spherical(Degrees(41), Degrees(350));
    const Direction light = Direction::from_spherical(Degrees(20), Degrees(100));
    const InterpolationWeights wv = s.view_interpolator().weights(view);
    const InterpolationWeights wl = s.light_interpolator().weights(light);
    CHECK(wv.count > 3);
    std::vector<double> want(m.pixels(), 0.0);
    std::vector<float> r(m.pixels()), got(m.pixels());
    for (int a = 0; a < wv.count; ++a)
        for (int b = 0; b < wl.count; ++b) {
            m.tucker.reconstruct(wv.index[size_t(a)], wl.index[size_t(b)], r.data());
            for (size_t p = 0; p < m.pixels(); ++p)
                want[p] += wv.weight[size_t(a)] * wl.weight[size_t(b)] * r[p];
        }
    s.render(view, light, got.data());
    for (size_t p = 0; p < m.pixels(); ++p)
        CHECK(got[p] == Approx(std::max(want[p], 0.0)).margin(1e-4));
}

TEST_CASE("Synthesis never gives negative radiance next to a dark sample") {
    // One bright sample among dark ones: the cubic weights' negative lobes would go below
    // zero beside it; the synthesized radiance stays at zero instead.
    std::vector<Direction> views, lights = {Direction()};
    views.push_back(Direction());
    for (int i = 0; i < 6; ++i)
        views.push_back(Direction::from_spherical(Degrees(30), Degrees(60.0 * i)));
    for (int i = 0; i < 6; ++i)
        views.push_back(Direction::from_spherical(Degrees(60), Degrees(60.0 * i)));
    DataTensor D(int(views.size()), 1, 2, 2, 1, 16);
    for (size_t p = 0; p < 4; ++p) D.at(1, 0, p) = 1.0f;
    TuckerOptions o;
    o.ranks = TuckerRanks{int(views.size()), 1, 0};
    const TensorTexture m = fit_tensor_texture(D, views, lights, o);
    Synthesizer s(m);
    double lowest_weighted = 0;
    for (double phi = 0; phi < 360; phi += 5)
        for (double th = 0; th < 80; th += 2.5) {
            const Direction v = Direction::from_spherical(Degrees(th), Degrees(phi));
            const InterpolationWeights w = s.view_interpolator().weights(v);
            double at1 = 0;
            for (int k = 0; k < w.count; ++k)
                if (w.index[size_t(k)] == 1) at1 += w.weight[size_t(k)];
            lowest_weighted = std::min(lowest_weighted, at1);
            const Image im = s.render(v, lights[0]);
            for (size_t p = 0; p < im.size(); ++p) REQUIRE(im.data()[p] >= 0.0f);
        }
    CHECK(lowest_weighted < -0.01);  // the lobes are there, the clamp holds them
}

TEST_CASE("Orbit paths and frame names") {
    const Direction v = Direction::from_spherical(Degrees(40), Degrees(10));
    const Direction l = Direction::from_spherical(Degrees(20), Degrees(0));
    const auto path = orbit_path(v, l, 4, true, false);
    REQUIRE(path.size() == 4);
    CHECK(path[1].view.phi_deg().value == Approx(100));
    CHECK(path[1].view.theta_deg().value == Approx(40));
    CHECK(path[3].light.angle_to(l).value < 1e-12);
    CHECK(frame_path("out/f_###.exr", 7, 20) == fs::path("out/f_007.exr"));
    CHECK(frame_path("out/orbit.exr", 12, 20) == fs::path("out/orbit_0012.exr"));
    CHECK_THROWS(orbit_path(v, l, 0, true, true));
}

TEST_CASE("render_path writes numbered EXR frames with their directions") {
    const TensorTexture m = ring_model(0);
    Synthesizer s(m);
    const fs::path dir = fs::path(BTF_BINARY_DIR) / "test_tmp" / "synth_path";
    fs::remove_all(dir);
    fs::create_directories(dir);
    const auto path = orbit_path(m.views[4], m.lights[1], 3, false, true);
    int calls = 0;
    const auto files = render_path(s, path, dir / "frame_##.exr", [&] { ++calls; });
    REQUIRE(files.size() == 3);
    CHECK(calls == 3);
    ImageAttributes attrs;
    const Image back = read_image(dir / "frame_02.exr", &attrs);
    const Image want = s.render(path[2].view, path[2].light);
    for (size_t p = 0; p < want.size(); ++p)
        CHECK(back.data()[p] == Approx(want.data()[p]).epsilon(2e-3));
    CHECK(std::get<double>(attrs.at("btf:light_phi_deg")) ==
          Approx(path[2].light.phi_deg().value).epsilon(1e-5));
}
