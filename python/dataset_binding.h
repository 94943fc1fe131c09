// btfkit.Dataset: a dataset folder opened from Python. The manifest is read at once; the
// images are loaded on first use, in parallel, into the tensor the fit reads (one image row
// per block, fitting/data_tensor.h), and Dataset.data is a read-only numpy view of that
// tensor: no copy is made for numpy, nor for btfkit.fit(dataset).
#pragma once

#include <atomic>
#include <filesystem>
#include <mutex>
#include <optional>

#include "dataset/dataset.h"
#include "fitting/dataset_tensor.h"

namespace btf::python {

class PyDataset {
  public:
    /// Reads DIR/dataset.yaml (FileError if it is missing, InputError if it is bad).
    explicit PyDataset(const std::filesystem::path& dir);

    const Dataset& manifest() const { return manifest_; }
    bool loaded() const { return ready_.load(std::memory_order_acquire); }
    /// The images as a tensor, loaded first if need be. Call with the GIL held: the load
    /// releases it and honours Ctrl-C.
    const DatasetTensor& tensor();

  private:
    Dataset manifest_;
    // Written once, under load_mutex_ and without the GIL; ready_ publishes it. The mutex is
    // only ever waited for without the GIL (the load takes the GIL to poll for signals).
    std::optional<DatasetTensor> tensor_;
    std::atomic<bool> ready_{false};
    std::mutex load_mutex_;
};

}  // namespace btf::python
