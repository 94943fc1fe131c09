// btfkit.fit, btfkit.Model, btfkit.FitStatistics, btfkit.Evaluation: learning a
// TensorTexture from a dataset or a numpy tensor, and using it (fitting/).
#include <fmt/format.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <optional>

#include "core/error.h"
#include "fitting/evaluation.h"
#include "fitting/synthesis.h"
#include "fitting/ttex.h"
#include "python/arrays.h"
#include "python/bindings.h"
#include "python/dataset_binding.h"
#include "python/interrupt.h"

namespace btf::python {

namespace {

/// A model held for Python: immutable once made, with its synthesizer.
struct PyModel {
    explicit PyModel(TensorTexture m)
        : model(std::make_shared<const TensorTexture>(std::move(m))),
          synth(std::make_unique<Synthesizer>(*model)) {}
    std::shared_ptr<const TensorTexture> model;
    std::unique_ptr<Synthesizer> synth;  // refers to *model
};

// Frames per contraction in a vectorised synthesis: one read of the basis per batch.
constexpr size_t kSynthesisBatch = 16;

py::module_ numpy() {
    return py::module_::import("numpy");
}

std::string shape_text(py::handle array) {
    return py::str(array.attr("shape"));
}

std::optional<TuckerRanks> ranks_from(py::handle value) {
    if (value.is_none()) return std::nullopt;
    const auto fail = [&] {
        throw InputError("ranks", fmt::format("{} is not (V, L) or (V, L, P) positive whole ranks",
                                              std::string(py::repr(value))));
    };
    if (!py::isinstance<py::sequence>(value) || py::isinstance<py::str>(value)) fail();
    const py::sequence s = py::reinterpret_borrow<py::sequence>(value);
    if (s.size() < 2 || s.size() > 3) fail();
    int r[3] = {0, 0, 0};
    for (size_t i = 0; i < s.size(); ++i) {
        if (!py::isinstance<py::int_>(s[i]) || py::isinstance<py::bool_>(s[i])) fail();
        const long long v = s[i].cast<long long>();
        if (v < 1 || v > 1 << 20) fail();
        r[i] = int(v);
    }
    return TuckerRanks{r[0], r[1], r[2]};
}

// A (V, L) presence mask from a bool array-like, or all true.
std::vector<uint8_t> mask_from(py::handle value, int V, int L) {
    std::vector<uint8_t> present(size_t(V) * size_t(L), 1);
    if (value.is_none()) return present;
    const py::array a = numpy().attr("asarray")(value);
    if (a.dtype().kind() != 'b')
        throw InputError("mask",
                         fmt::format("expected a bool array of shape ({}, {}), got dtype {}", V, L,
                                     std::string(py::str(a.dtype()))));
    if (a.ndim() != 2 || a.shape(0) != V || a.shape(1) != L)
        throw InputError("mask", fmt::format("expected shape ({}, {}) (views, lights), got {}", V,
                                             L, shape_text(a)));
    const auto m = a.cast<py::array_t<bool, py::array::c_style | py::array::forcecast>>();
    const auto r = m.unchecked<2>();
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l) present[size_t(v) * L + l] = r(v, l) ? 1 : 0;
    return present;
}

// The Dataset a `data` argument is, or whose whole .data view it is (then no copy is made).
PyDataset* dataset_of(py::handle data) {
    if (py::isinstance<PyDataset>(data)) return &data.cast<PyDataset&>();
    if (!py::isinstance<py::array>(data)) return nullptr;
    const py::array a = py::reinterpret_borrow<py::array>(data);
    const py::handle base = a.base();
    if (!base || !py::isinstance<PyDataset>(base)) return nullptr;
    PyDataset& ds = base.cast<PyDataset&>();
    if (!ds.loaded()) return nullptr;
    const py::array whole = py::reinterpret_borrow<py::object>(base).attr("data");
    const bool same = a.data() == whole.data() && a.ndim() == 5 &&
                      std::equal(a.shape(), a.shape() + 5, whole.shape()) &&
                      std::equal(a.strides(), a.strides() + 5, whole.strides());
    return same ? &ds : nullptr;
}

TensorTexture fit_dataset(PyDataset& ds, py::handle mask, const TuckerOptions& options) {
    const DatasetTensor& loaded = ds.tensor();
    const DataTensor& D = loaded.tensor;
    const std::vector<uint8_t> keep = mask_from(mask, D.views(), D.lights());
    bool complete = D.missing_count() == 0;
    for (uint8_t k : keep) complete = complete && k;
    return run_interruptible([&](const CancelCheck& cancel) {
        TuckerOptions o = options;
        o.cancel = cancel;
        if (complete) return fit_tensor_texture(D, loaded.views, loaded.lights, o);
        // Completion writes the missing samples: into a copy, so Dataset.data stays as read.
        DataTensor copy = D;
        for (int v = 0; v < D.views(); ++v)
            for (int l = 0; l < D.lights(); ++l)
                copy.set_present(v, l, D.present(v, l) && keep[size_t(v) * D.lights() + l]);
        return fit_tensor_texture(copy, loaded.views, loaded.lights, o);
    });
}

// True when no value is NaN or infinite: an all-ones exponent, tested on the bits (an OR
// over integers, which the compiler vectorises; a float sum would run serially).
bool all_finite(const float* x, size_t n) {
    uint32_t special = 0;
    for (size_t i = 0; i < n; ++i) {
        uint32_t bits;
        std::memcpy(&bits, x + i, sizeof bits);
        special |= uint32_t((bits & 0x7f800000u) == 0x7f800000u);
    }
    return special == 0;
}

// A numpy (V, L, H, W, C) tensor: copied once into the fit's layout, present samples
// checked to be finite.
TensorTexture fit_numpy(py::handle data, py::handle views, py::handle lights, py::handle mask,
                        const TuckerOptions& options) {
    using FloatArray = py::array_t<float, py::array::forcecast>;
    const FloatArray a = FloatArray::ensure(data);
    if (!a) throw InputError("data", "expected a btfkit.Dataset or a (V, L, H, W, C) float array");
    if (a.ndim() != 5)
        throw InputError(
            "data", fmt::format("expected a (V, L, H, W, C) array, got shape {}", shape_text(a)));
    for (int i = 0; i < 5; ++i)
        if (a.shape(i) < 1 || a.shape(i) > (1 << 30))
            throw InputError("data",
                             fmt::format("shape {} has an empty or huge axis", shape_text(a)));
    const int V = int(a.shape(0)), L = int(a.shape(1));
    if (views.is_none() || lights.is_none())
        throw InputError(views.is_none() ? "views" : "lights",
                         "required with a numpy tensor: the (V, 2) and (L, 2) sample directions "
                         "(theta, phi) in degrees");
    std::vector<Direction> vd = directions_from(views, "views");
    std::vector<Direction> ld = directions_from(lights, "lights");
    if (int(vd.size()) != V || int(ld.size()) != L)
        throw InputError(int(vd.size()) != V ? "views" : "lights",
                         fmt::format("{} view and {} light directions for data of shape {}",
                                     vd.size(), ld.size(), shape_text(a)));
    const std::vector<uint8_t> keep = mask_from(mask, V, L);
    if (std::find(keep.begin(), keep.end(), uint8_t(1)) == keep.end())
        throw InputError("mask", "no sample is present: nothing to fit");
    const int H = int(a.shape(2)), W = int(a.shape(3)), C = int(a.shape(4));
    const size_t P = size_t(H) * size_t(W) * size_t(C);
    const py::ssize_t sv = a.strides(0), sl = a.strides(1), sh = a.strides(2), sw = a.strides(3),
                      sc = a.strides(4);
    const bool contiguous_image =
        sc == py::ssize_t(sizeof(float)) && sw == C * py::ssize_t(sizeof(float)) && sh == W * sw;
    const char* base = reinterpret_cast<const char*>(a.data());
    return run_interruptible([&](const CancelCheck& cancel) {
        DataTensor D(V, L, W, H, C);
        // One copy into the fit's blocked layout (the one `btf fit` loads images into),
        // checking that present samples are finite: a NaN would spoil every factor.
        std::vector<int> bad(size_t(V) * size_t(L), 0);
        tbb::parallel_for(0, V * L, [&](int i) {
            check_cancel(cancel, "fit");
            const int v = i / L, l = i % L;
            D.set_present(v, l, keep[size_t(i)] != 0);
            if (!keep[size_t(i)]) return;
            const char* image = base + v * sv + l * sl;
            std::vector<float> gathered;
            const float* src = reinterpret_cast<const float*>(image);
            if (!contiguous_image) {
                gathered.resize(P);
                size_t k = 0;
                for (int y = 0; y < H; ++y)
                    for (int x = 0; x < W; ++x)
                        for (int c = 0; c < C; ++c)
                            gathered[k++] =
                                *reinterpret_cast<const float*>(image + y * sh + x * sw + c * sc);
                src = gathered.data();
            }
            bad[size_t(i)] = !all_finite(src, P);
            D.set_image(v, l, src);
        });
        for (int i = 0; i < V * L; ++i)
            if (bad[size_t(i)])
                throw InputError("data", fmt::format("sample (view {}, light {}) has NaN or "
                                                     "infinite values; mark it absent with mask",
                                                     i / L, i % L));
        TuckerOptions o = options;
        o.cancel = cancel;
        if (D.missing_count() == 0)
            return fit_tensor_texture(static_cast<const DataTensor&>(D), std::move(vd),
                                      std::move(ld), o);
        return fit_tensor_texture(D, std::move(vd), std::move(ld), o);
    });
}

PyModel fit(py::handle data, py::handle ranks, py::handle energy, int hooi, py::handle mask,
            py::handle views, py::handle lights, double completion_tolerance,
            int completion_iterations, bool completion_early_stop) {
    TuckerOptions options;
    options.ranks = ranks_from(ranks);
    if (!energy.is_none()) {
        if (options.ranks) throw InputError("energy", "give ranks or energy, not both");
        if (!py::isinstance<py::float_>(energy) && !py::isinstance<py::int_>(energy))
            throw InputError("energy", fmt::format("{} is not a number in (0, 1]",
                                                   std::string(py::repr(energy))));
        const double e = energy.cast<double>();
        if (!(e > 0 && e <= 1))
            throw InputError("energy", fmt::format("{:g} is outside (0, 1]", e));
        options.energy = e;
    }
    if (hooi < 0) throw InputError("hooi", fmt::format("{} sweeps: must be >= 0", hooi));
    if (!(completion_tolerance > 0))
        throw InputError("completion_tolerance",
                         fmt::format("{:g} must be > 0", completion_tolerance));
    if (completion_iterations < 1)
        throw InputError("completion_iterations",
                         fmt::format("{} must be >= 1", completion_iterations));
    options.hooi_sweeps = hooi;
    options.completion_tolerance = completion_tolerance;
    options.completion_max_iterations = completion_iterations;
    options.completion_early_stop = completion_early_stop;

    if (PyDataset* ds = dataset_of(data)) {
        if (!views.is_none() || !lights.is_none())
            throw InputError(views.is_none() ? "lights" : "views",
                             "a Dataset brings its own directions; give them only with a numpy "
                             "tensor");
        const DatasetTensor& loaded = ds->tensor();
        if (options.ranks)
            check_ranks(*options.ranks, loaded.tensor.views(), loaded.tensor.lights());
        return PyModel(fit_dataset(*ds, mask, options));
    }
    const py::array probe = numpy().attr("asarray")(data);
    if (options.ranks && probe.ndim() == 5)
        check_ranks(*options.ranks, int(probe.shape(0)), int(probe.shape(1)));
    return PyModel(fit_numpy(data, views, lights, mask, options));
}

// An image (H, W, C): the `out` array if it is one of the right kind, else a new array.
py::array_t<float> image_out(const TensorTexture& t, py::handle out,
                             const std::vector<py::ssize_t>& shape) {
    if (out.is_none()) return py::array_t<float>(shape);
    if (!py::isinstance<py::array_t<float>>(out))
        throw InputError("out", "expected a float32 numpy array");
    auto result = py::reinterpret_borrow<py::array_t<float>>(out);
    const bool fits = result.ndim() == py::ssize_t(shape.size()) &&
                      std::equal(shape.begin(), shape.end(), result.shape()) &&
                      (result.flags() & py::array::c_style) && result.writeable();
    if (!fits)
        throw InputError("out", fmt::format("expected a writeable C-contiguous float32 array of "
                                            "shape {}, got {}",
                                            std::string(py::str(py::tuple(py::cast(shape)))),
                                            shape_text(result)));
    return result;
}

py::object synthesize(const PyModel& m, py::handle view, py::handle light, py::handle out) {
    const TensorTexture& t = *m.model;
    // One (theta, phi) pair each: the image `btf synth` makes, with as little Python as can be.
    if (const auto vd = direction_pair(view, "view")) {
        if (const auto ld = direction_pair(light, "light")) {
            py::array_t<float> result = image_out(t, out, {t.height, t.width, t.channels});
            float* dst = result.mutable_data();
            run_interruptible([&](const CancelCheck&) { m.synth->render(*vd, *ld, dst); });
            return result;
        }
    }
    const py::module_ np = numpy();
    const auto degrees = [&](py::handle value, const char* name) -> py::array {
        try {
            return np.attr("asarray")(value, "float64");
        } catch (const py::error_already_set&) {
            throw InputError(name, "expected (theta, phi) numbers in degrees");
        }
    };
    const py::array v = degrees(view, "view"), l = degrees(light, "light");
    for (const auto& [a, name] : {std::pair{v, "view"}, std::pair{l, "light"}})
        if (a.ndim() < 1 || a.shape(a.ndim() - 1) != 2)
            throw InputError(name, fmt::format("expected (theta, phi) in degrees or an (..., 2) "
                                               "array of them, got shape {}",
                                               shape_text(a)));
    const py::tuple vb = py::tuple(v.attr("shape"))[py::slice(0, v.ndim() - 1, 1)];
    const py::tuple lb = py::tuple(l.attr("shape"))[py::slice(0, l.ndim() - 1, 1)];
    py::tuple batch;
    try {
        batch = np.attr("broadcast_shapes")(vb, lb);
    } catch (const py::error_already_set&) {
        throw InputError("light", fmt::format("shape {} does not broadcast with view's {}",
                                              shape_text(l), shape_text(v)));
    }
    std::vector<py::ssize_t> shape;
    for (py::handle d : batch) shape.push_back(d.cast<py::ssize_t>());
    for (int d : {t.height, t.width, t.channels}) shape.push_back(d);

    py::array_t<float> result = image_out(t, out, shape);
    float* dst = result.mutable_data();
    if (batch.empty()) {
        const Direction vd = direction_from(v, "view"), ld = direction_from(l, "light");
        run_interruptible([&](const CancelCheck&) { m.synth->render(vd, ld, dst); });
    } else {
        const py::tuple full = batch + py::make_tuple(2);
        const auto flat = [&](const py::array& a) {
            return np.attr("ascontiguousarray")(np.attr("broadcast_to")(a, full))
                .attr("reshape")(-1, 2);
        };
        const std::vector<Direction> vs = directions_from(flat(v), "view");
        const std::vector<Direction> ls = directions_from(flat(l), "light");
        const size_t P = t.pixels();
        run_interruptible([&](const CancelCheck& cancel) {
            for (size_t i = 0; i < vs.size(); i += kSynthesisBatch) {
                check_cancel(cancel, "synthesize");
                std::vector<PathFrame> frames;
                for (size_t k = i; k < std::min(vs.size(), i + kSynthesisBatch); ++k)
                    frames.push_back({vs[k], ls[k]});
                m.synth->render_batch(frames, dst + i * P);
            }
        });
    }
    return result;
}

// A view of a column-major Eigen float matrix (rows × cols) owned by `owner`.
py::array_t<float> matrix_view(const Eigen::MatrixXf& M, py::handle owner) {
    const py::ssize_t f = sizeof(float);
    return readonly_view<float>(M.data(), {M.rows(), M.cols()}, {f, M.rows() * f}, owner);
}

py::array_t<double> vector_view(const Eigen::VectorXd& x, py::handle owner) {
    return readonly_view<double>(x.data(), {x.size()}, {py::ssize_t(sizeof(double))}, owner);
}

py::object basis(py::object self) {
    const TensorTexture& t = *self.cast<const PyModel&>().model;
    const TuckerModel& k = t.tucker;
    const std::vector<py::ssize_t> shape = {k.view_rank(), k.light_rank(), t.height, t.width,
                                            t.channels};
    const py::ssize_t f = sizeof(float), C = t.channels, W = t.width;
    const std::vector<py::ssize_t> strides = {
        py::ssize_t(k.light_rank()) * py::ssize_t(t.pixels()) * f, py::ssize_t(t.pixels()) * f,
        W * C * f, C * f, f};
    if (!k.pixel_truncated()) return readonly_view<float>(k.basis.data(), shape, strides, self);
    py::array_t<float> images(shape);  // rebuilt from U_pixel and Z
    float* out = images.mutable_data();
    run_interruptible([&](const CancelCheck&) {
        tbb::parallel_for(0, k.view_rank() * k.light_rank(),
                          [&](int i) { k.basis_image(i, out + size_t(i) * t.pixels()); });
    });
    return images;
}

py::dict method_summary(const MethodSummary& s) {
    py::dict d;
    d["stored_values"] = s.stored_values;
    d["compression"] = s.compression;
    d["rmse"] = s.rmse;
    d["psnr_db"] = s.psnr_db;
    d["worst_psnr_db"] = s.worst_psnr_db;
    return d;
}

Evaluation evaluate(const PyModel& m, PyDataset& test, PyDataset* train) {
    const DatasetTensor& scored = test.tensor();
    const DatasetTensor* baseline = nullptr;
    if (train)
        baseline = &train->tensor();
    else if (same_samples(*m.model, scored))
        baseline = &scored;  // the training samples themselves, as `btf eval` does
    return run_interruptible([&](const CancelCheck&) {
        EvaluationOptions options;
        options.quiet = true;
        return evaluate_model(*m.model, scored, baseline, options);
    });
}

void bind_statistics(py::module_& m) {
    py::class_<FitStatistics>(m, "FitStatistics",
                              "How well a model fits the tensor it was fitted to.")
        .def_readonly("data_energy", &FitStatistics::data_energy,
                      "||D||^2 over the tensor as fitted (filled samples included).")
        .def_readonly("residual_energy", &FitStatistics::residual_energy, "||D - D^||^2.")
        .def_readonly("discarded_energy", &FitStatistics::discarded_energy,
                      "Sum of the discarded mode eigenvalues.")
        .def_readonly("peak", &FitStatistics::peak, "Largest |value| of D: the PSNR reference.")
        .def_readonly("rmse", &FitStatistics::rmse, "sqrt(residual_energy / values).")
        .def_readonly("psnr_db", &FitStatistics::psnr_db, "20 log10(peak / rmse), in dB.")
        .def_readonly("missing", &FitStatistics::missing, "Samples filled by completion.")
        .def_readonly("completion_iterations", &FitStatistics::completion_iterations,
                      "Fits made while filling missing samples (0 without any).")
        .def_readonly("completion_change", &FitStatistics::completion_change,
                      "Held-out completion: the model's expected relative error at the missing "
                      "samples; alternating completion: the filled samples' last relative change.")
        .def_readonly("hooi_sweeps", &FitStatistics::hooi_sweeps, "HOOI sweeps made.")
        .def_property_readonly(
            "relative_error",
            [](const FitStatistics& s) {
                return s.data_energy > 0 ? std::sqrt(s.residual_energy / s.data_energy) : 0.0;
            },
            "sqrt(residual_energy / data_energy).")
        .def("__repr__", [](const FitStatistics& s) {
            return fmt::format("<btfkit.FitStatistics rmse {:.4g}, PSNR {:.2f} dB, {} missing>",
                               s.rmse, s.psnr_db, s.missing);
        });

    py::class_<Evaluation>(m, "Evaluation",
                           "Errors of a model on a dataset, beside PCA at equal storage, the "
                           "nearest sample and blending of the measured images (as `btf eval`).")
        .def_property_readonly(
            "methods",
            [](const Evaluation& e) {
                py::list names;
                for (const MethodSummary& s : e.methods) names.append(s.name);
                return names;
            },
            "Method names: 'tensortexture', then (with baselines) 'pca-<k>', 'nearest', 'blend'.")
        .def_property_readonly(
            "summary",
            [](const Evaluation& e) {
                py::dict d;
                for (const MethodSummary& s : e.methods) d[py::str(s.name)] = method_summary(s);
                return d;
            },
            "Per method: stored_values, compression, rmse, psnr_db, worst_psnr_db.")
        .def_property_readonly(
            "samples",
            [](const Evaluation& e) {
                py::array_t<int32_t> a({py::ssize_t(e.samples.size()), py::ssize_t(2)});
                auto w = a.mutable_unchecked<2>();
                for (size_t i = 0; i < e.samples.size(); ++i) {
                    w(py::ssize_t(i), 0) = e.samples[i].view;
                    w(py::ssize_t(i), 1) = e.samples[i].light;
                }
                return a;
            },
            "(S, 2) int32: the scored samples' (view, light) ids.")
        .def_property_readonly(
            "rmse",
            [](const Evaluation& e) {
                py::array_t<double> a(
                    {py::ssize_t(e.samples.size()), py::ssize_t(e.methods.size())});
                auto w = a.mutable_unchecked<2>();
                for (size_t i = 0; i < e.samples.size(); ++i)
                    for (size_t k = 0; k < e.methods.size(); ++k)
                        w(py::ssize_t(i), py::ssize_t(k)) = e.samples[i].rmse[k];
                return a;
            },
            "(S, M) float64: RMSE per scored sample and method (columns as .methods).")
        .def_readonly("peak", &Evaluation::peak, "Largest |value| of the scored images.")
        .def_readonly("pca_components", &Evaluation::pca_components,
                      "PCA rank at equal storage (0 without baselines).")
        .def(
            "table",
            [](const Evaluation& e, bool per_sample) { return format_evaluation(e, per_sample); },
            py::arg("per_sample") = false, "The table `btf eval` prints.")
        .def("csv", &evaluation_csv, "Per-sample errors as CSV, as `btf eval --csv` writes them.")
        .def("__str__", [](const Evaluation& e) { return format_evaluation(e, false); });
}

}  // namespace

