#include "python/dataset_binding.h"

#include <fmt/format.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "python/arrays.h"
#include "python/bindings.h"
#include "python/interrupt.h"

namespace btf::python {

PyDataset::PyDataset(const std::filesystem::path& dir) : manifest_(read_dataset(dir)) {}

const DatasetTensor& PyDataset::tensor() {
    if (loaded()) return *tensor_;
    run_interruptible([&](const CancelCheck& cancel) {
        // Another Python thread may be loading it too: the first one does, the other waits.
        const std::lock_guard<std::mutex> lock(load_mutex_);
        if (loaded()) return;
        DatasetTensorOptions options;
        options.quiet = true;
        options.row_blocks = true;
        options.cancel = cancel;
        tensor_ = load_dataset_tensor(manifest_, options);
        ready_.store(true, std::memory_order_release);
    });
    return *tensor_;
}

namespace {

/// One (view, light) entry of a dataset, as iteration yields it.
struct PySample {
    int view = 0, light = 0;
    Direction view_requested, light_requested, view_achieved, light_achieved;
    std::string status, file, reason;
    py::object dataset;
};

// The (V, L, H, W, C) view of a loaded row-blocked tensor: block b is image row b, so the
// row axis steps over whole blocks and the rest are the runs' strides.
py::array_t<float> data_view(PyDataset& ds, py::handle owner) {
    const DataTensor& D = ds.tensor().tensor;
    const py::ssize_t f = sizeof(float);
    return readonly_view<float>(
        D.block_data(0), {D.views(), D.lights(), D.height(), D.width(), D.channels()},
        {py::ssize_t(D.view_row_stride()) * f, py::ssize_t(D.light_row_stride()) * f,
         py::ssize_t(D.block_floats()) * f, D.channels() * f, f},
        owner);
}

py::array status_array(const Dataset& d) {
    const size_t V = d.sampling.views.size(), L = d.sampling.lights.size();
    py::list rows;
    for (size_t v = 0; v < V; ++v) {
        py::list row;
        for (size_t l = 0; l < L; ++l) {
            const DatasetEntry* e = d.find(int(v), int(l));
            row.append(e ? sample_status_name(e->status)
                         : sample_status_name(SampleStatus::Missing));
        }
        rows.append(row);
    }
    return py::module_::import("numpy").attr("array")(rows, "U8");
}

py::array_t<bool> captured_array(const Dataset& d) {
    const py::ssize_t V = py::ssize_t(d.sampling.views.size()),
                      L = py::ssize_t(d.sampling.lights.size());
    py::array_t<bool> a({V, L});
    auto w = a.mutable_unchecked<2>();
    for (py::ssize_t v = 0; v < V; ++v)
        for (py::ssize_t l = 0; l < L; ++l) {
            const DatasetEntry* e = d.find(int(v), int(l));
            w(v, l) = e && e->status == SampleStatus::Captured;
        }
    return a;
}

py::array_t<double> achieved_array(const Dataset& d) {
    const py::ssize_t V = py::ssize_t(d.sampling.views.size()),
                      L = py::ssize_t(d.sampling.lights.size());
    py::array_t<double> a({V, L, py::ssize_t(4)});
    auto w = a.mutable_unchecked<3>();
    for (py::ssize_t v = 0; v < V; ++v)
        for (py::ssize_t l = 0; l < L; ++l) {
            const DatasetEntry* e = d.find(int(v), int(l));
            const Direction vd = e ? e->view_achieved : d.sampling.views[size_t(v)].direction;
            const Direction ld = e ? e->light_achieved : d.sampling.lights[size_t(l)].direction;
            w(v, l, 0) = vd.theta_deg().value;
            w(v, l, 1) = vd.phi_deg().value;
            w(v, l, 2) = ld.theta_deg().value;
            w(v, l, 3) = ld.phi_deg().value;
        }
    return a;
}

PySample sample_of(const DatasetEntry& e, py::object dataset) {
    return {e.view,
            e.light,
            e.view_requested,
            e.light_requested,
            e.view_achieved,
            e.light_achieved,
            std::string(sample_status_name(e.status)),
            e.file,
            e.reason,
            std::move(dataset)};
}

}  // namespace

void bind_dataset(py::module_& m) {
    py::class_<PySample>(m, "Sample", "One (view, light) entry of a dataset.")
        .def_readonly("view", &PySample::view, "View id (row of Dataset.views).")
        .def_readonly("light", &PySample::light, "Light id (row of Dataset.lights).")
        .def_property_readonly(
            "view_direction", [](const PySample& s) { return direction_array(s.view_requested); },
            "(2,) float64: the requested view direction (theta, phi) in degrees.")
        .def_property_readonly(
            "light_direction", [](const PySample& s) { return direction_array(s.light_requested); },
            "(2,) float64: the requested light direction (theta, phi) in degrees.")
        .def_property_readonly(
            "view_achieved", [](const PySample& s) { return direction_array(s.view_achieved); },
            "(2,) float64: the view direction the rig reached (theta, phi) in degrees.")
        .def_property_readonly(
            "light_achieved", [](const PySample& s) { return direction_array(s.light_achieved); },
            "(2,) float64: the light direction the rig reached (theta, phi) in degrees.")
        .def_readonly("status", &PySample::status, "'captured', 'missing' or 'excluded'.")
        .def_readonly("file", &PySample::file,
                      "The image file relative to the dataset folder ('' unless captured).")
        .def_readonly("reason", &PySample::reason, "Why a sample is missing or excluded.")
        .def_property_readonly(
            "image",
            [](const PySample& s) -> py::object {
                if (s.status != sample_status_name(SampleStatus::Captured)) return py::none();
                return s.dataset.attr("data")[py::make_tuple(s.view, s.light)];
            },
            "(H, W, C) float32 read-only view of the sample's image in Dataset.data (loads the "
            "dataset), or None when it was not captured.")
        .def("__repr__", [](const PySample& s) {
            return fmt::format("<btfkit.Sample view {} light {} {}>", s.view, s.light, s.status);
        });

    py::class_<PyDataset>(m, "Dataset",
                          R"(A dataset folder (format btfkit.dataset/1), as `btf capture` writes it.

Dataset(path) reads DIR/dataset.yaml at once; the images are loaded on first use of
``.data`` (or ``load()``, ``fit``, ``evaluate``), in parallel, releasing the GIL.

``.data`` is a read-only (V, L, H, W, C) float32 view of the tensor btfkit fits (no copy:
``data.base`` is the dataset, which stays alive while views exist). It is laid out for the
fitting kernels, one image row per block, so it is not C-contiguous;
``numpy.ascontiguousarray(ds.data)`` makes a plain copy. Samples not captured hold zeros;
``.captured`` and ``.status`` say which.)")
        .def(py::init<const std::filesystem::path&>(), py::arg("path"),
             "Opens DIR: FileNotFoundError if there is no dataset there, ValueError naming "
             "file, line and key for a bad manifest.")
        .def(
            "load",
            [](py::object self) {
                self.cast<PyDataset&>().tensor();
                return self;
            },
            "Loads the images now (ValueError naming a bad image file); returns the dataset.")
        .def_property_readonly("loaded", &PyDataset::loaded, "True once the images are loaded.")
        .def_property_readonly(
            "path", [](const PyDataset& d) { return d.manifest().dir; }, "The dataset folder.")
        .def_property_readonly(
            "name", [](const PyDataset& d) { return d.manifest().sampling.name; },
            "The sampling's name.")
        .def_property_readonly(
            "sampling", [](const PyDataset& d) { return d.manifest().sampling; },
            "The sampling (btfkit.Sampling).")
        .def_property_readonly(
            "rig", [](const PyDataset& d) { return d.manifest().rig_name; },
            "The rig the dataset was captured on.")
        .def_property_readonly(
            "camera", [](const PyDataset& d) { return d.manifest().camera; },
            "The camera (for the simulator: the surface spec).")
        .def_property_readonly(
            "seed", [](const PyDataset& d) { return d.manifest().seed; }, "The capture seed.")
        .def_property_readonly(
            "shape",
            [](const PyDataset& d) {
                const Dataset& md = d.manifest();
                return py::make_tuple(md.sampling.views.size(), md.sampling.lights.size(),
                                      md.height, md.width, md.channels);
            },
            "(V, L, H, W, C) without loading the images.")
        .def_property_readonly(
            "views",
            [](const PyDataset& d) { return direction_array(d.manifest().sampling.views); },
            "(V, 2) float64: the sampling's view directions (theta, phi) in degrees.")
        .def_property_readonly(
            "lights",
            [](const PyDataset& d) { return direction_array(d.manifest().sampling.lights); },
            "(L, 2) float64: the sampling's light directions (theta, phi) in degrees.")
        .def_property_readonly(
            "status", [](const PyDataset& d) { return status_array(d.manifest()); },
            "(V, L) str: 'captured', 'missing' or 'excluded' per sample.")
        .def_property_readonly(
            "captured", [](const PyDataset& d) { return captured_array(d.manifest()); },
            "(V, L) bool: True where the sample was captured (status == 'captured').")
        .def_property_readonly(
            "achieved", [](const PyDataset& d) { return achieved_array(d.manifest()); },
            "(V, L, 4) float64: the directions the rig reached per sample, (view theta, view "
            "phi, light theta, light phi) in degrees (as `btf dataset export` writes them).")
        .def_property_readonly(
            "data", [](py::object self) { return data_view(self.cast<PyDataset&>(), self); },
            "(V, L, H, W, C) float32, read-only: the images, a view of the loaded tensor "
            "(loads it on first use).")
        .def("__len__", [](const PyDataset& d) { return d.manifest().entries.size(); })
        .def(
            "__iter__",
            [](py::object self) {
                py::list samples;
                for (const DatasetEntry& e : self.cast<PyDataset&>().manifest().entries)
                    samples.append(sample_of(e, self));
                return py::iter(samples);
            },
            "Iterates over the samples (btfkit.Sample), view-major.")
        .def(
            "__getitem__",
            [](py::object self, std::pair<int, int> vl) {
                const DatasetEntry* e =
                    self.cast<PyDataset&>().manifest().find(vl.first, vl.second);
                if (!e)
                    throw py::index_error(fmt::format("dataset has no sample (view {}, light {})",
                                                      vl.first, vl.second));
                return sample_of(*e, self);
            },
            py::arg("view_light"), "The sample (view, light).")
        .def("__repr__", [](const PyDataset& d) {
            const Dataset& md = d.manifest();
            return fmt::format(
                "<btfkit.Dataset '{}' {}: {} views x {} lights of {}x{}x{}, {} "
                "captured>",
                md.dir.string(), md.sampling.name, md.sampling.views.size(),
                md.sampling.lights.size(), md.width, md.height, md.channels,
                md.count(SampleStatus::Captured));
        });
}

}  // namespace btf::python
