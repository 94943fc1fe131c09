// Filling a DataTensor from a dataset folder: every captured image read once (in parallel)
// into its (view, light) slot; missing and excluded pairs are marked absent for completion.
#pragma once

#include <vector>

#include "core/direction.h"
#include "dataset/dataset.h"
#include "fitting/data_tensor.h"

namespace btf {

/// A dataset's images as a tensor, with the sampling's view and light directions.
struct DatasetTensor {
    DataTensor tensor;
    std::vector<Direction> views, lights;
};

/// Reads all captured images of `dataset`. Throws InputError naming the file for an
/// unreadable image or one whose size differs, and when nothing was captured.
DatasetTensor load_dataset_tensor(const Dataset& dataset, bool quiet = false);

}  // namespace btf
