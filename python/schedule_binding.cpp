// btfkit.Schedule and btfkit.plan(): the order in which a rig captures a sampling's pairs.
#include <fmt/format.h>
#include <pybind11/stl.h>

#include "core/error.h"
#include "python/arrays.h"
#include "python/bindings.h"
#include "python/interrupt.h"
#include "rig/rig_model.h"
#include "rig/schedule.h"

namespace btf::python {

namespace {

// One row of Schedule.steps (numpy structured dtype, fields in this order).
struct StepRecord {
    int32_t view, light;
    double turntable, camera_tilt, light_azimuth, light_tilt, move_s, t_s;
};

py::array_t<StepRecord> step_records(const Schedule& s) {
    py::array_t<StepRecord> a(py::ssize_t(s.steps.size()));
    StepRecord* out = a.mutable_data();
    for (const ScheduleStep& step : s.steps) {
        const auto& deg = step.axes.deg;
        *out++ = {step.view,
                  step.light,
                  deg[size_t(Axis::Turntable)],
                  deg[size_t(Axis::CameraTilt)],
                  deg[size_t(Axis::LightAzimuth)],
                  deg[size_t(Axis::LightTilt)],
                  step.move_s,
                  step.t_s};
    }
    return a;
}

std::string text_of(py::handle value) {
    return py::str(py::module_::import("os").attr("fspath")(value));
}

}  // namespace

void bind_schedule(py::module_& m) {
    PYBIND11_NUMPY_DTYPE(StepRecord, view, light, turntable, camera_tilt, light_azimuth, light_tilt,
                         move_s, t_s);

    py::class_<Schedule>(m, "Schedule",
                         "A capture schedule (format btfkit.schedule/1): the rig, the sampling, "
                         "the pairs in execution order with every axis target and the estimated "
                         "move time, and the pairs left out with the reason.")
        .def_static(
            "load", [](py::handle path) { return read_schedule(text_of(path)); }, py::arg("path"),
            "Reads a schedule.yaml (as `btf plan` writes it), checking it strictly.")
        .def(
            "save", [](const Schedule& s, py::handle path) { write_schedule(text_of(path), s); },
            py::arg("path"), "Writes the schedule as schedule.yaml, atomically.")
        .def("to_yaml", &schedule_to_yaml, "The schedule.yaml text.")
        .def(
            "summary", [](const Schedule& s) { return schedule_summary(s); },
            "The summary `btf plan` prints: pairs requested, scheduled and excluded, the "
            "estimated time.")
        .def_property_readonly(
            "rig", [](const Schedule& s) { return s.rig.name; }, "The rig's name.")
        .def_readonly("sampling", &Schedule::sampling, "The sampling planned.")
        .def_readonly("order", &Schedule::order, "How the steps were ordered: optimized or naive.")
        .def_property_readonly("steps", &step_records,
                               "Structured array, one row per capture in execution order: view, "
                               "light (ids, int32), turntable, camera_tilt, light_azimuth, "
                               "light_tilt (axis targets in degrees), move_s (the move into "
                               "this step, seconds), t_s (time from the start to the end of "
                               "this capture, seconds).")
        .def_property_readonly(
            "excluded",
            [](const Schedule& s) {
                py::list out;
                for (const ExcludedPair& e : s.excluded)
                    out.append(py::make_tuple(e.view, e.light, e.reason));
                return out;
            },
            "The pairs left out: a list of (view, light, reason).")
        .def_readonly("moves_s", &Schedule::moves_s, "Total estimated move time in seconds.")
        .def_readonly("total_s", &Schedule::total_s,
                      "Estimated capture time in seconds: moves plus settle and exposure per "
                      "step.")
        .def("__len__", [](const Schedule& s) { return s.steps.size(); })
        .def("__repr__", [](const Schedule& s) {
            return fmt::format("<btfkit.Schedule {} on {}: {} steps, {} excluded, {:.1f} s>",
                               s.sampling.name, s.rig.name, s.steps.size(), s.excluded.size(),
                               s.total_s);
        });

    m.def(
        "plan",
        [](py::handle rig, py::handle sampling, const std::string& order, uint64_t seed) {
            PlanOptions options;
            options.order = parse_plan_order(order, "order");
            options.seed = seed;
            const RigModel model = load_rig(text_of(rig));
            const Sampling s = sampling_from(sampling, "sampling");
            return run_interruptible([&](const CancelCheck& cancel) {
                options.cancel = cancel;
                return plan_schedule(model, s, options);
            });
        },
        py::arg("rig") = "arm4", py::arg("sampling") = "tensortextures-777", py::kw_only(),
        py::arg("order") = "optimized", py::arg("seed") = 1,
        R"(Plans the capture of every (view, light) pair of a sampling on a rig, as `btf plan`.

Parameters
----------
rig : str or os.PathLike
    The built-in "arm4" or a rig YAML file.
sampling : Sampling, str or os.PathLike
    A Sampling, a preset name or a ring-list YAML file.
order : str
    "optimized" (minimise the total move time) or "naive" (views by id, then lights).
seed : int
    Seed of the optimizer's perturbations (deterministic for a given seed).

Returns
-------
Schedule
    ``.steps`` (structured array), ``.excluded``, ``.total_s``; ``.save(path)`` writes the
    same schedule.yaml as ``btf plan -o path`` with the same arguments.

Releases the GIL; Ctrl-C stops it (KeyboardInterrupt).)");
}

}  // namespace btf::python
