// btfkit.render(): simulated rectified captures of a heightfield surface (simulator/), one
// view/light pair or every pair of a sampling, seeded as `btf render` seeds its files.
#include <fmt/format.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <optional>

#include "core/error.h"
#include "python/arrays.h"
#include "python/bindings.h"
#include "python/interrupt.h"
#include "simulator/random.h"
#include "simulator/renderer.h"
#include "simulator/surface.h"

namespace btf::python {

namespace {

py::object render(const std::string& surface, py::handle view, py::handle light,
                  py::handle sampling, int size, int spp, uint64_t seed, bool shadows,
                  bool interreflection, double light_radius, double irradiance) {
    const bool single = !view.is_none() || !light.is_none();
    if (single && !sampling.is_none())
        throw InputError("sampling", "give either view and light, or a sampling, not both");
    if (!single && sampling.is_none())
        throw InputError("render", "give view and light (theta, phi) in degrees, or a sampling");
    if (single && (view.is_none() || light.is_none()))
        throw InputError(view.is_none() ? "view" : "light",
                         "missing: a single render needs both view and light");
    RenderOptions options;
    options.size = size;
    options.spp = spp;
    options.shadows = shadows;
    options.interreflection = interreflection;
    options.light_radius_deg = light_radius;
    options.irradiance = irradiance;
    validate(options);
    std::optional<Direction> v, l;
    std::optional<Sampling> set;
    if (single) {
        v = direction_from(view, "view");
        l = direction_from(light, "light");
    } else {
        set = sampling_from(sampling, "sampling");
    }

    if (single) {
        Image image = run_interruptible([&](const CancelCheck&) {
            const Renderer renderer(make_surface(surface), options);
            return renderer.render(*v, *l, seed);
        });
        return image_array(std::move(image));
    }
    const py::ssize_t V = py::ssize_t(set->views.size()), L = py::ssize_t(set->lights.size());
    std::optional<Renderer> renderer;
    run_interruptible(
        [&](const CancelCheck&) { renderer.emplace(make_surface(surface), options); });
    const py::ssize_t H = renderer->image_height(), W = renderer->image_width(), C = 3;
    py::array_t<float> images({V, L, H, W, C});
    float* out = images.mutable_data();
    const size_t P = size_t(H * W * C);
    run_interruptible([&](const CancelCheck& cancel) {
        for (const SampleDirection& sv : set->views)
            for (const SampleDirection& sl : set->lights) {
                check_cancel(cancel, "render");
                // The seed `btf render --sampling` and the simulated camera give this pair.
                const uint64_t s =
                    sample_seed(seed, uint64_t(sv.id) * uint64_t(L) + uint64_t(sl.id));
                const Image image = renderer->render(sv.direction, sl.direction, s);
                std::copy(image.data(), image.data() + P,
                          out + (size_t(sv.id) * size_t(L) + size_t(sl.id)) * P);
            }
    });
    return py::make_tuple(images, direction_array(set->views), direction_array(set->lights));
}

}  // namespace

void bind_render(py::module_& m) {
    m.def("render", &render, py::arg("surface"), py::arg("view") = py::none(),
          py::arg("light") = py::none(), py::kw_only(), py::arg("sampling") = py::none(),
          py::arg("size") = 256, py::arg("spp") = 4, py::arg("seed") = 1, py::arg("shadows") = true,
          py::arg("interreflection") = false, py::arg("light_radius") = 0.0,
          py::arg("irradiance") = 1.0,
          R"(Renders simulated rectified captures of a heightfield surface, as `btf render`.

Parameters
----------
surface : str
    A surface spec ("coins:seed=7", "vgroove:slope_deg=45,period=16", "corn", "flat",
    "sinusoid", "block", "heightmap:file=h.png,...") or a surface YAML file.
view, light : (theta, phi) in degrees
    One capture: the camera and light directions (theta from the normal, in [0, 90]).
sampling : Sampling, str or os.PathLike, keyword only
    Instead of view and light: every (view, light) pair of a sampling.
size : int
    Image width in texels (the height follows the surface's aspect ratio).
spp : int
    Stratified samples per texel.
seed : int
    Random seed. A sampling's pair (v, l) is seeded as `btf render --sampling` and
    `btf capture --no-rig` seed it, so the images equal their files.
shadows, interreflection : bool
    Shadow rays; one diffuse bounce.
light_radius : float
    Angular radius of the lamp in degrees (0: a directional light).
irradiance : float
    Irradiance on a surface facing the light.

Returns
-------
numpy.ndarray or tuple
    One capture: (H, W, 3) float32 linear radiance. A sampling: ``(images, views,
    lights)`` with images (V, L, H, W, 3) float32 and the (V, 2) and (L, 2) direction
    tables in degrees, ready for ``btfkit.fit(images, views=views, lights=lights)``.

Releases the GIL; Ctrl-C stops a sampling's render between images.)");
}

}  // namespace btf::python
