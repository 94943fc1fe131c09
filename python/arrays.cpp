#include "python/arrays.h"

#include <fmt/format.h>

#include <cmath>
#include <memory>

#include "core/error.h"

namespace btf::python {

namespace {

using DegreeArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

DegreeArray as_degrees(py::handle value, const std::string& where) {
    DegreeArray a = DegreeArray::ensure(value);
    if (!a) throw InputError(where, "expected (theta, phi) numbers in degrees");
    return a;
}

std::string shape_text(const py::array& a) {
    std::string s = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) s += fmt::format("{}{}", i ? ", " : "", a.shape(i));
    return s + (a.ndim() == 1 ? ",)" : ")");
}

Direction checked_direction(double theta, double phi, const std::string& where) {
    const std::string text = fmt::format("({:g}, {:g})", theta, phi);
    if (!std::isfinite(theta) || theta < 0 || theta > 90)
        throw InputError(where,
                         fmt::format("{}: theta {:g} is outside [0, 90] degrees", text, theta));
    if (!std::isfinite(phi) || phi < -360 || phi > 360)
        throw InputError(where,
                         fmt::format("{}: phi {:g} is outside [-360, 360] degrees", text, phi));
    return Direction::from_spherical(Degrees(theta), Degrees(phi));
}

}  // namespace

Direction direction_from(py::handle value, const std::string& where) {
    const DegreeArray a = as_degrees(value, where);
    if (a.ndim() != 1 || a.shape(0) != 2)
        throw InputError(
            where, fmt::format("expected (theta, phi) in degrees, got shape {}", shape_text(a)));
    return checked_direction(a.at(0), a.at(1), where);
}

std::optional<Direction> direction_pair(py::handle value, const std::string& where) {
    double x[2];
    PyObject* p = value.ptr();
    if (PyTuple_Check(p) || PyList_Check(p)) {
        if (PySequence_Fast_GET_SIZE(p) != 2) return std::nullopt;
        for (int i = 0; i < 2; ++i) {
            PyObject* item = PySequence_Fast_GET_ITEM(p, i);
            if (!PyFloat_Check(item) && (!PyLong_Check(item) || PyBool_Check(item)))
                return std::nullopt;
            x[i] = PyFloat_AsDouble(item);
            if (x[i] == -1.0 && PyErr_Occurred()) {
                PyErr_Clear();
                return std::nullopt;
            }
        }
    } else if (py::isinstance<py::array_t<double>>(value)) {
        const auto a = py::reinterpret_borrow<py::array_t<double>>(value);
        if (a.ndim() != 1 || a.shape(0) != 2) return std::nullopt;
        const char* base = reinterpret_cast<const char*>(a.data());
        for (int i = 0; i < 2; ++i)
            x[i] = *reinterpret_cast<const double*>(base + i * a.strides(0));
    } else {
        return std::nullopt;
    }
    return checked_direction(x[0], x[1], where);
}

std::vector<Direction> directions_from(py::handle value, const std::string& where) {
    const DegreeArray a = as_degrees(value, where);
    if (a.ndim() != 2 || a.shape(1) != 2 || a.shape(0) < 1)
        throw InputError(where, fmt::format("expected an (N, 2) array of (theta, phi) in "
                                            "degrees, got shape {}",
                                            shape_text(a)));
    std::vector<Direction> out;
    const auto r = a.unchecked<2>();
    for (py::ssize_t i = 0; i < r.shape(0); ++i)
        out.push_back(checked_direction(r(i, 0), r(i, 1), fmt::format("{}[{}]", where, i)));
    return out;
}

py::array_t<double> direction_array(const Direction& d) {
    py::array_t<double> a(2);
    a.mutable_at(0) = d.theta_deg().value;
    a.mutable_at(1) = d.phi_deg().value;
    return a;
}

py::array_t<double> direction_array(const std::vector<Direction>& directions) {
    py::array_t<double> a({py::ssize_t(directions.size()), py::ssize_t(2)});
    auto w = a.mutable_unchecked<2>();
    for (size_t i = 0; i < directions.size(); ++i) {
        w(py::ssize_t(i), 0) = directions[i].theta_deg().value;
        w(py::ssize_t(i), 1) = directions[i].phi_deg().value;
    }
    return a;
}

py::array_t<double> direction_array(const std::vector<SampleDirection>& directions) {
    std::vector<Direction> d;
    for (const SampleDirection& s : directions) d.push_back(s.direction);
    return direction_array(d);
}

py::array_t<float> image_array(Image&& image) {
    auto* owned = new Image(std::move(image));
    py::capsule owner(owned, [](void* p) { delete static_cast<Image*>(p); });
    const py::ssize_t H = owned->height(), W = owned->width(), C = owned->channels();
    const py::ssize_t f = sizeof(float);
    return py::array_t<float>({H, W, C}, {W * C * f, C * f, f}, owned->data(), owner);
}

Image image_from(py::handle value, const std::string& where) {
    using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
    const FloatArray a = FloatArray::ensure(value);
    if (!a) throw InputError(where, "expected an (H, W, C) or (H, W) float array");
    if ((a.ndim() != 2 && a.ndim() != 3) || a.shape(0) < 1 || a.shape(1) < 1 ||
        (a.ndim() == 3 && a.shape(2) < 1))
        throw InputError(where, fmt::format("expected an (H, W, C) or (H, W) float array, got "
                                            "shape {}",
                                            shape_text(a)));
    Image image(int(a.shape(1)), int(a.shape(0)), a.ndim() == 3 ? int(a.shape(2)) : 1);
    std::copy(a.data(), a.data() + a.size(), image.data());
    return image;
}

}  // namespace btf::python
