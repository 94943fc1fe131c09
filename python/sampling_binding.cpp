// btfkit.Sampling and btfkit.sampling(): the view and light directions a BTF is measured at.
#include <fmt/format.h>
#include <pybind11/stl.h>

#include "core/error.h"
#include "python/arrays.h"
#include "python/bindings.h"

namespace btf::python {

Sampling sampling_from(py::handle value, const std::string& where) {
    if (py::isinstance<Sampling>(value)) return value.cast<Sampling>();
    if (py::isinstance<py::str>(value) || py::hasattr(value, "__fspath__"))
        return load_sampling(py::str(py::module_::import("os").attr("fspath")(value)));
    throw py::type_error(where + ": expected a btfkit.Sampling, a preset name or a YAML file path");
}

void bind_sampling(py::module_& m) {
    py::class_<Sampling>(m, "Sampling",
                         "The view and light directions a BTF is measured at: every (view, "
                         "light) pair is a sample. Directions are (theta, phi) in degrees, theta "
                         "from the surface normal, phi from the texture's +x towards +y.")
        .def_readonly("name", &Sampling::name, "The sampling's name.")
        .def_property_readonly(
            "views", [](const Sampling& s) { return direction_array(s.views); },
            "(V, 2) float64: the view directions (theta, phi) in degrees; row i is view id i.")
        .def_property_readonly(
            "lights", [](const Sampling& s) { return direction_array(s.lights); },
            "(L, 2) float64: the light directions (theta, phi) in degrees.")
        .def_property_readonly("pair_count", &Sampling::pair_count,
                               "V * L, the number of (view, light) samples.")
        .def("__repr__", [](const Sampling& s) {
            return fmt::format("<btfkit.Sampling '{}': {} views x {} lights>", s.name,
                               s.views.size(), s.lights.size());
        });

    m.def(
        "sampling", [](py::handle name_or_path) { return sampling_from(name_or_path, "sampling"); },
        py::arg("name_or_path"),
        R"(Loads a sampling: a preset or a ring-list YAML file.

Parameters
----------
name_or_path : str or os.PathLike
    "tensortextures-777" (37 views x 21 lights), "bonn-81" (81 x 81), or a YAML file:
    ``views: [{theta_deg: 0, count: 1}, {theta_deg: 30, count: 6, phi_offset_deg: 15}]``
    and ``lights: [...]`` likewise.

Returns
-------
Sampling
    ``.views`` (V, 2) and ``.lights`` (L, 2): (theta, phi) in degrees.

Raises ValueError for a name that is neither a preset nor a readable file, and for a bad
file (naming file, line and key).)");
}

}  // namespace btf::python
