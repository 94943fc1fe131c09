// numpy at the boundary: direction tables as (N, 2) float64 arrays of (theta, phi) in
// degrees, read-only views of btfkit's buffers that keep their owner alive, and images
// handed over without a copy.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <optional>
#include <string>
#include <vector>

#include "core/direction.h"
#include "core/image.h"
#include "core/sampling.h"

namespace btf::python {

namespace py = pybind11;

/// One direction from anything numpy reads as (theta, phi) in degrees; `where` names the
/// argument in errors ("view: theta 95 is outside [0, 90] degrees").
Direction direction_from(py::handle value, const std::string& where);

/// The same when `value` is a plain (theta, phi) pair — a tuple or list of two numbers, or a
/// (2,) float64 array — read without numpy's machinery; nullopt for anything else. A single
/// synthesis takes this path: after a pass over a large basis, every Python object a call
/// touches is a cache miss, and numpy's conversions touch hundreds.
std::optional<Direction> direction_pair(py::handle value, const std::string& where);

/// Directions from an (N, 2) array-like of (theta, phi) in degrees (N >= 1).
std::vector<Direction> directions_from(py::handle value, const std::string& where);

/// (theta, phi) in degrees of one direction, and (N, 2) tables of many.
py::array_t<double> direction_array(const Direction& d);
py::array_t<double> direction_array(const std::vector<Direction>& directions);
py::array_t<double> direction_array(const std::vector<SampleDirection>& directions);

/// A read-only array over memory that `owner` keeps alive (strides in bytes).
template <class T>
py::array_t<T> readonly_view(const T* data, std::vector<py::ssize_t> shape,
                             std::vector<py::ssize_t> strides, py::handle owner) {
    py::array_t<T> a(std::move(shape), std::move(strides), data, owner);
    py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    return a;
}

/// An (H, W, C) float32 array that takes over the image's buffer (no copy).
py::array_t<float> image_array(Image&& image);

/// An image from an (H, W, C) or (H, W) float array (converted to float32).
Image image_from(py::handle value, const std::string& where);

}  // namespace btf::python
