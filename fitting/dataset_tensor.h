// Filling a DataTensor from a dataset folder: every captured image read once (in parallel)
// into its (view, light) slot; missing and excluded pairs are marked absent for completion.
#pragma once

#include <vector>

#include "core/cancel.h"
#include "core/direction.h"
#include "dataset/dataset.h"
#include "fitting/data_tensor.h"

namespace btf {

/// A dataset's images as a tensor, with the sampling's view and light directions.
struct DatasetTensor {
    DataTensor tensor;
    std::vector<Direction> views, lights;
};

/// How the tensor is laid out and the load is watched.
struct DatasetTensorOptions {
    bool quiet = false;
    /// One image row per block (DataTensor::with_row_blocks) instead of the default blocks.
    bool row_blocks = false;
    /// Asked before each image (from the loading threads); stops the load with Cancelled.
    CancelCheck cancel;
};

/// Reads all captured images of `dataset`; samples not captured are zero and absent. Throws
/// InputError naming the file for an unreadable image or one whose size differs (FileError
/// for a missing one), and when nothing was captured.
DatasetTensor load_dataset_tensor(const Dataset& dataset, const DatasetTensorOptions& options);
DatasetTensor load_dataset_tensor(const Dataset& dataset, bool quiet = false);

}  // namespace btf