void bind_model(py::module_& m) {
    bind_statistics(m);

    py::class_<PyModel>(m, "Model",
                        R"(A TensorTexture: the Tucker factors of a BTF data tensor.

D[v, l] ~ sum_{r,s} U_view[v, r] U_light[l, s] basis[r, s]: ``basis`` (rv, rl, H, W, C)
float32, ``U_view`` (V, rv) and ``U_light`` (L, rl) with orthonormal columns. Arrays are
read-only views of the model's memory (no copy; the model stays alive while they exist).
Models are immutable; ``save``/``load`` use the .ttex format `btf fit` writes.)")
        .def_static(
            "load",
            [](const std::filesystem::path& path) {
                return PyModel(
                    run_interruptible([&](const CancelCheck&) { return read_ttex(path); }));
            },
            py::arg("path"),
            "Reads a .ttex model (FileNotFoundError if missing, ValueError if corrupt or "
            "foreign).")
        .def(
            "save",
            [](const PyModel& self, const std::filesystem::path& path) {
                run_interruptible([&](const CancelCheck&) { write_ttex(path, *self.model); });
            },
            py::arg("path"), "Writes the model as .ttex, atomically (what `btf synth` reads).")
        .def("synthesize", &synthesize, py::arg("view"), py::arg("light"), py::kw_only(),
             py::arg("out") = py::none(),
             R"(Images of the surface for any view and light directions.

Parameters
----------
view, light : array_like, (..., 2)
    Directions (theta, phi) in degrees (theta from the normal in [0, 90], phi in
    [-360, 360]); the two broadcast against each other, as numpy broadcasting does.
out : numpy.ndarray, optional
    A C-contiguous float32 array of the result's shape to write into.

Returns
-------
numpy.ndarray
    float32 (..., H, W, C): one image per broadcast direction pair, linear like the
    data. A single (theta, phi) pair gives (H, W, C), the same as `btf synth`. The
    coefficients are interpolated over the sampled directions (barycentric on their
    spherical triangulation, exact at the samples) and contracted with the basis, once
    per batch of 16 images.

Releases the GIL; Ctrl-C stops a long batch.)")
        .def(
            "evaluate",
            [](const PyModel& self, PyDataset& dataset, PyDataset* train) {
                return evaluate(self, dataset, train);
            },
            py::arg("dataset"), py::arg("train") = py::none(),
            R"(Scores the model on every captured image of a dataset, as `btf eval`.

Parameters
----------
dataset : Dataset
    The images to score, at their sampling's directions (e.g. novel directions).
train : Dataset, optional
    The dataset the model was fitted on, for the baselines (PCA at equal storage,
    nearest sample, blending). By default the scored dataset when its directions are
    the model's, else no baselines.

Returns
-------
Evaluation
    ``.summary`` per method (rmse, psnr_db, ...), ``.rmse`` per sample, ``.table()``.)")
        .def_property_readonly(
            "shape",
            [](const PyModel& s) {
                return py::make_tuple(s.model->height, s.model->width, s.model->channels);
            },
            "(H, W, C) of the images.")
        .def_property_readonly(
            "channel_layout", [](const PyModel& s) { return s.model->channel_layout; },
            "One letter per channel, e.g. 'RGB'.")
        .def_property_readonly(
            "views", [](const PyModel& s) { return direction_array(s.model->views); },
            "(V, 2) float64: the sampled view directions (theta, phi) in degrees (rows of "
            "U_view).")
        .def_property_readonly(
            "lights", [](const PyModel& s) { return direction_array(s.model->lights); },
            "(L, 2) float64: the sampled light directions (theta, phi) in degrees.")
        .def_property_readonly(
            "ranks",
            [](const PyModel& s) {
                const TuckerModel& k = s.model->tucker;
                return py::make_tuple(k.view_rank(), k.light_rank(), k.pixel_rank());
            },
            "(rv, rl, rp): view, light and pixel ranks (rp = 0: pixel mode untruncated).")
        .def_property_readonly(
            "U_view",
            [](py::object self) {
                return matrix_view(self.cast<const PyModel&>().model->tucker.U_view, self);
            },
            "(V, rv) float32: the view factor (orthonormal columns).")
        .def_property_readonly(
            "U_light",
            [](py::object self) {
                return matrix_view(self.cast<const PyModel&>().model->tucker.U_light, self);
            },
            "(L, rl) float32: the light factor (orthonormal columns).")
        .def_property_readonly("basis", &basis,
                               "(rv, rl, H, W, C) float32: the basis images T. A view of the "
                               "model's memory; rebuilt from U_pixel and Z when the pixel mode "
                               "is truncated.")
        .def_property_readonly(
            "U_pixel",
            [](py::object self) -> py::object {
                const TensorTexture& t = *self.cast<const PyModel&>().model;
                if (!t.tucker.pixel_truncated()) return py::none();
                const py::ssize_t f = sizeof(float), C = t.channels, W = t.width;
                return readonly_view<float>(
                    t.tucker.U_pixel.data(), {t.tucker.pixel_rank(), t.height, t.width, C},
                    {py::ssize_t(t.pixels()) * f, W * C * f, C * f, f}, self);
            },
            "(rp, H, W, C) float32 orthonormal pixel basis, or None (pixel mode untruncated).")
        .def_property_readonly(
            "Z",
            [](py::object self) -> py::object {
                const TuckerModel& k = self.cast<const PyModel&>().model->tucker;
                if (!k.pixel_truncated()) return py::none();
                return matrix_view(k.Z, self);
            },
            "(rp, rv*rl) float32: basis image r*rl + s = sum_q Z[q, r*rl + s] U_pixel[q], or "
            "None.")
        .def_property_readonly(
            "spectrum_view",
            [](py::object self) {
                return vector_view(self.cast<const PyModel&>().model->tucker.spectrum_view, self);
            },
            "float64: eigenvalues (descending) of the view mode Gram.")
        .def_property_readonly(
            "spectrum_light",
            [](py::object self) {
                return vector_view(self.cast<const PyModel&>().model->tucker.spectrum_light, self);
            },
            "float64: eigenvalues (descending) of the light mode Gram.")
        .def_property_readonly(
            "spectrum_pixel",
            [](py::object self) {
                return vector_view(self.cast<const PyModel&>().model->tucker.spectrum_pixel, self);
            },
            "float64: eigenvalues of the basis images' Gram (empty without pixel truncation).")
        .def_property_readonly(
            "stats", [](const PyModel& s) { return s.model->stats; },
            "FitStatistics: energies, RMSE, PSNR, completion.")
        .def_property_readonly(
            "stored_values", [](const PyModel& s) { return s.model->tucker.stored_values(); },
            "Floats the model stores (factors and basis).")
        .def("__repr__", [](const PyModel& s) {
            const TensorTexture& t = *s.model;
            return fmt::format(
                "<btfkit.Model {}x{}x{} {}, {} views x {} lights, ranks ({}, {}{})>", t.width,
                t.height, t.channels, t.channel_layout, t.views.size(), t.lights.size(),
                t.tucker.view_rank(), t.tucker.light_rank(),
                t.tucker.pixel_truncated() ? fmt::format(", {}", t.tucker.pixel_rank()) : "");
        });

    m.def("fit", &fit, py::arg("data"), py::arg("ranks") = py::none(),
          py::arg("energy") = py::none(), py::arg("hooi") = 0, py::arg("mask") = py::none(),
          py::kw_only(), py::arg("views") = py::none(), py::arg("lights") = py::none(),
          py::arg("completion_tolerance") = 1e-4, py::arg("completion_iterations") = 100,
          py::arg("completion_early_stop") = true,
          R"(Fits a TensorTexture (ST-HOSVD, optionally HOOI), as `btf fit`.

Parameters
----------
data : Dataset or array_like
    A btfkit.Dataset (or its ``.data``: fitted in place, no copy), or a (V, L, H, W, C)
    float tensor of linear images (copied once into the fit's layout; other dtypes are
    converted). Present samples must be finite.
ranks : (int, int) or (int, int, int), optional
    View and light ranks, and optionally a pixel rank (0: untruncated). By default the
    ranks are chosen by ``energy``.
energy : float, optional
    Fraction in (0, 1] of each mode's energy to keep when choosing ranks (default 0.999;
    not with ``ranks``).
hooi : int
    HOOI refinement sweeps after the ST-HOSVD.
mask : array_like of bool, (V, L), optional
    False marks samples as absent: they are filled by alternating fit and reconstruction
    (tensor completion), as are a Dataset's samples that were not captured.
views, lights : array_like, (V, 2) and (L, 2), keyword only
    With a numpy tensor (required): the sample directions (theta, phi) in degrees.
completion_tolerance : float
    Stop filling absent samples when the error on held-out measured samples improves by
    less than this (relative).
completion_iterations : int
    At most this many fits while filling.
completion_early_stop : bool
    Stop when the held-out error stops improving (default); False runs all
    ``completion_iterations`` fits (the best fill is still the one kept).

Returns
-------
Model

Releases the GIL; Ctrl-C stops it between passes (KeyboardInterrupt). Bad arguments raise
ValueError with one line naming the argument, e.g. "ranks (40, 8): view rank 40 exceeds
the 37 views".)");
}

}  // namespace btf::python
