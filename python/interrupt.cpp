#include "python/interrupt.h"

#include <atomic>
#include <chrono>
#include <thread>

namespace btf::python {

namespace {

// How often the calling thread asks Python about signals: rare enough that taking the GIL
// costs nothing measurable, often enough that Ctrl-C feels immediate.
constexpr std::chrono::milliseconds kSignalPoll{10};

}  // namespace

struct Interrupt::State {
    std::thread::id caller = std::this_thread::get_id();
    std::atomic<bool> stop{false};
    std::chrono::steady_clock::time_point last_poll = std::chrono::steady_clock::now();
    // The error PyErr_CheckSignals raised, kept until finish() restores it.
    PyObject *type = nullptr, *value = nullptr, *traceback = nullptr;

    bool poll() {
        if (stop.load(std::memory_order_relaxed)) return true;
        // Only the thread that holds Python's signal handlers can run them; the work's
        // helper threads go on until the caller sees the signal.
        if (std::this_thread::get_id() != caller) return false;
        const auto now = std::chrono::steady_clock::now();
        if (now - last_poll < kSignalPoll) return false;
        last_poll = now;
        pybind11::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() == 0) return false;
        PyErr_Fetch(&type, &value, &traceback);
        stop.store(true);
        return true;
    }
};

Interrupt::Interrupt() : state_(std::make_shared<State>()) {}

Interrupt::~Interrupt() {
    // An error never restored (finish() not reached): drop it, holding the GIL.
    Py_XDECREF(state_->type);
    Py_XDECREF(state_->value);
    Py_XDECREF(state_->traceback);
    state_->type = state_->value = state_->traceback = nullptr;
}

CancelCheck Interrupt::check() const {
    return [state = state_] { return state->poll(); };
}

bool Interrupt::interrupted() const {
    return state_->stop.load();
}

void Interrupt::finish() {
    if (!state_->type) return;
    PyErr_Restore(state_->type, state_->value, state_->traceback);
    state_->type = state_->value = state_->traceback = nullptr;
    throw pybind11::error_already_set();
}

}  // namespace btf::python
