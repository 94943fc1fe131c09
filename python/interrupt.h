// Long calls from Python: run the C++ work with the GIL released (other Python threads go
// on) and honour Ctrl-C. The work gets a btf::CancelCheck; on the calling thread, at most
// every few milliseconds, it takes the GIL back and asks Python whether a signal arrived
// (PyErr_CheckSignals). Once one has, every check says stop, the work throws
// btf::Cancelled, and the Python error the signal raised (KeyboardInterrupt) is re-raised.
#pragma once

#include <pybind11/pybind11.h>

#include <memory>
#include <type_traits>
#include <utility>

#include "core/cancel.h"

namespace btf::python {

/// The signal watch of one long call: make it, hand check() to the work, release the GIL,
/// run, and call finish() with the GIL held again.
class Interrupt {
  public:
    Interrupt();
    ~Interrupt();
    Interrupt(const Interrupt&) = delete;
    Interrupt& operator=(const Interrupt&) = delete;

    /// The check to give the work (it may outlive nothing: it shares the watch's state).
    CancelCheck check() const;
    /// Re-raises the Python error of a signal that arrived during the work, if one did.
    void finish();
    /// True when a signal stopped (or was seen during) the work.
    bool interrupted() const;

  private:
    struct State;
    std::shared_ptr<State> state_;
};

/// Runs `work(cancel)` with the GIL released and Ctrl-C honoured; returns its result.
template <class Work>
auto run_interruptible(Work&& work) {
    Interrupt interrupt;
    const CancelCheck cancel = interrupt.check();
    using Result = std::invoke_result_t<Work&, const CancelCheck&>;
    if constexpr (std::is_void_v<Result>) {
        try {
            pybind11::gil_scoped_release release;
            work(cancel);
        } catch (const Cancelled&) {
            if (!interrupt.interrupted()) throw;
        }
        interrupt.finish();
    } else {
        std::unique_ptr<Result> result;
        try {
            pybind11::gil_scoped_release release;
            result = std::make_unique<Result>(work(cancel));
        } catch (const Cancelled&) {
            if (!interrupt.interrupted()) throw;
        }
        interrupt.finish();
        return std::move(*result);
    }
}

}  // namespace btf::python
