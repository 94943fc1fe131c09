// The btfkit Python module: numpy access to btfkit's samplings, schedules, simulated
// renders, datasets and TensorTexture models (the parts are in python/*_binding.cpp).
#include <pybind11/pybind11.h>

#include "python/bindings.h"
#include "python/errors.h"

#ifndef BTF_VERSION
#define BTF_VERSION "unknown"
#endif

PYBIND11_MODULE(btfkit, m) {
    m.doc() = R"(btfkit: bidirectional texture functions and TensorTextures, from numpy.

Directions are (theta, phi) in degrees: theta from the surface normal, phi from the
texture's +x towards +y. Images are linear float32 (H, W, C) arrays, row 0 at the top;
tensors are (V, L, H, W, C) over views and lights.

    sampling(name_or_path) -> Sampling          plan(rig, sampling) -> Schedule
    render(surface, view, light, ...) -> image  render(surface, sampling=...) -> images
    Dataset(path).data -> (V, L, H, W, C)       fit(data, ranks | energy, ...) -> Model
    Model.load(path), model.save(path), model.synthesize(view, light), model.evaluate(ds)
    read_image(path), write_image(path, image)

Bad input raises ValueError, file problems OSError (FileNotFoundError when missing),
each with btfkit's one-line message; long calls release the GIL and stop on Ctrl-C.)";
    m.attr("__version__") = BTF_VERSION;
    btf::python::register_error_translator();
    btf::python::bind_images(m);
    btf::python::bind_sampling(m);
    btf::python::bind_schedule(m);
    btf::python::bind_render(m);
    btf::python::bind_dataset(m);
    btf::python::bind_model(m);
}
