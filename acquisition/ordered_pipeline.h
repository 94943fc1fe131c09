// The render-only captures' pipeline: items taken one at a time, worked on in parallel, and
// recorded one at a time in the order they were taken (so what is written — a journal, a
// stream of messages — is in the same order whatever the threads do).
#pragma once

#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <optional>
#include <utility>

namespace btf {

/// Runs take() → work(T) → record(T) until take() gives nothing. With `parallel` false (a
/// camera that takes one picture at a time) all three run in turn on the calling thread.
/// An exception from any stage ends the run and propagates.
template <class T, class Take, class Work, class Record>
void run_in_order(bool parallel, Take&& take, Work&& work, Record&& record) {
    if (!parallel) {
        while (std::optional<T> item = take()) record(work(std::move(*item)));
        return;
    }
    // Tokens: enough items in flight to keep every thread busy while one waits to record.
    const size_t tokens = 2 * size_t(tbb::this_task_arena::max_concurrency()) + 2;
    tbb::parallel_pipeline(
        tokens, tbb::make_filter<void, T>(tbb::filter_mode::serial_in_order,
                                          [&](tbb::flow_control& fc) {
                                              std::optional<T> item = take();
                                              if (!item) {
                                                  fc.stop();
                                                  return T{};
                                              }
                                              return std::move(*item);
                                          }) &
                    tbb::make_filter<T, T>(tbb::filter_mode::parallel, work) &
                    tbb::make_filter<T, void>(tbb::filter_mode::serial_in_order, record));
}

}  // namespace btf
