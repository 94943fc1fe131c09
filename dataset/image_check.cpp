#include "dataset/image_check.h"

#include <fmt/format.h>

#include "core/error.h"
#include "dataset/dataset_inspect.h"

namespace btf {

size_t require_intact_images(const Dataset& d, bool quiet, const char* skip_option,
                             bool checksums) {
    VerifyOptions vo;
    vo.quiet = quiet;
    vo.checksums = checksums;
    VerifyReport r = verify_dataset(d, vo);
    if (r.intact()) return r.checked;
    throw Error(
        fmt::format("{}: {} of {} captured images do not match the manifest (first: {}); "
                    "redo them (a capture: btf capture --resume {}), or pass {} to use them as "
                    "they are",
                    d.dir.string(), r.problems.size(), r.checked, r.problems.front(),
                    d.dir.string(), skip_option));
}

}  // namespace btf
