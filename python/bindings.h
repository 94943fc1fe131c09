// The parts of the btfkit module, each adding its classes and functions to it
// (python/module.cpp calls them in this order: later parts use earlier parts' types).
#pragma once

#include <pybind11/pybind11.h>

#include <string>

#include "core/sampling.h"

namespace btf::python {

/// read_image, write_image.
void bind_images(pybind11::module_& m);
/// Sampling, sampling().
void bind_sampling(pybind11::module_& m);
/// Schedule, plan().
void bind_schedule(pybind11::module_& m);
/// render().
void bind_render(pybind11::module_& m);
/// Dataset, Sample.
void bind_dataset(pybind11::module_& m);
/// Model, FitStatistics, Evaluation, fit().
void bind_model(pybind11::module_& m);

/// A sampling argument: a btfkit.Sampling, a preset name or a ring-list YAML file.
Sampling sampling_from(pybind11::handle value, const std::string& where);

}  // namespace btf::python
