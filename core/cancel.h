// Cancelling a long call from outside: the caller hands the job a check that it asks at its
// checkpoints (between images, between passes over a tensor); when the check says stop,
// the job throws btf::Cancelled and leaves its outputs untouched. The Python module uses
// it to honour Ctrl-C during fits, renders and dataset loads.
#pragma once

#include <functional>
#include <string>

#include "core/error.h"

namespace btf {

/// Asked at a job's checkpoints, possibly from several threads at once; returns true to stop
/// the job. An empty check never stops it.
using CancelCheck = std::function<bool()>;

/// The job stopped because its CancelCheck asked it to.
class Cancelled : public Error {
  public:
    explicit Cancelled(const std::string& job) : Error(job + ": cancelled") {}
};

/// A checkpoint: throws Cancelled(job) when `cancel` asks to stop.
inline void check_cancel(const CancelCheck& cancel, const char* job) {
    if (cancel && cancel()) throw Cancelled(job);
}

}  // namespace btf
