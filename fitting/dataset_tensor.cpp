#include "fitting/dataset_tensor.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/progress.h"

namespace btf {

DatasetTensor load_dataset_tensor(const Dataset& dataset, bool quiet) {
    DatasetTensorOptions options;
    options.quiet = quiet;
    return load_dataset_tensor(dataset, options);
}

DatasetTensor load_dataset_tensor(const Dataset& dataset, const DatasetTensorOptions& options) {
    const std::string where = (dataset.dir / "dataset.yaml").string();
    const int V = int(dataset.sampling.views.size()), L = int(dataset.sampling.lights.size());
    if (V == 0 || L == 0) throw InputError(where, "the sampling has no views or no lights");
    if (dataset.count(SampleStatus::Captured) == 0)
        throw InputError(where, "no captured samples to fit");
    const int W = dataset.width, H = dataset.height, C = dataset.channels;
    DatasetTensor out{
        options.row_blocks ? DataTensor::with_row_blocks(V, L, W, H, C) : DataTensor(V, L, W, H, C),
        {},
        {}};
    for (const SampleDirection& s : dataset.sampling.views) out.views.push_back(s.direction);
    for (const SampleDirection& s : dataset.sampling.lights) out.lights.push_back(s.direction);
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l) out.tensor.set_present(v, l, false);

    std::vector<const DatasetEntry*> captured;
    for (const DatasetEntry& e : dataset.entries) {
        if (e.view < 0 || e.view >= V || e.light < 0 || e.light >= L)
            throw InputError(where, fmt::format("entry (view {}, light {}) is outside the "
                                                "sampling's {} views and {} lights",
                                                e.view, e.light, V, L));
        if (e.status == SampleStatus::Captured) captured.push_back(&e);
    }
    ProgressBar progress("loading images", captured.size(), options.quiet);
    tbb::parallel_for(size_t(0), captured.size(), [&](size_t i) {
        check_cancel(options.cancel, "loading images");
        const DatasetEntry& e = *captured[i];
        const Image image = load_sample_image(dataset, e);
        if (image.width() != dataset.width || image.height() != dataset.height ||
            image.channels() != dataset.channels)
            throw InputError((dataset.dir / e.file).string(),
                             fmt::format("image is {}x{}x{}, the dataset's are {}x{}x{}",
                                         image.width(), image.height(), image.channels(),
                                         dataset.width, dataset.height, dataset.channels));
        out.tensor.set_image(e.view, e.light, image.data());
        progress.advance();
    });
    progress.finish();
    for (const DatasetEntry* e : captured) out.tensor.set_present(e->view, e->light, true);
    return out;
}

}  // namespace btf
